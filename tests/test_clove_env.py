"""The clove hitch environment: pole, layouts, success check (its Gymnasium API: tests/test_env_api.py)."""

import mujoco
import numpy as np
import pytest

import lfd_env  # noqa: F401  (sets up rendering before mujoco renders)
from lfd_env.camera import CameraParams
from lfd_env.layouts import arc_length_resample
from lfd_env.tasks.clove import CloveHitchEnv, ideal_clove_hitch
from lfd_env.topology import is_clove_hitch

SMALL = CameraParams(160, 120)


def make(**kw):
    kw.setdefault("camera", SMALL)
    kw.setdefault("obs_points", 128)
    return CloveHitchEnv(**kw)


def hold(env):
    """The action that holds the robot where it is."""
    return env.controller.normalise(env.controller.measured()).astype(np.float32)


def test_pole_stands_on_the_table_and_collides_with_rope_and_robot():
    env = make()
    env.reset(seed=0)
    m, d = env.model, env.data
    g = m.geom("pole/pole")
    assert m.geom_type[g.id] == mujoco.mjtGeom.mjGEOM_CYLINDER
    lo = d.geom_xpos[g.id][2] - m.geom_size[g.id][1]
    assert lo == pytest.approx(env.spec_scene.table.height, abs=1e-6)
    # in the base frame the geom is where env.pole says
    p = env.physics.world_to_base(d.geom_xpos[g.id][None])[0]
    assert np.allclose(p[:2], env.pole.base[:2]) and p[2] - m.geom_size[g.id][1] == pytest.approx(env.pole.base[2])
    assert m.geom_size[g.id][0] == pytest.approx(env.pole.radius)
    flex = env.physics.rope_flex
    assert m.flex_contype[flex] & m.geom_conaffinity[g.id] or m.geom_contype[g.id] & m.flex_conaffinity[flex]
    arm_geom = m.geom(m.body("r_gripper_palm_link").geomadr[0]).id
    assert m.geom_contype[arm_geom] & m.geom_conaffinity[g.id] or m.geom_contype[g.id] & m.geom_conaffinity[arm_geom]
    env.close()


def test_pole_is_in_the_head_camera_view():
    env = make()
    env.reset(seed=0)
    _, seg = env.camera.render_depth_and_segmentation(env.data)
    pole = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (seg[..., 0] == env.model.geom("pole/pole").id)
    assert pole.sum() > 30
    ys, xs = np.nonzero(pole)
    assert 0.2 * seg.shape[1] < xs.mean() < 0.8 * seg.shape[1]
    env.close()


def test_start_layouts_lie_clear_of_the_pole_and_are_no_hitch():
    env = make(obs_mode="state")
    ropes = []
    for seed in range(4):
        obs, info = env.reset(seed=seed)
        rope = obs["rope"].astype(float)
        r = np.hypot(rope[:, 0] - env.pole.base[0], rope[:, 1] - env.pole.base[1])
        assert r.min() > env.pole.radius + env.physics.rope_radius + 0.005
        assert r.min() < 0.07  # but close: a wrap starts at the pole's front
        assert rope[:, 2].max() < env.pole.base[2] + 0.02  # on the table
        assert not info["clove_hitch"] and not info["is_success"] and info["knot_type"] == "unknot"
        ropes.append(rope)
    assert not np.allclose(ropes[0], ropes[1])
    env.close()


@pytest.mark.parametrize("handedness", [1, -1])
def test_a_tight_hitch_round_the_pole_holds_and_succeeds(handedness):
    """The success check on a physical rope: an ideal hitch laid round the pole settles and stays
    a clove hitch (the pole and friction hold it), and the episode reports success."""
    env = make(obs_mode="state")
    env.reset(seed=0)
    ph = env.physics
    pts = ideal_clove_hitch(env.pole, env.ROPE.length, env.ROPE.vertices, env.ROPE.radius, handedness)
    assert is_clove_hitch(pts, env.pole)
    world = pts @ ph.base_pose()[:3, :3].T + ph.base_pose()[:3, 3]
    ph.set_rope_vertices(world)
    mujoco.mj_forward(env.model, env.data)
    a = hold(env)
    for _ in range(15):  # 1.5 s
        obs, reward, term, trunc, info = env.step(a)
        assert info["physics_error"] is None
    assert info["clove_hitch"] and info["is_success"] and term and reward == 1.0
    # the rope stayed on the pole, below its top
    rope = obs["rope"].astype(float)
    r = np.hypot(rope[:, 0] - env.pole.base[0], rope[:, 1] - env.pole.base[1])
    assert (r < 0.05).sum() >= 15
    env.close()


