"""The clove hitch prototype environment (not registered yet): pole, layouts, success check, API."""

import mujoco
import numpy as np
import pytest

import lfd_env  # noqa: F401  (sets up rendering before mujoco renders)
from lfd_env.camera import CameraParams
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
    g = m.geom("pole")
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
    pole = (seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)) & (seg[..., 0] == env.model.geom("pole").id)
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
    pole = m.geom("pole").id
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


def test_gymnasium_env_checker():
    from gymnasium.utils.env_checker import check_env

    env = make()
    check_env(env, skip_render_check=True)
    env.close()


def test_same_seed_same_actions_bit_identical_and_state_round_trip():
    runs = []
    for _ in range(2):
        env = make(obs_mode="state")
        obs, _ = env.reset(seed=7)
        act_rng = np.random.default_rng(3)
        seq = [obs]
        for _ in range(20):
            a = np.clip(hold(env) + act_rng.normal(0, 0.02, 16), -1, 1)
            seq.append(env.step(a.astype(np.float32))[0])
        runs.append(seq)
        s = env.get_state()
        cont1 = [env.step(hold(env))[0] for _ in range(3)]
        env.reset(seed=99)
        env.set_state(s)
        assert np.array_equal(env.get_state(), s)
        cont2 = [env.step(hold(env))[0] for _ in range(3)]
        for o1, o2 in zip(cont1, cont2):
            assert np.array_equal(o1["rope"], o2["rope"]) and np.array_equal(o1["robot"], o2["robot"])
        env.close()
    for a, b in zip(*runs):
        for k in a:
            assert np.array_equal(a[k], b[k]), k
