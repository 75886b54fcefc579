"""Every shipped demonstration loads, matches its task, and succeeds on replay, every time."""

import gymnasium as gym
import numpy as np
import pytest

from benchmarks.tie import DEMO_FILES, shipped_demos
from lfd_env.demos import load_demos
from lfd_env.demos.recorder import replay


@pytest.mark.parametrize("task", sorted(DEMO_FILES))
def test_shipped_demonstration_replays_to_success(task):
    lib = load_demos(shipped_demos(task), task)
    env = gym.make(task, obs_mode="state", obs_points=128, disable_env_checker=True).unwrapped
    ends = []
    # deterministic: the same rope at the end, bit for bit. Checked on the shortest demonstration
    # only (a replay takes a minute); tests/test_env_api.py checks every task's determinism.
    for _ in range(2 if task == "OverhandKnot-v0" else 1):
        for i in range(len(lib.demos)):
            r = replay(env, lib, i)
            assert r.success, (task, i, r)
        ends.append(env.physics.rope_vertices().copy())
    assert all(np.array_equal(ends[0], e) for e in ends[1:])
    assert lib.attrs["command"].startswith("lfd-demos record")
    env.close()
