"""The one episode loop (benchmarks.episode.run_loop): why it stops, with a scripted fake env."""

import numpy as np
import pytest

from benchmarks.episode import LOOP_ENDS, run_loop


class FakeEnv:
    """Steps count up; success (terminated) at ``succeed_at``, truncation at ``truncate_at``."""

    def __init__(self, succeed_at=None, truncate_at=None, physics_error=None):
        self.n, self.succeed_at, self.truncate_at, self.physics_error = 0, succeed_at, truncate_at, physics_error

    def step(self, action):
        if not np.all(np.isfinite(action)):
            raise ValueError("action contains NaN")
        self.n += 1
        done = self.n == self.succeed_at
        cut = self.n == self.truncate_at
        info = {"is_success": done, "physics_error": self.physics_error if cut else None, "n": self.n}
        return self.n, 0.0, done, cut, info


class Counter:
    def __init__(self, done_after=None, fail_after=None, nan_after=None):
        self.calls, self.done, self.done_after, self.fail_after, self.nan_after = 0, False, done_after, fail_after, nan_after

    def act(self, obs):
        self.calls += 1
        if self.calls == self.fail_after:
            raise RuntimeError("policy bug")
        if self.calls == self.done_after:
            self.done = True
        return np.array([np.nan if self.calls == self.nan_after else 0.0])


@pytest.mark.parametrize("env, policy, kwargs, cause, steps", [
    (FakeEnv(succeed_at=4), Counter(), {}, "success", 4),
    (FakeEnv(succeed_at=4), Counter(done_after=7), {"stop_on_success": False}, "policy_done", 6),
    (FakeEnv(truncate_at=3, physics_error="rope_through_table"), Counter(), {}, "physics_error", 3),
    (FakeEnv(truncate_at=3), Counter(), {}, "step_limit", 3),
    (FakeEnv(), Counter(), {"max_steps": 5}, "step_limit", 5),
    (FakeEnv(), Counter(fail_after=2), {}, "policy_error", 1),
    (FakeEnv(), Counter(nan_after=3), {}, "bad_action", 2),
    (FakeEnv(), Counter(), {"time_limit": 0.0, "t0": -1e9}, "time_limit", 0),
])
def test_why_the_loop_stops(env, policy, kwargs, cause, steps):
    seen_acts, seen_steps = [], []
    end = run_loop(env, policy, 0, {"start": True}, after_act=seen_acts.append,
                   after_step=lambda info, n: seen_steps.append((info["n"], n)), **kwargs)
    assert end.cause == cause and end.cause in LOOP_ENDS and end.steps == steps
    assert seen_steps == [(k, k) for k in range(1, steps + 1)]  # after every step, with the count
    assert len(seen_acts) == steps + (cause in ("policy_done", "bad_action"))  # after every act that returned
    assert (end.error is not None) == (cause in ("policy_error", "bad_action"))
    assert end.info == ({"start": True} if steps == 0 else {**end.info, "n": steps})
