"""The Gymnasium surface of every registered task: checkers, spaces, determinism, state, bad input."""

import re

import gymnasium as gym
import numpy as np
import pytest

import lfd_env
from lfd_env import robot

TASKS = lfd_env.registered_tasks()


def make(task, **kw):
    return gym.make(task, disable_env_checker=True, **kw).unwrapped


def test_something_is_registered():
    assert "OverhandKnot-v0" in TASKS


@pytest.mark.parametrize("task", TASKS)
def test_gymnasium_env_checker(task):
    from gymnasium.utils.env_checker import check_env

    env = make(task, obs_points=256)
    check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_sb3_env_checker(task):
    sb3 = pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    env = make(task, obs_points=256)
    check_env(env, warn=True)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_actions_bit_identical(task):
    runs = []
    for _ in range(2):
        env = make(task, obs_points=128)
        obs, _ = env.reset(seed=7)
        act_rng = np.random.default_rng(3)
        seq = [obs]
        for _ in range(50):
            a = np.clip(env.controller.normalise(env.controller.measured()) + act_rng.normal(0, 0.02, 16), -1, 1)
            seq.append(env.step(a.astype(np.float32))[0])
        runs.append(seq)
        env.close()
    for a, b in zip(*runs):
        for k in a:
            assert np.array_equal(a[k], b[k]), k


@pytest.mark.parametrize("task", TASKS)
def test_state_round_trip_is_exact(task):
    env = make(task, obs_points=128, obs_mode="state")
    env.reset(seed=1)
    a = env.controller.normalise(env.controller.measured())
    for _ in range(3):
        env.step(a)
    s = env.get_state()
    cont1 = [env.step(a)[0] for _ in range(3)]
    env.reset(seed=99)
    env.set_state(s)
    assert np.array_equal(env.get_state(), s)
    cont2 = [env.step(a)[0] for _ in range(3)]
    for o1, o2 in zip(cont1, cont2):
        assert o1.keys() == o2.keys() and len(o1) == 3  # points, robot and the object's state
        for k in o1:
            assert np.array_equal(o1[k], o2[k]), k
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_documented_shapes_are_real(task):
    env = make(task, obs_points=300, obs_mode="state")
    obs, info = env.reset(seed=0)
    assert obs["points"].shape == (300, 3) and obs["points"].dtype == np.float32
    assert obs["robot"].shape == (16,) and obs["robot"].dtype == np.float32
    assert env.action_space.shape == (16,)
    assert "``Box(-1, 1, (16,))``" in type(env).__doc__
    (key,) = set(obs) - {"points", "robot"}
    n = len(env.physics.rope_bodies)
    doc = type(env).__doc__
    if n == 0:  # a rigid object's pose
        assert obs[key].shape == (7,) and f"``{key}`` float32 ``(7,)``" in doc
    else:
        # a fixed count, or ``(n, 3)`` with each size's count listed (the shirt's)
        assert f"``{key}`` float32 ``({n}, 3)``" in doc or (f"``{key}`` float32 ``(n, 3)``" in doc and re.search(rf"\b{n}\b", doc))
        assert obs[key].shape == (n, 3)
    assert "is_success" in info
    env.close()


@pytest.mark.parametrize("mode,dim", [("pd_joint_delta_pos", 16), ("pd_ee_delta_pose", 14)])
def test_other_control_modes(mode, dim):
    env = make("OverhandKnot-v0", obs_points=64, control_mode=mode)
    env.reset(seed=0)
    assert env.action_space.shape == (dim,)
    tool0 = env.physics.tool_pose("left")[:3, 3].copy()
    a = np.zeros(dim, dtype=np.float32)
    if mode == "pd_ee_delta_pose":
        a[2] = 1.0  # left arm up 2 cm per step
        a[6] = a[13] = 1.0  # grippers open
    else:
        a[7] = a[15] = 1.0
        a[3] = 0.5  # left elbow
    for _ in range(5):
        env.step(a)
    moved = env.physics.tool_pose("left")[:3, 3] - tool0
    if mode == "pd_ee_delta_pose":
        assert 0.06 < moved[2] < 0.12 and np.linalg.norm(moved[:2]) < 0.02
    else:
        assert np.linalg.norm(moved) > 0.02
    env.close()


