"""ShirtFoldEnv (lfd_env.tasks.shirt): layout, observation, state, the fold check."""

import pickle

import mujoco

import numpy as np
import pytest

from lfd_env.props.cloth import shirt_mesh
from lfd_env.tasks.shirt import AREA_MAX, MAX_YAW, REACH_X, ShirtFoldEnv, top_down_area


@pytest.fixture(scope="module")
def env():
    e = ShirtFoldEnv(size="L", obs_mode="state", camera={"width": 320, "height": 240})
    yield e
    e.close()


def test_top_down_area_counts_covered_cells():
    from lfd_env.props.cloth import SHIRT_SIZES

    mesh = shirt_mesh(SHIRT_SIZES["L"])
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    assert top_down_area(v, f, cell=0.005) == pytest.approx(mesh.area, rel=0.03)
    stacked = v.copy()
    stacked[:, 0] = np.where(v[:, 0] < 0.15, 0.30 - v[:, 0], v[:, 0])  # the lower half mirrored onto the upper
    p = SHIRT_SIZES["L"]  # the lower half of the body hidden, the sleeves not folded
    body, sleeves = p.body_width * p.body_length, 2 * p.sleeve_length * p.sleeve_width
    assert top_down_area(stacked, f, cell=0.005) == pytest.approx(0.5 * body + sleeves, rel=0.03)


def test_a_flat_shirt_is_seen_lies_on_the_table_and_is_not_folded(env):
    obs, info = env.reset(seed=3)
    assert obs["cloth"].shape == (len(env.spec_scene.deformable.mesh.vertices), 3)
    assert info["visible_points"] > 1000 and not info["is_success"]
    assert info["area_ratio"] == pytest.approx(1.0, abs=0.03)
    assert info["left_hem_gap"] > 0.9  # the hem is a body's length from the collar
    for _ in range(3):
        obs, r, term, trunc, info = env.step(env.hold_action())
    assert not (term or trunc) and info["physics_error"] is None
    z = env.physics.rope_vertices("world")[:, 2]
    assert np.ptp(z) < 3e-3 and z.min() > env.spec_scene.table.height


@pytest.mark.parametrize("size", ["S", "M", "L"])
def test_every_layout_lies_within_reach_on_the_table(size):
    e = ShirtFoldEnv(size=size, obs_mode="state", camera={"width": 64, "height": 48})
    flat = np.asarray(e.spec_scene.deformable.mesh.vertices)
    xs = []
    for seed in range(200):
        e._layout(np.random.default_rng(seed))
        mujoco.mj_kinematics(e.model, e.data)
        v = e.physics.rope_vertices("world")
        assert REACH_X[0] - 3e-4 <= v[:, 0].min() and v[:, 0].max() <= REACH_X[1] + 3e-4, seed
        assert v[:, 0].min() > e.spec_scene.table.front and np.ptp(v[:, 2]) < 1e-9
        hem = v[np.isclose(flat[:, 0], 0.0)]  # the hem's row turned by the yaw
        yaw = np.degrees(np.arctan2(-(hem[-1, 0] - hem[0, 0]), hem[-1, 1] - hem[0, 1]))
        assert abs(yaw) <= MAX_YAW + 1e-6
        xs.append(v[:, 0].mean())
    assert np.ptp(xs) > (0.06 if size == "S" else 0.005)  # placed anywhere along x that fits
    e.close()


def test_layouts_vary_with_the_seed_and_the_state_round_trips(env):
    env.reset(seed=1)
    a = env.physics.rope_vertices().copy()
    env.reset(seed=2)
    b = env.physics.rope_vertices().copy()
    assert np.abs(a - b).max() > 0.005
    s = env.get_state()
    env.reset(seed=1)
    env.set_state(s)
    assert np.array_equal(env.get_state(), s)
    assert np.abs(env.physics.rope_vertices() - b).max() < 1e-4  # positions recomputed from the state
    copy = pickle.loads(pickle.dumps(env))
    assert copy.size == "L" and np.array_equal(copy.get_state(), s)
    copy.close()


def test_the_fold_check_passes_an_ideal_fold_only(env):
    env.reset(seed=0)
    p = env.shirt
    v = np.asarray(env.spec_scene.deformable.mesh.vertices, dtype=float)  # the shirt's own frame
    folded = v.copy()
    half = 0.5 * p.body_width
    for side in (1, -1):  # sleeves over at the shoulder
        sl = side * v[:, 1] > half + 1e-9
        folded[sl, 1] = side * (2 * half - side * v[sl, 1])
        folded[sl, 2] = 0.006
    low = v[:, 0] < 0.5 * p.body_length - 1e-9  # then the lower half onto the upper
    folded[low, 0] = p.body_length - v[low, 0]
    folded[low, 2] += 0.012
    z0 = env.spec_scene.table.height + p.radius + 0.001
    env.physics.set_rope_vertices(folded + np.array([0.42, 0.0, z0]))
    import mujoco

    mujoco.mj_forward(env.model, env.data)
    ev = env._evaluate()
    assert ev["success"], ev
    assert ev["area_ratio"] < AREA_MAX
    env.physics.set_rope_vertices(v + np.array([0.42, 0.0, z0]))  # flat again
    mujoco.mj_forward(env.model, env.data)
    assert not env._evaluate()["success"]


def test_a_bad_size_is_named():
    with pytest.raises(ValueError, match="unknown shirt size"):
        ShirtFoldEnv(size="XL")


def _collide(ct: int, ca: int, other_ct: int, other_ca: int) -> bool:
    return bool((ct & other_ca) or (other_ct & ca))


def test_the_cloth_touches_the_table_and_arms_but_not_the_fingers(env):
    m = env.model
    ct, ca = int(m.flex_contype[0]), int(m.flex_conaffinity[0])
    geom = lambda n: (int(m.geom(n).contype[0]), int(m.geom(n).conaffinity[0]))  # noqa: E731
    assert _collide(ct, ca, ct, ca) and m.flex_selfcollide[0]  # itself
    for n in ("table_top", "floor", "l_forearm_col", "r_gripper_palm_col"):
        assert _collide(ct, ca, *geom(n)), n
    for arm in "lr":
        for n in (f"{arm}_gripper_l_finger_col", f"{arm}_gripper_r_pad_col"):
            assert not _collide(ct, ca, *geom(n)), n
            assert _collide(*geom(n), *geom("table_top")), n  # the table still stops the fingers
