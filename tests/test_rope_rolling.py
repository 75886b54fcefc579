"""With rolling friction the rope does not roll across the table unresisted (MuJoCo 4's rods have a
twist joint per edge): it stops a sideways slide, and dragging the rope's middle bends it instead of
rolling the whole rope along (docs/rope.md, fact 4). The default, ``rolling_friction=0``, is the
free-rolling rope the shipped demonstrations were recorded with."""

import gymnasium as gym
import pytest

import lfd_env  # noqa: F401  (registers the tasks)
from benchmarks import rope_facts as rf
from lfd_env.demos import load_demos, save_demos
from lfd_env.demos.format import DemoFileError, check_library, recorded_rope
from lfd_env.props.rope import ROLLING_RESISTANCE, RopeParams, rope_xml


def _env(**rope):
    return gym.make("OverhandKnot-v0", disable_env_checker=True, **({"rope": rope} if rope else {})).unwrapped


def _slide_across(env, speed=0.1, steps=25):
    """A straight rope (along y) set sliding along x at ``speed``; its mean speed after ``steps``."""
    rf.straight_rope(env, None)
    v = env.physics._rope_vadr
    env.data.qvel[v] = speed
    for _ in range(steps):
        env._physics_step_held()
    return float(env.data.qvel[v].mean())


def test_a_rope_sliding_sideways_stops_and_a_free_rolling_one_does_not():
    assert abs(_slide_across(_env(rolling_friction=ROLLING_RESISTANCE))) < 0.002  # measured 0.0002 m/s after 50 ms
    assert _slide_across(_env()) > 0.05  # measured 0.067: it rolls on


def test_dragging_the_middle_of_a_straight_rope_bends_it():
    """Friction holds the rope, so only the V's geometric pull-in (1.6 cm for a 10 cm drag over
    30 cm) reaches the ends; the free-rolling rope moved its ends the whole 10 cm."""
    r = rf.straight_drag(_env(rolling_friction=ROLLING_RESISTANCE), None)
    assert r["dragged_mm"] > 90
    assert r["end_mm"] < 25  # measured 14 mm
    assert rf.straight_drag(_env(), None)["end_mm"] > 80  # measured 100 mm: rolled along


def test_rolling_friction_zero_writes_the_earlier_mjcf():
    old = rope_xml(RopeParams())
    assert 'friction="1.0 0.005 0.0001"' in old and 'condim="3"' in old
    new = rope_xml(RopeParams(rolling_friction=ROLLING_RESISTANCE))
    assert 'friction="1.0 0.005 0.006"' in new and 'condim="6"' in new
    with pytest.raises(ValueError, match="rolling_friction"):
        rope_xml(RopeParams(rolling_friction=float("nan")))


@pytest.mark.parametrize("bad, match", [({"stiffness": 1}, "unknown rope parameter"),
                                        ({"rolling_friction": -0.1}, "finite number >= 0"),
                                        ({"friction": True}, "finite number >= 0"),
                                        ({"vertices": 1}, "at least 2 vertices"), ("0.006", "dict")])
def test_bad_rope_options_are_named(bad, match):
    with pytest.raises(ValueError, match=match):
        gym.make("OverhandKnot-v0", disable_env_checker=True, rope=bad)


def test_demonstration_files_are_checked_against_the_envs_rope(tmp_path):
    from benchmarks.tie import shipped_demos

    lib = load_demos(shipped_demos("OverhandKnot-v0"))
    new_env, old_env = _env(rolling_friction=ROLLING_RESISTANCE), _env()
    free_rolling = float(recorded_rope(lib)["rolling_friction"]) == 0.0
    same, other = (old_env, new_env) if free_rolling else (new_env, old_env)
    with pytest.raises(DemoFileError, match="recorded with another rope: rolling_friction"):
        check_library(lib, other)
    check_library(lib, same)
    # a file without the attribute predates it: the free-rolling rope
    attrs = {k: v for k, v in lib.attrs.items() if k != "rope"}
    legacy = load_demos(save_demos(tmp_path / "legacy.h5", lib.task_id, lib.demos, attrs))
    assert recorded_rope(legacy) == {"rolling_friction": 0.0}
    check_library(legacy, old_env)
    with pytest.raises(DemoFileError, match="rope"):
        check_library(legacy, new_env)