def loose_hitch(env, first_over: tuple[int, ...]) -> np.ndarray:
    """A loose clove hitch lying flat round the pole (base frame): the standing part comes in to
    the pole's front, a turn 5 cm from the axis, the rider across the front 7.5 cm out, a second
    turn 6.5 cm out, the end in under the rider and out; the four crossings seen from above are
    layered by hand (``first_over``, see :mod:`layering`), numbered from the standing end: the
    standing part with the rider, with the second turn's end, the two turns' ends, the rider with
    the end."""
    from layering import crossing_heights

    tp = 2 * np.pi
    nodes = [(-0.8, None), (-0.5, 0.14), (-0.1, 0.05), (0.6, 0.05), (np.pi, 0.05), (tp - 0.6, 0.05),
             (tp, 0.075), (tp + 0.6, 0.065), (3 * np.pi, 0.065), (2 * tp - 0.6, 0.065), (2 * tp + 0.1, 0.05),
             (2 * tp + 0.5, 0.14), (2 * tp + 0.8, None)]
    ax = np.asarray(env.pole.base[:2])

    def curve(far):
        th, r = np.array([(t + np.pi, far if r is None else r) for t, r in nodes]).T
        s = np.linspace(0, len(th) - 1, 4000)
        tt, rr = np.interp(s, np.arange(len(th)), th), np.interp(s, np.arange(len(th)), r)
        return ax + np.column_stack([rr * np.cos(tt), rr * np.sin(tt)])

    lo, hi = 0.15, 1.5
    for _ in range(40):  # the ends' reach for the rope's length
        far = 0.5 * (lo + hi)
        lo, hi = (far, hi) if np.linalg.norm(np.diff(curve(far), axis=0), axis=1).sum() < env.ROPE.length else (lo, far)
    xy = arc_length_resample(curve(far), 400)
    R = env.ROPE.radius
    z = env.pole.base[2] + R + 0.0005 + 2 * R * crossing_heights(xy, first_over, width=4.0)
    return arc_length_resample(np.column_stack([xy, z]), env.ROPE.vertices)


@pytest.mark.parametrize("first_over, hitch", [
    ((1, 0, 0, 1), True),  # layered as the tight hitch: the standing part over the rider's start
    ((0, 0, 0, 1), False),  # each strand over the ones before (winding), the rider then laid over the end
])
def test_a_loose_flat_hitch_settles_into_a_hitch_only_with_the_standing_part_over_the_rider(first_over, hitch):
    """What a demonstrator has to lay: the rope need not be wound tight, but winding alone and then
    covering the end with the rider is not enough; the standing part must lie on the rider."""
    env = make(obs_mode="state")
    env.reset(seed=0)
    ph = env.physics
    pts = loose_hitch(env, first_over)
    r = np.hypot(pts[:, 0] - env.pole.base[0], pts[:, 1] - env.pole.base[1])
    assert r.min() > 0.045  # loose: every strand at least 2.5 cm off the pole
    ph.set_rope_vertices(pts @ ph.base_pose()[:3, :3].T + ph.base_pose()[:3, 3])
    mujoco.mj_forward(env.model, env.data)
    a = hold(env)
    for _ in range(15):  # 1.5 s
        obs, reward, term, trunc, info = env.step(a)
        assert info["physics_error"] is None
    assert info["clove_hitch"] == hitch
    env.close()


def test_ideal_hitch_checks_its_arguments():
    env = make()
    with pytest.raises(ValueError, match="handedness"):
        ideal_clove_hitch(env.pole, 1.2, 64, 0.006, handedness=0)
    with pytest.raises(ValueError, match="too short"):
        ideal_clove_hitch(env.pole, 0.3, 64, 0.006)
    env.close()


def test_trajectory_optimiser_keeps_the_arms_off_the_pole():
    from policies.trajopt import solve_ik
    from policies.trajopt.collision import CollisionChecker
    from policies.trajopt.kinematics import Kinematics

    env = make()
    env.reset(seed=0)
    m = env.model
    pole = m.geom("pole/pole").id
    for arm in ("left", "right"):
        ch = CollisionChecker(Kinematics(m, (arm,)))
        assert (ch.pairs[:, 1] == pole).sum() > 10, arm  # every collidable geom of the arm against the pole
    # a top-down tool pose whose fingers would straddle the pole's top: the IK must not sink them into it
    from policies.scripted.rope_features import down_pose

    top = np.array([env.pole.base[0], env.pole.base[1], env.pole.base[2] + env.pole.height - 0.01])
    res = solve_ik(m, down_pose(top, np.array([1.0, 0.0, 0.0])), "right", qpos=env.data.qpos.copy(), d_safe=0.01)
    assert res.report.status != "ok" or res.report.min_distance > 0.0
    assert res.report.min_distance > -0.005, res.report.closest_pair
    env.close()


def test_the_agent_keeps_its_fingers_off_the_pole_only():
    """The fingers touch the table to grasp and the simulated arms pass through each other, so the
    agent checks the fingers against props only; without props the pairs are those of excluding them."""
    from policies.lfd.agent import _FINGER_BODIES
    from policies.trajopt.collision import CollisionChecker
    from policies.trajopt.kinematics import Kinematics

    env = make()
    env.reset(seed=0)
    m = env.model
    kin = Kinematics(m, ("left", "right"))
    everything = CollisionChecker(kin)
    props_only = CollisionChecker(kin, props_only=_FINGER_BODIES)
    excluded = CollisionChecker(kin, exclude_bodies=_FINGER_BODIES)
    finger = m.body("r_gripper_l_finger_link").id

    def partners(ch):  # bodies checked against the right arm's left finger
        return {m.body(int(m.geom_bodyid[b])).name for a, b in (*ch.pairs, *ch.pairs[:, ::-1])
                if m.geom_bodyid[a] == finger}

    assert {"table", "pole/pole", "l_gripper_palm_link"} <= partners(everything)
    assert partners(props_only) == {"pole/pole"} and partners(excluded) == set()
    n = len(excluded.pairs)  # the prop pairs come after the others
    assert np.array_equal(props_only.pairs[:n], excluded.pairs)
    assert {m.geom(int(g)).name for g in props_only.pairs[n:, 1]} == {"pole/pole"}
    env.close()
