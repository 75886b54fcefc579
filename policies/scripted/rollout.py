"""Choosing a demonstrator's settings by rollout: simulate each candidate in a twin of the scene.

A twin is a second environment of the same task (a small camera: the demonstrators read the rope
state). From the live state, each candidate's remaining segments run in the twin; the first whose
run ends in the task's success, still read :data:`SETTLE_STEPS` steps after the last release, is
the one to execute. By determinism the executed run then ends as its rollout did, provided the
live data's derived quantities are computed afresh first (``mujoco.mj_forward``), as
``set_state`` does in the twin.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import mujoco
import numpy as np

from lfd_env.camera import CameraParams
from policies.scripted.base import ScriptedDemonstrator
from policies.scripted.motion import Keyframe

SETTLE_STEPS = 20  # control steps the task must still read success after a rollout's last release

KeyframeFn = Callable[[np.ndarray], list[Keyframe]]


class FixedSegments(ScriptedDemonstrator):
    """Runs given keyframe functions as its segments (a rollout of one candidate)."""

    def __init__(self, env: Any, funcs: Sequence[KeyframeFn], guard_refine: bool,
                 joint_transit: float | None = None) -> None:
        self.funcs = list(funcs)
        self.SEGMENTS = tuple(f"seg_{k}" for k in range(len(self.funcs)))
        self.GUARD_REFINE = guard_refine
        self.JOINT_TRANSIT = joint_transit
        super().__init__(env)

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        return self.funcs[k](rope)


def ties(twin: Any, state: np.ndarray, funcs: Sequence[KeyframeFn], *, guard_refine: bool,
         joint_transit: float | None = None) -> bool:
    """Whether running ``funcs`` as segments from ``state`` in ``twin`` ends in the task's success,
    still read after :data:`SETTLE_STEPS` more steps."""
    obs, _ = twin.reset(options={"state": state})
    pol = FixedSegments(twin, funcs, guard_refine, joint_transit)
    info: dict = {}
    try:
        while True:
            a = pol.act(obs)
            if pol.done:
                break
            obs, _, _, truncated, info = twin.step(a)
            if truncated:
                return False
    except ValueError:  # a keyframe the arm cannot reach, a feature the rope lacks: not this one
        return False
    if not info.get("is_success"):
        return False
    for _ in range(SETTLE_STEPS):
        obs, _, _, _, info = twin.step(pol.act(obs))
    return bool(info.get("is_success"))


def first_that_ties(env: Any, candidates: Sequence[Sequence[KeyframeFn]], *, guard_refine: bool,
                    joint_transit: float | None = None) -> tuple[int, int]:
    """(index of the first candidate whose segments tie from ``env``'s state, 0 if none; how many
    were simulated)."""
    twin = type(env)(obs_mode="state", control_mode=env.control_mode, obs_points=16,
                     control_hz=1.0 / env.control_dt, camera=CameraParams(32, 24))
    state = env.get_state()
    try:
        for i, funcs in enumerate(candidates):
            if ties(twin, state, funcs, guard_refine=guard_refine, joint_transit=joint_transit):
                return i, i + 1
    finally:
        twin.close()
    return 0, len(candidates)


class ChoosingDemonstrator(ScriptedDemonstrator):
    """Base of demonstrators that choose their settings by rollout (:meth:`choose`).

    Args:
        env: the task's environment (``obs_mode="state"``).
        choose_by_rollout: whether to choose by rollout; False runs the first setting open loop.

    Attributes:
        chosen: index of the candidate executed (None before the choice).
        rollouts: how many candidate rollouts were simulated.
    """

    def __init__(self, env: Any, choose_by_rollout: bool = True, **params: float) -> None:
        self.choose_by_rollout = choose_by_rollout
        super().__init__(env, **params)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.chosen: int | None = None
        self.rollouts = 0

    def choose(self, candidates: Sequence[Sequence[KeyframeFn]]) -> np.ndarray:
        """Set :attr:`chosen` to the first of ``candidates`` (each the keyframe functions of the
        remaining segments) that ties from the live state, 0 if none. Returns the rope read
        afresh, to plan the next segment from."""
        # the twin starts from the state with its derived quantities computed afresh (set_state
        # runs mj_forward); after a step they lag one physics step behind, so compute them here
        # too, and read the rope again, or the two runs part ways
        mujoco.mj_forward(self.env.model, self.env.data)
        rope = self.env.physics.rope_vertices().astype(np.float32).astype(float)
        self.chosen, n = first_that_ties(self.env, candidates, guard_refine=self.GUARD_REFINE,
                                         joint_transit=self.JOINT_TRANSIT)
        self.rollouts += n
        return rope

    def record_attrs(self) -> dict[str, int]:
        """What the demonstrator chose, for the demonstration file (``lfd-demos record``)."""
        return {"candidate": -1 if self.chosen is None else int(self.chosen), "rollouts": int(self.rollouts)}
