"""The clove hitch task ``CloveHitch-v0``: a rope on the table and a short vertical pole fixed to it.

The scripted demonstrator is :class:`policies.scripted.clove_hitch.CloveHitchDemonstrator`.

:func:`ideal_clove_hitch` lays out a tight clove hitch round the pole analytically (two wraps
stacked on the pole, the rider crossing both ends on the outside): a reference configuration for
tests of the success check and for experiments.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from lfd_env.catalogue import TaskSpec, task
from lfd_env.layouts import arc_length_resample, wave_layout
from lfd_env.props import PoleParams, PoleProp, RopeProp
from lfd_env.scene import SceneSpec
from lfd_env.tasks.knots import UP, KnotEnv
from lfd_env.topology import Pole, is_clove_hitch, knot_type


#: The robot's base in the world (the casters raise it 5.1 cm; checked when the env is built).
BASE_WORLD_Z = 0.051

#: Distance (m) from the pole's axis to the rope's middle at the start, drawn per seed: the rope
#: lies just in front of the pole (its nearest point at least 1 cm from the pole's surface over
#: all layouts), so a wrap starts at the pole's front.
GAP_LO, GAP_HI = 0.045, 0.055


def ideal_clove_hitch(pole: Pole, length: float, n: int, rope_radius: float, handedness: int = 1,
                      ) -> np.ndarray:
    """Vertices ``(n, 3)`` of a tight clove hitch round ``pole`` with the ends lying out on the table.

    Drawn in cylindrical coordinates about the pole's axis, with the crossing in front of the
    pole (on the robot's side) and heights ``z1 < zm < z2`` one rope radius apart, ``z1`` resting
    on the table: the standing end comes in at ``zm``, wraps once at ``z1``, the rider crosses
    diagonally from ``z1`` to ``z2`` one rope diameter off the pole (outside both ends), the
    second wrap is at ``z2`` and the end leaves at ``zm``; both ends then run out radially and
    down onto the table, as long as the rope's ``length`` makes them.

    Args:
        pole: the pole (base frame, z up).
        length: rope length (m).
        n: number of vertices.
        rope_radius: the rope's radius (m).
        handedness: +1 or -1 (the two mirror-image hitches).

    Returns:
        ``(n, 3)`` vertices equally spaced along the rope, in the pole's frame.
    """
    if handedness not in (1, -1):
        raise ValueError(f"handedness must be +1 or -1, got {handedness}")
    base = np.asarray(pole.base, dtype=float)
    R = rope_radius
    z1, zm, z2 = base[2] + R, base[2] + 2 * R, base[2] + 3 * R
    on = pole.radius + R + 0.001  # a strand lying on the pole
    out = pole.radius + 3 * R  # the rider, over a strand lying on the pole
    table = base[2] + R

    def nodes(far: float) -> list[tuple[float, float, float]]:
        tp = 2 * np.pi
        return [(-0.8, far, table), (-0.5, 0.12, zm), (-0.1, on, zm), (0.6, on, z1), (np.pi, on, z1),
                (tp - 0.6, on, z1), (tp, out, (z1 + z2) / 2), (tp + 0.6, on, z2), (3 * np.pi, on, z2),
                (2 * tp - 0.6, on, z2), (2 * tp + 0.1, on, zm), (2 * tp + 0.5, 0.12, zm),
                (2 * tp + 0.8, far, table)]

    def curve(far: float) -> np.ndarray:
        t, r, z = np.array(nodes(far)).T
        s = np.linspace(0.0, len(t) - 1, 6000)
        tt, rr, zz = (np.interp(s, np.arange(len(t)), v) for v in (t, r, z))
        th = handedness * tt + np.pi  # the crossing (t = 0 mod 2 pi) in front of the pole (-x)
        return np.column_stack([base[0] + rr * np.cos(th), base[1] + rr * np.sin(th), zz])

    lo, hi = 0.13, 2.0
    for _ in range(50):  # bisect the ends' reach for the rope's length
        far = 0.5 * (lo + hi)
        c = curve(far)
        L = float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum())
        lo, hi = (far, hi) if L < length else (lo, far)
    if abs(L - length) > 1e-3:
        raise ValueError(f"a rope of {length} m is too short for a clove hitch round this pole")
    return arc_length_resample(c, n)


@task(TaskSpec("CloveHitch-v0", 700, demos="clove_hitch.h5", tags=("knot", "rope", "table1"),
               paper_table1={0.03: 1, 0.10: 0}))
class CloveHitchEnv(KnotEnv):
    """A rope lying on the table just in front of a short vertical pole, to be tied in a clove
    hitch round it.

    ## Description
    The robot, rope and camera of :class:`lfd_env.tasks.knots.KnotEnv`, with a pole (4 cm thick,
    10 cm tall, :class:`PoleParams`) standing on the table 64 cm in front of the robot's base on
    its centre line, in the head camera's view. The pole collides with the rope and the robot;
    it is not in the point cloud (only the rope is).

{spaces}    ## Rewards
    Sparse: 1.0 on the step the hitch is tied, else 0.

    ## Starting State and Randomisation
    The rope lies across the table in a gentle wave, its middle 4.5-5.5 cm from the pole's axis
    on the robot's side (amplitude 3-5 cm, phase, yaw +-5 deg and a sideways offset of +-1 cm from
    the seed); the arms start raised to the sides. ``reset(options=...)`` restores states and
    perturbs the rope as in the knot tasks.

    ## Success
    :func:`lfd_env.topology.is_clove_hitch` of the rope round the pole (:attr:`pole`), with
    neither gripper holding the rope. ``info["clove_hitch"]`` reports the hitch test on every
    step and ``info["knot_type"]`` the rope's knot type with the ends lifted.

    ## Episode End
    Terminates on success; truncated by the time limit or by a physics error
    (``info["physics_error"]``).

    ## Version History
    v0: initial release.
    """

    POLE = PoleParams()

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        d = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, d)
        b = self.model.body("base_link").id
        if not (np.allclose(d.xpos[b], (0.0, 0.0, BASE_WORLD_Z), atol=1e-6) and np.allclose(d.xmat[b], np.eye(3).ravel())):
            raise RuntimeError(f"the robot base is not where the pole's placement assumes: {d.xpos[b]}")

    def _scene_spec(self) -> SceneSpec:
        # The pole first, then the rope (the order of their bodies in the model).
        return SceneSpec(props=(PoleProp(self.POLE), RopeProp(self.ROPE, self.GRASP_STRANDS)))

    @property
    def pole(self) -> Pole:
        """The pole for :func:`is_clove_hitch`, in the base frame."""
        t = self.spec_scene.table
        return Pole((self.POLE.x, self.POLE.y, t.height - BASE_WORLD_Z), self.POLE.radius, self.POLE.height)

    def _layout(self, rng: np.random.Generator) -> None:
        spec = self.spec_scene
        z = spec.table.height + spec.rope.radius + 0.0005
        gap = rng.uniform(GAP_LO, GAP_HI)
        pts = wave_layout(spec.rope.length, spec.rope.vertices, centre_x=self.POLE.x - gap,
                          amplitude=rng.uniform(0.03, 0.05), periods=1.0, phase=rng.uniform(-0.2, 0.2),
                          yaw=np.deg2rad(rng.uniform(-5, 5)), offset=(0.0, rng.uniform(-0.01, 0.01)), z=z)
        self._place_rope(pts)

    def _evaluate(self) -> dict[str, Any]:
        rope = self.physics.rope_vertices()
        hitch = is_clove_hitch(rope, self.pole)
        released = self.grasper is None or all(v is None for v in self.grasper.held.values())
        return {"success": hitch and released, "clove_hitch": hitch, "knot_type": knot_type(rope, lift=UP)}


def _knot_env_section(start: str, end: str) -> str:
    doc = KnotEnv.__doc__ or ""
    return doc[doc.index(start):doc.index(end)]


CloveHitchEnv.__doc__ = (CloveHitchEnv.__doc__ or "").replace(
    "{spaces}", _knot_env_section("    ## Action Space", "    ## Rewards"))
