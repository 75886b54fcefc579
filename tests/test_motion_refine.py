"""The guarded refinement of planned path steps (policies.scripted.motion)."""

import numpy as np

from policies.scripted.motion import _guarded_refine


class _PointKin:
    """Stand-in kinematics: the tool sits at q[:3]; ``dls`` moves q by a fixed step."""

    def __init__(self, step):
        self.step = np.asarray(step, float)

    def fk(self, arm, q):
        T = np.eye(4)
        T[:3, 3] = q[:3]
        return T

    def dls(self, arm, q, target):
        return q + self.step


def _target(p):
    T = np.eye(4)
    T[:3, 3] = p
    return T


def test_a_refinement_that_wanders_off_is_dropped():
    q = np.zeros(7)
    out = _guarded_refine(_PointKin([0.09, 0, 0, 0, 0, 0, 0]), "left", q, _target([0.01, 0, 0]))
    np.testing.assert_array_equal(out, q)


def test_a_refinement_that_gets_closer_or_stays_within_tolerance_is_kept():
    q = np.zeros(7)
    closer = _guarded_refine(_PointKin([0.05, 0, 0, 0, 0, 0, 0]), "left", q, _target([0.06, 0, 0]))
    assert closer[0] == 0.05
    within = _guarded_refine(_PointKin([0.003, 0, 0, 0, 0, 0, 0]), "left", q, _target([0.0, 0, 0]))
    assert within[0] == 0.003  # 3 mm off: below the 5 mm tolerance, kept though a little worse


def test_joint_transit_removes_the_ik_branch_jump_of_the_overhand_approach():
    """Seed 1's first overhand segment: from the ready pose the left arm's first keyframe goal lies
    on another IK branch (3.7 rad away), and the refinement toward the straight Cartesian path
    jumps between branches in one step. With ``joint_transit`` the open-gripper move goes in joint
    space; the keyframes' goals, and every step once the gripper closes, are the same."""
    import gymnasium as gym

    import lfd_env  # noqa: F401
    from policies.scripted.overhand import OverhandDemonstrator

    plans = {}
    for jt in (None, 1.0):
        env = gym.make("OverhandKnot-v0", obs_mode="state", disable_env_checker=True).unwrapped
        pol = type("D", (OverhandDemonstrator,), {"JOINT_TRANSIT": jt})(env)
        obs, _ = env.reset(seed=1)
        pol.reset(1)
        pol.act(obs)
        plans[jt] = pol.plans[0].joints
    step = {jt: np.abs(np.diff(q[:, :7], axis=0)).max() for jt, q in plans.items()}
    assert step[None] > 2.0 and step[1.0] < 0.5  # measured 2.74 and 0.33 rad
    closed = np.flatnonzero(plans[None][:, 7] < 0.04)
    np.testing.assert_allclose(plans[1.0][closed], plans[None][closed], atol=1e-9)


def test_local_ik_keeps_short_moves_on_the_arms_branch():
    """With ``local_ik`` each keyframe is solved from the arm's current joints: three 3 cm moves of
    the left tool from the ready pose take small joint steps and meet their poses within 1 mm."""
    import gymnasium as gym

    import lfd_env  # noqa: F401
    from lfd_env import robot
    from policies.scripted.base import READY
    from policies.scripted.motion import Keyframe, plan_segment

    env = gym.make("OverhandKnot-v0", obs_mode="state", disable_env_checker=True).unwrapped
    env.reset(seed=0)
    start = env.joint_targets
    gaps = {a: float(start[robot.gripper_index(a)]) for a in robot.ARMS}
    to_ready = plan_segment(env.planning_model, env.data.qpos.copy(), start, gaps,
                            [Keyframe(dict(READY), {}, 1.0)], env.control_dt)
    q0 = to_ready.joints[-1]
    moves = []
    for k in (1, 2, 3):
        T = READY["left"].copy()
        T[:3, 3] += [0.03 * k, 0.0, -0.03 * k]
        moves.append(Keyframe({"left": T}, {}, 0.5))
    plan = plan_segment(env.planning_model, env.data.qpos.copy(), q0, gaps, moves, env.control_dt, local_ik=True)
    assert np.abs(np.diff(np.vstack([q0, plan.joints])[:, :7], axis=0)).max() < 0.1
    assert max(plan.ik_errors) < 1e-3
    for kf, t in zip(moves, np.cumsum([len(plan.joints) // 3] * 3) - 1):
        np.testing.assert_allclose(plan.poses[t, 0, :3, 3], kf.poses["left"][:3, 3], atol=1e-3)
    env.close()
