"""Video frames (lfd_env.video): grabbed at a chosen rate, without shadows or reflections, by a
renderer of their own that leaves the head camera's observations bit-identical."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import lfd_env  # noqa: F401  (registers the tasks, sets MUJOCO_GL)
from benchmarks import tie
from benchmarks.cli import build_parser
from lfd_env.video import VIDEO_FLAGS_OFF, VideoFrames, frame_interval, write_video

TASK = "OverhandKnot-v0"


def test_frame_interval_is_whole_control_steps():
    assert frame_interval(10, 10) == 1
    assert frame_interval(5, 10) == 2
    assert frame_interval(3, 10) == 3
    assert frame_interval(30, 10) == 1  # never more than one frame per control step
    for bad in (0, -1, float("nan")):
        with pytest.raises(ValueError):
            frame_interval(bad, 10)


def test_video_fps_option():
    p = build_parser()
    assert p.parse_args(["tie"]).video_fps == 10.0
    assert p.parse_args(["tie", "--video-fps", "5"]).video_fps == 5.0
    assert p.parse_args(["tie", "--video-fps", "0"]).video_fps == 0.0
    for bad in ("11", "-1", "x", "inf"):
        with pytest.raises(SystemExit):
            p.parse_args(["tie", "--video-fps", bad])


def _env():
    return gym.make(TASK, disable_env_checker=True).unwrapped


def test_video_frames_leave_the_observations_bit_identical():
    plain, filmed = _env(), _env()
    rng = np.random.default_rng(0)
    obs_a, _ = plain.reset(seed=3)
    obs_b, _ = filmed.reset(seed=3)
    with VideoFrames(filmed.model) as video:
        frames = [video.grab(filmed.data)]
        for _ in range(3):
            action = rng.uniform(-0.3, 0.3, plain.action_space.shape).astype(np.float32)
            obs_a, *_ = plain.step(action)
            frames.append(video.grab(filmed.data))
            obs_b, *_ = filmed.step(action)
            frames.append(video.grab(filmed.data))
            for k in obs_a:
                assert np.array_equal(obs_a[k], obs_b[k]), k
        scene = video._renderer.scene
        for name in VIDEO_FLAGS_OFF:
            assert not scene.flags[getattr(mujoco.mjtRndFlag, name)]
    # the head camera's own renderer keeps MuJoCo's default flags
    head = filmed.camera.renderer.scene
    assert head.flags[mujoco.mjtRndFlag.mjRND_SHADOW] and head.flags[mujoco.mjtRndFlag.mjRND_REFLECTION]
    assert frames[0].shape == (360, 960, 3) and frames[0].dtype == np.uint8
    assert frames[0].std() > 10  # a picture, not a blank
    plain.close()
    filmed.close()


def test_write_video_mp4_and_gif(tmp_path):
    frames = [np.full((64, 96, 3), i * 20, np.uint8) for i in range(6)]
    assert write_video(tmp_path / "a.mp4", frames, fps=5).stat().st_size > 0
    assert write_video(tmp_path / "a.gif", frames, fps=5).stat().st_size > 0
    with pytest.raises(ValueError):
        write_video(tmp_path / "a.avi", frames)


def _fake_episode(frames):
    def run_episode(task, demos, **kw):
        fps = kw.get("video_fps") or 0.0
        every = frame_interval(fps, 10.0) if fps else 0
        return {"task": task, "seed": kw["seed"], "perturb": kw["perturb"], "mode": kw["mode"], "success": True,
                "knot_type": "3_1", "steps": 8, "physics_error": None, "missed_grasps": 0, "object_lost": None,
                "rope_off_table": 0.0, "decisions": [], "seconds": 1.0,
                "frames": [np.zeros((36, 48, 3), np.uint8)] * (frames // every if every else 0),
                "video_fps": 10.0 / every if every else 0.0}

    return run_episode


def test_tie_writes_the_video_at_its_rate_or_none(tmp_path, monkeypatch, capsys):
    from benchmarks.cli import main

    monkeypatch.setattr(tie, "run_episode", _fake_episode(8))
    assert main(["tie", "--video-fps", "5", "--out", str(tmp_path / "a")]) == 0
    assert "4 frames at 5 fps" in capsys.readouterr().out
    assert (tmp_path / "a" / "overhandknot_3cm_seed0.mp4").exists()
    assert main(["tie", "--video-fps", "0", "--out", str(tmp_path / "b")]) == 0
    assert "no video" in capsys.readouterr().out
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["overhandknot_3cm_seed0.json"]
    # Another perturbation or policy with the same seed does not overwrite it.
    assert main(["tie", "--video-fps", "0", "--perturb", "0.1", "--policy", "replay", "--out", str(tmp_path / "b")]) == 0
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["overhandknot_10cm_seed0_replay.json",
                                                                   "overhandknot_3cm_seed0.json"]
