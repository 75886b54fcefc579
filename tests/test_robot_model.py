"""The PR2 model against its datasheet (shared/PR2.md): ranges, offsets, forward kinematics, tracking."""

import mujoco
import numpy as np
import pytest

from lfd_env import robot
from lfd_env.scene import SceneSpec, build_model

# PR2.md, arms table: (origin from parent, axis, right range, left range); None = continuous.
DATASHEET = {
    "shoulder_pan": ((0, -0.188, 0), "z", (-2.2854, 0.7146), (-0.7146, 2.2854)),
    "shoulder_lift": ((0.1, 0, 0), "y", (-0.5236, 1.3963), (-0.5236, 1.3963)),
    "upper_arm_roll": ((0, 0, 0), "x", (-3.9, 0.8), (-0.8, 3.9)),
    "elbow_flex": ((0.4, 0, 0), "y", (-2.3213, 0), (-2.3213, 0)),
    "forearm_roll": ((0, 0, 0), "x", None, None),
    "wrist_flex": ((0.321, 0, 0), "y", (-2.18, 0), (-2.18, 0)),
    "wrist_roll": ((0, 0, 0), "x", None, None),
}
TOOL_OFFSET = np.array([0.18, 0, 0])  # palm + (0.18, 0, 0)
TORSO_ORIGIN = np.array([-0.05, 0, 0.739675])  # base_link + (...), then + torso lift along z
AXES = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}


@pytest.fixture(scope="module")
def model():
    return build_model(SceneSpec())


def _rot(axis, angle):
    k = AXES[axis]
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _datasheet_fk(arm, q, torso):
    """Tool pose in base_link from the datasheet chain alone."""
    R = np.eye(3)
    p = TORSO_ORIGIN + np.array([0, 0, torso])
    for (name, (origin, axis, _, _)), angle in zip(DATASHEET.items(), q):
        o = np.array(origin, dtype=float)
        if name == "shoulder_pan" and arm == "left":
            o[1] = -o[1]
        p = p + R @ o
        R = R @ _rot(axis, angle)
    return R, p + R @ TOOL_OFFSET


@pytest.mark.parametrize("arm", robot.ARMS)
def test_joint_ranges_and_axes_match_datasheet(model, arm):
    for name, (origin, axis, r_range, l_range) in DATASHEET.items():
        j = model.joint(f"{arm[0]}_{name}_joint")
        np.testing.assert_allclose(j.axis if hasattr(j, "axis") else model.jnt_axis[j.id], AXES[axis])
        expected = r_range if arm == "right" else l_range
        if expected is None:
            assert not model.jnt_limited[j.id], f"{name} must be continuous"
        else:
            assert model.jnt_limited[j.id]
            np.testing.assert_allclose(j.range, expected, atol=1e-6)


def test_torso_and_head_match_datasheet(model):
    torso = model.joint("torso_lift_joint")
    np.testing.assert_allclose(torso.range, (0, 0.33))
    np.testing.assert_allclose(model.body("torso_lift_link").pos, TORSO_ORIGIN)
    np.testing.assert_allclose(model.body("base_link").pos, (0, 0, 0.051))
    np.testing.assert_allclose(model.joint("head_pan_joint").range, (-3.007, 3.007))
    np.testing.assert_allclose(model.joint("head_tilt_joint").range, (-0.4712, 1.3963))
    np.testing.assert_allclose(model.body("head_pan_link").pos, (-0.01707, 0, 0.38145))
    np.testing.assert_allclose(model.body("head_tilt_link").pos, (0.068, 0, 0))


@pytest.mark.parametrize("arm", robot.ARMS)
def test_forward_kinematics_matches_datasheet_chain(model, arm, rng):
    d = mujoco.MjData(model)
    names = robot.arm_joint_names(arm)
    site = model.site(robot.tool_site_name(arm)).id
    base = model.body("base_link").id
    for _ in range(5):
        q = []
        for n in names:
            j = model.joint(n)
            lo, hi = j.range if model.jnt_limited[j.id] else (-np.pi, np.pi)
            q.append(rng.uniform(lo, hi))
        torso = rng.uniform(0, 0.33)
        d.qpos[:] = model.qpos0
        d.qpos[model.joint("torso_lift_joint").qposadr[0]] = torso
        for n, v in zip(names, q):
            d.qpos[model.joint(n).qposadr[0]] = v
        mujoco.mj_kinematics(model, d)
        Rb = d.xmat[base].reshape(3, 3)
        p_sim = Rb.T @ (d.site_xpos[site] - d.xpos[base])
        R_sim = Rb.T @ d.site_xmat[site].reshape(3, 3)
        R_ds, p_ds = _datasheet_fk(arm, q, torso)
        np.testing.assert_allclose(p_sim, p_ds, atol=1e-6)
        np.testing.assert_allclose(R_sim, R_ds, atol=1e-6)


def test_velocity_and_effort_limits():
    np.testing.assert_allclose(robot.ARM_VELOCITY_LIMITS, 0.6 * np.array([3.48, 3.47, 5.45, 5.5, 6, 5.13, 6]))


def test_actuator_force_limits_match_datasheet_efforts(model):
    for arm in robot.ARMS:
        for k, n in enumerate(robot.arm_joint_names(arm)):
            lim = 30.0 if k < 5 else 10.0
            np.testing.assert_allclose(model.actuator(n).forcerange, (-lim, lim))
