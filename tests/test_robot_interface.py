"""The public robot interface policies use (docs/policies.md): joint targets <-> actions, the
planning model, the robot's fixed pose."""

import gymnasium as gym
import numpy as np
import pytest

import lfd_env  # noqa: F401
from lfd_env import robot


@pytest.fixture(scope="module")
def env():
    e = gym.make("OverhandKnot-v0", disable_env_checker=True).unwrapped
    e.reset(seed=0)
    return e


def test_actions_and_joint_targets_are_inverse(env):
    q = env.joint_targets
    a = env.action_for(q)
    assert a.dtype == np.float32 and a.shape == (16,)
    np.testing.assert_array_equal(a, env.hold_action())
    np.testing.assert_allclose(env.joint_targets_of(a), q, atol=1e-5)
    q[robot.gripper_index("right")] = 0.0  # closed
    env.step(env.action_for(q))
    assert env.joint_targets[robot.gripper_index("right")] == pytest.approx(0.0, abs=1e-6)
    q2 = env.joint_targets
    q2[0] = 1e3  # beyond the range: clipped, as the servos would
    assert env.action_for(q2)[0] == 1.0


def test_bad_joint_targets_are_named(env):
    with pytest.raises(ValueError, match="16 finite values"):
        env.action_for(np.zeros(15))
    with pytest.raises(ValueError, match="16 finite values"):
        env.action_for(np.full(16, np.nan))


def test_the_planning_model_and_robot_pose(env):
    assert env.planning_model is env.model
    assert env.robot_pose.torso == pytest.approx(0.30)
    assert robot.gripper_index("left") == 7 and robot.gripper_index("right") == 15
    with pytest.raises(ValueError):
        robot.gripper_index("middle")
