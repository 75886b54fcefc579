"""Trajectory optimisation (policies.trajopt): tracking, limits, collisions, wrapping, errors."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_env.robot import arm_joint_names
from lfd_env.props import MjcfProp, RopeParams, RopeProp
from lfd_env.scene import SceneSpec, build_model
from policies.trajopt import SQPSettings, plan, solve_ik
from policies.trajopt.collision import CollisionChecker
from policies.trajopt.convex import get_subproblem
from policies.trajopt.kinematics import Kinematics, default_qpos
from policies.trajopt.problem import TrajectoryProblem

POLE = ('<body name="pole" pos="0.7 0 0.85"><geom name="pole" type="cylinder" size="0.02 0.15" '
        'contype="1" conaffinity="3"/></body>')
#: Gripper pointing down (tool x along -z of the base frame).
DOWN = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
#: Table top in the base frame (base_link is 0.051 m above the floor).
TABLE_Z = 0.70 - 0.051
#: A reach over the table, per arm.
CENTRE = {"right": np.array([-0.5, 0.3, -1.2, -1.5, 0.5, -1.0, 0.3]),
          "left": np.array([0.5, 0.3, 1.2, -1.5, -0.5, -1.0, -0.3])}


@pytest.fixture(scope="module")
def model():
    return build_model(SceneSpec(props=(MjcfProp("pole", POLE),)))


def down_pose(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = DOWN
    T[:3, 3] = p
    return T


def fk_targets(model, arms, q, qpos=None) -> np.ndarray:
    """(T, arms, 4, 4) tool poses of a joint trajectory."""
    kin = Kinematics(model, arms, qpos)
    return np.stack([np.stack([kin.fk(qt, k) for k in range(len(arms))]) for qt in q])


def min_distance(model, arms, q, qpos=None) -> float:
    kin = Kinematics(model, arms, qpos)
    tg = np.tile(np.eye(4), (len(q), len(arms), 1, 1))
    pr = TrajectoryProblem(kin, CollisionChecker(kin), tg, pos_weight=1, rot_weight=1,
                           d_safe=0.0, d_check=0.1, rows=1)
    return float(pr.min_distances(q)[0].min())


def smooth_trajectory(model, arms, T, rng, qpos=None, clearance=0.03) -> np.ndarray:
    """A random smooth joint trajectory within the limits, clear of everything by ``clearance``."""
    kin = Kinematics(model, arms, qpos)
    s = np.linspace(0.0, 1.0, T)[:, None]
    for _ in range(100):
        q = np.concatenate([CENTRE[a] + rng.uniform(-0.4, 0.4, 7) * s
                            + rng.uniform(-0.3, 0.3, 7) * np.sin(np.pi * s) for a in arms], axis=1)
        q = np.clip(q, kin.lower + 1e-3, kin.upper - 1e-3)
        if min_distance(model, arms, q, qpos) > clearance:
            return q
    raise RuntimeError("no collision-free random trajectory found")


def within_limits(model, arms, q) -> bool:
    kin = Kinematics(model, arms)
    return bool(np.all(q >= kin.lower - 1e-9) and np.all(q <= kin.upper + 1e-9))


# ---- tracking --------------------------------------------------------------------------------

@pytest.mark.parametrize("arms", [("right",), ("left", "right")])
def test_reaches_fk_targets_from_perturbed_init(model, arms, rng):
    qpos = default_qpos(model)
    qpos[model.joint("torso_lift_joint").qposadr[0]] = 0.25  # the planner must use the torso height
    for _ in range(2):
        q_true = smooth_trajectory(model, arms, 30, rng, qpos)
        tg = fk_targets(model, arms, q_true, qpos)
        init = q_true + rng.normal(0.0, 0.05, q_true.shape)
        res = plan(model, {a: tg[:, k] for k, a in enumerate(arms)}, init, arms=arms, qpos=qpos)
        r = res.report
        assert res.q.shape == (30, 7 * len(arms))
        assert r.status == "ok", r
        assert r.pos_err.shape == (30, len(arms)) and r.rot_err.shape == (30, len(arms))
        assert r.pos_err.max() < 0.005 and r.rot_err.max() < 0.02
        # The report's errors are the true ones.
        got = fk_targets(model, arms, res.q, qpos)
        assert np.abs(got[..., :3, 3] - tg[..., :3, 3]).max() < 0.005
        assert within_limits(model, arms, res.q)
        assert r.min_distance >= 0.02 - 5e-4
        assert 0 < r.iterations <= 50 and r.qp_solves >= r.iterations and r.solve_time > 0


def test_targets_as_sequence_or_array(model, rng):
    q_true = smooth_trajectory(model, ("right",), 5, rng)
    tg = fk_targets(model, ("right",), q_true)[:, 0]
    a = plan(model, tg, q_true, arms=("right",))
    b = plan(model, [tg], q_true, arms=("right",))
    assert a.ok and b.ok
    np.testing.assert_allclose(a.q, b.q, atol=1e-9)
    assert a.joint_names == arm_joint_names("right")


# ---- joint limits and collisions ---------------------------------------------------------------

def test_joint_limits_never_violated(model, rng):
    kin = Kinematics(model, ("right",))
    q_true = smooth_trajectory(model, ("right",), 10, rng)
    beyond = q_true.copy()
    beyond[:, 3] = 0.4   # elbow flex beyond its upper limit 0
    beyond[:, 5] = 0.4   # wrist flex beyond its upper limit 0
    tg = fk_targets(model, ("right",), beyond)[:, 0]
    init = beyond + rng.normal(0.0, 0.05, beyond.shape)  # the init itself violates the limits
    res = plan(model, {"right": tg}, init)
    assert within_limits(model, ("right",), res.q)
    assert np.isfinite(kin.lower[3]) and res.q[:, 3].max() <= kin.upper[3]


def test_table_keeps_d_safe_and_stays_close(model):
    ik = solve_ik(model, down_pose([0.6, -0.2, 0.80]), "right")
    assert ik.ok
    T, d_safe = 10, 0.02
    z = np.linspace(0.80, TABLE_Z - 0.03, T)  # the last tool points are 3 cm under the table top
    tg = np.stack([down_pose([0.6, -0.2, zi]) for zi in z])
    res = plan(model, {"right": tg}, np.tile(ik.q, (T, 1)), d_safe=d_safe)
    r = res.report
    assert r.status == "unreachable"
    assert r.min_distance >= d_safe - 5e-4
    # As close as it can: the fingertips rest at d_safe above the table at the blocked steps...
    blocked = z < TABLE_Z + 0.015 + d_safe
    assert np.all(np.abs(r.min_distance_per_step[blocked] - d_safe) < 2e-3)
    assert "table_top" in r.closest_pair
    # ... straight above the targets (the pads reach 1.5 cm beyond the tool point).
    got = fk_targets(model, ("right",), res.q)[:, 0]
    np.testing.assert_allclose(got[:, :2, 3], tg[:, :2, 3], atol=2e-3)
    np.testing.assert_allclose(got[blocked, 2, 3], TABLE_Z + 0.015 + d_safe, atol=3e-3)
    assert np.all(r.pos_err[~blocked] < 0.005)


def test_both_arms_avoid_each_other(model):
    T = 10
    iks = {a: solve_ik(model, down_pose([0.6, s * 0.25, 0.85]), a) for a, s in (("left", 1), ("right", -1))}
    assert all(r.ok for r in iks.values())
    y = np.linspace(0.25, 0.0, T)  # the grippers are sent to the same point
    tg = {"left": np.stack([down_pose([0.6, yi, 0.85]) for yi in y]),
          "right": np.stack([down_pose([0.6, -yi, 0.85]) for yi in y])}
    init = np.concatenate([np.tile(iks["left"].q, (T, 1)), np.tile(iks["right"].q, (T, 1))], axis=1)
    res = plan(model, tg, init, arms=("left", "right"))
    r = res.report
    assert r.status == "unreachable"
    assert r.min_distance >= 0.02 - 5e-4
    a, b = r.closest_pair
    assert {a[0], b[0]} == {"l", "r"}  # the closest pair is one geom of each arm
    assert np.all(r.pos_err[:5] < 0.005)  # far apart, both reach their targets
    assert r.pos_err[-1].max() < 0.1  # together, each stays as close as the other allows


def test_exclude_held_object(model):
    box = ('<body name="box" pos="0.6 -0.2 0.85">'
           '<geom type="box" size="0.03 0.03 0.03" contype="1" conaffinity="1"/></body>')
    m = build_model(SceneSpec(props=(MjcfProp("box", box),)))
    target = down_pose([0.6, -0.2, 0.85 - 0.051])  # the tool point inside the box
    blocked = solve_ik(m, target, "right", restarts=0)
    assert blocked.report.min_distance >= 0.02 - 5e-4 and blocked.report.pos_err.max() > 0.01
    held = solve_ik(m, target, "right", exclude_bodies=("box/box",))
    assert held.ok


def test_ik_stays_near_its_initialisation(model, rng):
    q_true = CENTRE["right"]
    target = fk_targets(model, ("right",), q_true[None])[0, 0]
    init = q_true + rng.normal(0.0, 0.05, 7)
    res = solve_ik(model, target, "right", init_q=init, restarts=0)
    assert res.ok and res.q.shape == (7,)
    assert np.abs(res.q - init).max() < 0.2  # the redundant arm does not wander off


def test_rope_flex_is_ignored():
    m = build_model(SceneSpec(props=(RopeProp(RopeParams()),)))
    res = solve_ik(m, down_pose([0.6, -0.2, 0.8]), "right")
    assert res.ok


# ---- continuous joints -------------------------------------------------------------------------

def test_continuous_joints_take_the_short_way(model, rng):
    T = 12
    q_true = np.tile(CENTRE["right"], (T, 1))
    q_true[:, 4] = np.linspace(2.8, 3.6, T)    # forearm roll crosses +pi
    q_true[:, 6] = np.linspace(-2.9, -3.5, T)  # wrist roll crosses -pi
    tg = fk_targets(model, ("right",), q_true)[:, 0]
    init = q_true + rng.normal(0.0, 0.02, q_true.shape)
    init[:, [4, 6]] = (init[:, [4, 6]] + np.pi) % (2 * np.pi) - np.pi  # wrapped: jumps of ~2 pi
    assert np.abs(np.diff(init[:, 4])).max() > 5.0
    res = plan(model, {"right": tg}, init)
    assert res.ok
    for j in (4, 6):
        steps = np.diff(res.q[:, j])
        assert np.abs(steps).max() < 0.2  # never a turn the long way round
        # It stays beside the true (unwrapped) trajectory, not 2 pi away from it.
        assert np.abs(res.q[:, j] - q_true[:, j]).max() < 0.5


# ---- unreachable and invalid input -------------------------------------------------------------

def test_unreachable_target_reports_status(model):
    init = np.tile(CENTRE["right"], (5, 1))
    tg = np.stack([down_pose([2.6, -0.2, 0.8])] * 5)  # 2 m beyond the arm's reach
    res = plan(model, {"right": tg}, init)
    r = res.report
    assert r.status in ("unreachable", "not_converged")
    assert not res.ok
    assert np.all(r.pos_err > 1.0) and np.all(np.isfinite(res.q))
    assert within_limits(model, ("right",), res.q)
    ik = solve_ik(model, tg[0], "right", restarts=1)
    assert ik.report.status in ("unreachable", "not_converged") and ik.q.shape == (7,)


def test_invalid_input_raises(model):
    tg = np.stack([down_pose([0.6, -0.2, 0.8])] * 4)
    init = np.tile(CENTRE["right"], (4, 1))
    bad = tg.copy()
    bad[2, 0, 3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        plan(model, {"right": bad}, init)
    bad[2, 0, 3] = np.inf
    with pytest.raises(ValueError, match="NaN or infinite"):
        plan(model, {"right": bad}, init)
    with pytest.raises(ValueError, match="init_q"):
        plan(model, {"right": tg}, init[:, :6])
    with pytest.raises(ValueError, match="init_q"):
        plan(model, {"right": tg}, np.where(init > 0, np.nan, init))
    with pytest.raises(ValueError, match="shape"):
        plan(model, {"right": tg[:, :3]}, init)
    with pytest.raises(ValueError, match="no entry"):
        plan(model, {"left": tg}, init)
    with pytest.raises(ValueError, match="different lengths"):
        plan(model, {"left": tg, "right": tg[:3]}, np.zeros((4, 14)), arms=("left", "right"))
    with pytest.raises(ValueError, match="orthonormal"):
        sheared = tg.copy()
        sheared[1, 0, 1] = 0.5
        plan(model, {"right": sheared}, init)
    with pytest.raises(ValueError, match="arms"):
        plan(model, {"right": tg}, init, arms=("right", "right"))
    with pytest.raises(ValueError, match="target_pose"):
        solve_ik(model, np.full((4, 4), np.nan), "right")


# ---- compilation ---------------------------------------------------------------------------------

def test_subproblem_is_dpp_and_compiled_once(model, rng):
    q_true = smooth_trajectory(model, ("right",), 6, rng)
    tg = fk_targets(model, ("right",), q_true)[:, 0]
    plan(model, {"right": tg}, q_true + 0.03)
    sub = get_subproblem(6, 1, 8)
    assert sub.problem.is_dcp(dpp=True)
    compiled = sub.problem._cache.param_prog  # cvxpy's canonicalised parametric program
    assert compiled is not None
    res = plan(model, {"right": tg}, q_true - 0.03, settings=SQPSettings(max_iter=20))
    assert res.ok
    assert get_subproblem(6, 1, 8) is sub and sub.problem._cache.param_prog is compiled


def test_a_subproblem_clarabel_cannot_solve_counts_as_a_rejected_step(model, rng, monkeypatch):
    """Clarabel gives up on some badly scaled subproblems; the SQP shrinks its box and goes on."""
    import cvxpy as cp

    from policies.trajopt import convex, sqp

    q_true = CENTRE["right"]
    target = fk_targets(model, ("right",), q_true[None])[0, 0]
    init = q_true + rng.normal(0.0, 0.05, 7)
    solve, calls, outcomes = convex.ConvexSubproblem.solve, [], []

    def flaky(self, data):
        calls.append(1)
        if len(calls) <= 2:
            raise cp.error.SolverError("Clarabel returned status infeasible")
        return solve(self, data)

    def recorded(*a, **kw):
        outcomes.append(optimise(*a, **kw))
        return outcomes[-1]

    optimise = sqp.optimise
    monkeypatch.setattr(convex.ConvexSubproblem, "solve", flaky)
    monkeypatch.setattr("policies.trajopt.planner.optimise", recorded)
    res = solve_ik(model, target, "right", init_q=init, restarts=0)
    assert res.ok and res.report.status == "ok"
    assert outcomes[0].solver_failures == 2 and outcomes[0].qp_solves == len(calls)