def test_bad_actions_raise_clear_errors():
    env = make("OverhandKnot-v0", obs_points=64)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(15))
    a = np.zeros(16)
    a[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        env.step(a)
    a[3] = np.inf
    with pytest.raises(ValueError, match="infinite"):
        env.step(a)
    env.close()


def test_out_of_range_actions_are_clipped():
    env = make("OverhandKnot-v0", obs_points=64)
    env.reset(seed=0)
    a = env.controller.normalise(env.controller.measured())
    a[0] = 5.0
    env.step(a)
    assert env.controller.target[0] == pytest.approx(env.controller.ranges[0, 1])
    env.close()


def test_unknown_reset_option_lists_known_keys():
    env = make("OverhandKnot-v0", obs_points=64)
    with pytest.raises(ValueError, match="state.*perturb"):
        env.reset(seed=0, options={"perturbation": 0.03})
    with pytest.raises(ValueError, match="distance"):
        env.reset(seed=0, options={"perturb": {"dist": 0.03}})
    with pytest.raises(ValueError, match="length"):
        env.reset(seed=0, options={"state": np.zeros(5)})
    env.close()


def test_unknown_modes_raise():
    with pytest.raises(ValueError, match="obs_mode"):
        make("OverhandKnot-v0", obs_mode="rgbd")
    with pytest.raises(ValueError, match="control_mode"):
        make("OverhandKnot-v0", control_mode="torque")


def test_seed_varies_the_start_layout():
    env = make("OverhandKnot-v0", obs_points=64, obs_mode="state")
    r0 = env.reset(seed=0)[0]["rope"]
    r1 = env.reset(seed=1)[0]["rope"]
    r0b = env.reset(seed=0)[0]["rope"]
    assert np.array_equal(r0, r0b)
    assert np.abs(r0 - r1).max() > 0.01
    env.close()


def test_perturbation_moves_the_rope_by_about_the_distance():
    env = make("OverhandKnot-v0", obs_points=64, obs_mode="state")
    env.reset(seed=0)
    state = env.get_state()
    rope0 = env.physics.rope_vertices()
    env.reset(seed=5, options={"state": state, "perturb": {"distance": 0.05, "points": 5}})
    rope1 = env.physics.rope_vertices()
    from lfd_env.perturb import perturbation_indices

    idx = perturbation_indices(len(rope0), 5)
    moved = np.linalg.norm((rope1 - rope0)[idx, :2], axis=1)
    # Each point is dragged 5 cm; dragging its neighbours later moves it too (the rope is nearly taut).
    assert np.all(moved > 0.02) and 0.03 < moved.mean() < 0.12, moved
    assert np.abs(rope1[:, 2] - rope0[:, 2]).max() < 0.01  # still on the table
    env.close()


def _overhand_demo_start():
    from benchmarks.tie import shipped_demos
    from lfd_env.demos import load_demos

    return load_demos(shipped_demos("OverhandKnot-v0"), "OverhandKnot-v0").demos[0].segments[0].state


def test_a_perturbation_that_pushes_rope_through_the_table_is_drawn_again(monkeypatch):
    """Seed 545203831 at 15 cm (a trial of the committed sweep): its first directions drag the
    middle into the rope and force strands down through the table top; the env draws again."""
    from lfd_env import perturb

    outcomes = []
    drag = perturb.drag

    def watched(*a, **k):
        try:
            out = drag(*a, **k)
        except perturb.ThroughTheTable:
            outcomes.append("through")
            raise
        outcomes.append("ok")
        return out

    monkeypatch.setattr(perturb, "drag", watched)
    env = make("OverhandKnot-v0", obs_points=64)
    env.reset(seed=545203831, options={"state": _overhand_demo_start(), "perturb": {"distance": 0.15, "points": 5}})
    assert outcomes[0] == "through" and outcomes[-1] == "ok", outcomes
    assert env.physics.rope_vertices("world")[:, 2].min() >= env.spec_scene.table.height
    env.close()


def test_a_perturbation_that_always_goes_through_the_table_is_a_clear_error(monkeypatch):
    from lfd_env import perturb

    def through(*a, **k):
        raise perturb.ThroughTheTable("test")

    env = make("OverhandKnot-v0", obs_points=64)
    env.reset(seed=0)
    monkeypatch.setattr(perturb, "drag", through)
    with pytest.raises(RuntimeError, match="below the table top"):
        env.reset(seed=0, options={"state": env.get_state(), "perturb": {"distance": 0.1}})
    env.close()


def test_physics_blow_up_truncates_with_error():
    env = make("OverhandKnot-v0", obs_points=64)
    obs0, _ = env.reset(seed=0)
    env.data.qvel[:] = 1e12  # corrupt the state as a blow-up would
    obs, r, term, trunc, info = env.step(env.controller.normalise(env.controller.measured()))
    assert trunc and not term
    assert info["physics_error"]
    assert all(np.all(np.isfinite(v)) for v in obs.values())
    env.close()


def test_joint_target_is_tracked_to_a_centimetre():
    import mujoco

    env = make("OverhandKnot-v0", obs_points=64)
    env.reset(seed=0)
    c = env.controller
    targets = [
        {"left": (0.6, 0.1, 0.8, -1.2, 0.3, -0.8, 0.5), "right": (-0.6, 0.1, -0.8, -1.2, -0.3, -0.8, -0.5)},
        {"left": (0.3, 0.3, 1.2, -0.9, -1.0, -1.3, 2.0), "right": (-0.2, 0.0, -0.5, -1.6, 1.0, -0.5, 0.0)},
    ]
    d = mujoco.MjData(env.model)
    for tgt in targets:
        q = c.measured()
        for arm in robot.ARMS:
            q[c.arm_idx[arm]] = tgt[arm]
        a = c.normalise(q)
        for _ in range(40):
            env.step(a)
        d.qpos[:] = env.data.qpos
        for arm in robot.ARMS:
            for n, v in zip(robot.arm_joint_names(arm), tgt[arm]):
                d.qpos[env.model.joint(n).qposadr[0]] = v
        mujoco.mj_kinematics(env.model, d)
        for arm in robot.ARMS:
            site = env.physics.tool_site[arm]
            err = np.linalg.norm(d.site_xpos[site] - env.data.site_xpos[site])
            assert err < 0.01, (arm, err)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_random_actions_raise_no_physics_warning(task):
    """As Menagerie does: noisy controls must not make the simulation unstable."""
    env = make(task, obs_points=64)
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(25):
        obs, _, _, trunc, info = env.step(env.action_space.sample())
        assert info["physics_error"] is None and not trunc
        assert all(np.all(np.isfinite(v)) for v in obs.values())
    for w in range(len(env.data.warning)):
        assert env.data.warning[w].number == 0, f"MuJoCo warning {w} raised"
    env.close()


def test_rgb_array_render():
    env = make("OverhandKnot-v0", obs_points=64, render_mode="rgb_array", render_size=(320, 240))
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8 and img.std() > 5  # a picture, not blank
    with pytest.raises(ValueError, match="render_mode"):
        make("OverhandKnot-v0", render_mode="video")
    env.close()
