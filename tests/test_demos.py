"""The demonstration format, recorder and replay; bad files give clear errors."""

import warnings

import gymnasium as gym
import h5py
import mujoco
import numpy as np
import pytest

import policies
from lfd_env.demos import DemoFileError, load_demos, save_demos
from lfd_env.demos.recorder import record_episode, replay
from lfd_env.paths import asset_path


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    env = gym.make("OverhandKnot-v0", obs_mode="state", obs_points=256, disable_env_checker=True).unwrapped
    pol = policies.make("policies.scripted.grasp_lift:GraspLiftDemonstrator", env)
    demo, info = record_episode(env, pol, seed=3, segment_names=pol.SEGMENTS)
    end_rope = env.physics.rope_vertices().copy()
    path = save_demos(tmp_path_factory.mktemp("demos") / "gl.h5", "OverhandKnot-v0", [demo], {"command": "test"})
    return env, demo, end_rope, path


def test_recorded_segment_has_the_schema(recorded):
    env, demo, _, _ = recorded
    (seg,) = demo.segments
    assert seg.name == "lift_end"
    T = seg.steps
    assert seg.look_points.shape == (256, 3) and seg.state.shape == (env.state_size(),)
    assert seg.joints.shape == (T, 16) and seg.tool_poses.shape == (T, 2, 4, 4) and seg.gripper.shape == (T, 2)
    # The tool poses are the forward kinematics of the joint targets: rigid transforms.
    R = seg.tool_poses[..., :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-9)
    assert seg.gripper.min() < 0.04 < seg.gripper.max()  # it closed and opened


def test_save_load_round_trip(recorded):
    _, demo, _, path = recorded
    lib = load_demos(path, "OverhandKnot-v0")
    assert lib.task_id == "OverhandKnot-v0" and len(lib.demos) == 1
    a, b = demo.segments[0], lib.demos[0].segments[0]
    for name in ("look_points", "state", "actions", "joints", "tool_poses", "gripper"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert lib.demos[0].attrs["seed"] == 3 and lib.attrs["command"] == "test"
    # The task's own end metrics, generic (the knot tasks report knot_type), survive the file.
    assert lib.demos[0].final_info == demo.final_info and "knot_type" in demo.final_info
    assert not {"is_success", "holding", "grasp_events"} & set(demo.final_info)


def test_final_info_of_files_recorded_before_it():
    from lfd_env.demos import Demonstration

    assert Demonstration([], {"final_knot_type": "3_1"}).final_info == {"knot_type": "3_1"}
    assert Demonstration([], {}).final_info == {}
    shipped = load_demos(asset_path("demos", "overhand.h5"))
    assert shipped.demos[0].final_info == {"knot_type": "3_1"}


def test_replay_is_bit_exact(recorded):
    env, _, end_rope, path = recorded
    lib = load_demos(path)
    for _ in range(2):
        replay(env, lib, 0)
        assert np.array_equal(env.physics.rope_vertices(), end_rope)


def test_replay_warns_when_recorded_with_another_mujoco(recorded, tmp_path):
    env, demo, _, path = recorded
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the fixture's file names no versions: no warning
        replay(env, load_demos(path), 0)
    for version, warns in (("0.0.1", True), (mujoco.__version__, False)):
        other = save_demos(tmp_path / f"v{version}.h5", "OverhandKnot-v0", [demo], {"versions": {"mujoco": version}})
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            replay(env, load_demos(other), 0)
        hits = [w for w in caught if "recorded with MuJoCo" in str(w.message)]
        assert bool(hits) == warns and all(w.category is RuntimeWarning for w in hits), [str(w.message) for w in caught]


def test_wrong_task_missing_file_and_corruption(recorded, tmp_path):
    _, _, _, path = recorded
    with pytest.raises(DemoFileError, match="not of 'FigureEightKnot-v0'"):
        load_demos(path, "FigureEightKnot-v0")
    with pytest.raises(DemoFileError, match="no such"):
        load_demos(tmp_path / "nope.h5")
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(DemoFileError, match=str(truncated.name)):
        load_demos(truncated)
    junk = tmp_path / "junk.h5"
    junk.write_bytes(b"not hdf5 at all" * 100)
    with pytest.raises(DemoFileError, match="not a readable HDF5"):
        load_demos(junk)


def _edited_copy(path, tmp_path, edit):
    out = tmp_path / "edited.h5"
    out.write_bytes(path.read_bytes())
    with h5py.File(out, "a") as f:
        edit(f)
    return out


def test_missing_field_and_wrong_shape_name_the_group(recorded, tmp_path):
    _, _, _, path = recorded
    missing = _edited_copy(path, tmp_path, lambda f: f["demo_000/seg_00"].__delitem__("joints"))
    with pytest.raises(DemoFileError, match=r"/demo_000/seg_00: missing dataset 'joints'"):
        load_demos(missing)

    def reshape(f):
        g = f["demo_000/seg_00"]
        data = g["gripper"][()]
        del g["gripper"]
        g["gripper"] = data[:, :1]

    bad = _edited_copy(path, tmp_path, reshape)
    with pytest.raises(DemoFileError, match=r"seg_00.*gripper has shape"):
        load_demos(bad)

    def nan(f):
        g = f["demo_000/seg_00"]
        data = g["joints"][()]
        data[3, 2] = np.nan
        g["joints"][...] = data

    with pytest.raises(DemoFileError, match="NaN"):
        load_demos(_edited_copy(path, tmp_path, nan))
    with pytest.raises(DemoFileError, match="format"):
        load_demos(_edited_copy(path, tmp_path, lambda f: f.attrs.__setitem__("format", "other")))
    with pytest.raises(DemoFileError, match="no demonstrations"):
        load_demos(_edited_copy(path, tmp_path, lambda f: f.__delitem__("demo_000")))


def test_segment_rejects_bad_arrays():
    with pytest.raises(ValueError, match="actions has shape"):
        from lfd_env.demos import Segment

        Segment("x", np.zeros((5, 3)), np.zeros(10), np.zeros((4, 15)), np.zeros((4, 16)),
                np.zeros((4, 2, 4, 4)), np.zeros((4, 2)))
