"""Scripted demonstrators' motion parameters (PARAMS, ``lfd-demos record --params``)."""

import gymnasium as gym
import numpy as np
import pytest

import lfd_env  # noqa: F401
from policies.scripted import overhand
from policies.scripted.cli import main as demos


@pytest.fixture(scope="module")
def env():
    e = gym.make("OverhandKnot-v0", obs_mode="state", disable_env_checker=True).unwrapped
    yield e
    e.close()


def _cover_start_rope(env):
    """The rope at the start of the shipped demonstration's cover (a loop with its end outside)."""
    from lfd_env.demos import load_demos
    from lfd_env.paths import asset_path

    seg = load_demos(asset_path("demos", "overhand.h5")).demos[0].segments[2]
    env.reset(seed=0, options={"state": seg.state})
    return env.physics.rope_vertices()


def test_defaults_are_the_modules_and_a_parameter_moves_its_segment_only(env):
    rope = _cover_start_rope(env)
    default = overhand.OverhandDemonstrator(env)
    assert default.params == {} and default.segment_kwargs(2) == {}
    laid = lambda kfs: kfs[4].poses["left"][:3, 3]  # noqa: E731  (pick: 3 keyframes, lift, then carried over the place it is laid)
    base = default.keyframes(2, rope)
    assert np.array_equal(laid(base), laid(overhand.cover(rope)))
    farther = overhand.OverhandDemonstrator(env, cover_beyond=overhand.COVER_BEYOND + 0.03)
    assert farther.segment_kwargs(2) == {"beyond": pytest.approx(overhand.COVER_BEYOND + 0.03)}
    assert farther.segment_kwargs(0) == farther.segment_kwargs(1) == {}
    moved = laid(farther.keyframes(2, rope)) - laid(base)
    assert np.linalg.norm(moved) == pytest.approx(0.03, abs=1e-9) and abs(moved[2]) < 1e-12


def test_unknown_or_bad_parameters_are_refused(env, tmp_path, capsys):
    with pytest.raises(ValueError, match="no motion parameters \\['cover_far'\\]"):
        overhand.OverhandDemonstrator(env, cover_far=0.1)
    with pytest.raises(ValueError, match="finite number"):
        overhand.OverhandDemonstrator(env, cover_lift=float("nan"))
    out = tmp_path / "x.h5"
    assert demos(["record", "--task", "OverhandKnot-v0", "--seeds", "0", "--out", str(out),
                  "--params", '{"cover_far": 0.1}']) == 2
    assert "--params" in capsys.readouterr().err and not out.exists()
    assert demos(["record", "--task", "SquareKnot-v0", "--seeds", "0", "--out", str(out),
                  "--params", '{"cover_beyond": 0.1}']) == 2
    assert "--params" in capsys.readouterr().err and not out.exists()


def test_square_knot_params_fix_one_setting_with_no_rollout():
    from lfd_env.demos import load_demos
    from lfd_env.paths import asset_path
    from policies.scripted import square_knot as sq

    env = gym.make("SquareKnot-v0", obs_mode="state", disable_env_checker=True).unwrapped
    seg = load_demos(asset_path("demos", "square.h5")).demos[0].segments[3]  # tighten's start
    env.reset(seed=0, options={"state": seg.state})
    rope = env.physics.rope_vertices()
    split = sq.SquareKnotDemonstrator(env, back=0.2)
    assert split.segment_kwargs(3) == {"back": 0.2} and split.segment_kwargs(4) == {}
    kfs = split.keyframes(3, rope)
    assert split.chosen is None and split.rollouts == 0  # no choice by rollout
    ref = sq.tighten(rope, sq.PULL, 0.2)
    assert all(np.array_equal(a.poses[arm], b.poses[arm]) for a, b in zip(kfs, ref) for arm in a.poses)
    assert "left" in kfs[4].poses  # the left drags its pin back: the split pull
    env.close()


def test_the_shirt_demonstrators_parameters_apply_to_every_segment_they_name():
    from policies.scripted import shirt_fold

    env = gym.make("ShirtFold-v0", size="S", obs_mode="state", camera={"width": 64, "height": 48},
                   disable_env_checker=True).unwrapped
    obs, _ = env.reset(seed=0)
    cloth = obs["cloth"].astype(float)
    default = shirt_fold.ShirtFoldDemonstrator(env)
    tuned = shirt_fold.ShirtFoldDemonstrator(env, sleeve_slack=0.5, half_rise=0.3, sleeve_pinch=1.0)
    assert tuned.segment_kwargs(0) == tuned.segment_kwargs(1) == {"pinch": 1.0, "slack": 0.5}
    assert tuned.segment_kwargs(2) == {"rise": 0.3}
    end = lambda kfs: kfs[-4].poses  # noqa: E731  (where the cloth is laid)
    shorter = shirt_fold.ShirtFoldDemonstrator(env, sleeve_slack=0.5)
    for k, arm in ((0, "left"), (1, "right")):
        a, b = end(default.keyframes(k, cloth))[arm][:3, 3], end(shorter.keyframes(k, cloth))[arm][:3, 3]
        assert np.linalg.norm(a - b) > 0.02  # a shorter carry
    assert shorter.idx == default.idx  # pinched at the same vertices
    assert tuned.idx["left"]["sleeve"] != default.idx["left"]["sleeve"]  # pinched at the armpit's corner
    peak = lambda kfs: max(kf.poses["left"][2, 3] for kf in kfs[3:-4])  # noqa: E731  (the carry's arc)
    assert peak(tuned.keyframes(2, cloth)) < peak(default.keyframes(2, cloth)) - 0.01
    with pytest.raises(ValueError, match="no motion parameters"):
        shirt_fold.ShirtFoldDemonstrator(env, rise=0.5)
    env.close()
