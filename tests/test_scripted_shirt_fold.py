"""The scripted shirt demonstrator (policies.scripted.shirt_fold) folds a shirt end to end."""

import numpy as np
import pytest

from lfd_env.tasks.shirt import ShirtFoldEnv
from policies.scripted.shirt_fold import ShirtFoldDemonstrator


def test_it_needs_the_cloth_state():
    env = ShirtFoldEnv(size="S")
    with pytest.raises(ValueError, match="obs_mode='state'"):
        ShirtFoldDemonstrator(env)
    env.close()


def test_the_large_shirt_is_folded_in_three_segments():
    env = ShirtFoldEnv(size="L", obs_mode="state")
    pol = ShirtFoldDemonstrator(env)
    obs, info = env.reset(seed=2)
    pol.reset(2)
    starts, steps = [], 0
    while not pol.done and steps < 400:
        a = pol.act(obs)
        if pol.segment_started:
            starts.append(steps)
        obs, _, terminated, truncated, info = env.step(a)
        steps += 1
        assert not truncated, info.get("physics_error")
    assert len(starts) == 3
    assert info["is_success"], info
    assert all(info[f"{k}_gap"] <= 0.2 for k in ("left_sleeve", "right_sleeve", "left_hem", "right_hem"))
    assert info["area_ratio"] < 0.45 and info["holding"] == {"left": None, "right": None}
    assert np.isfinite(obs["cloth"]).all()
    env.close()
