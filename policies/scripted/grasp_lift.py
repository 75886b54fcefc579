"""A one-segment scripted demonstrator: pick up the rope's left end, lift it, put it down nearer.

It ties nothing; it is the smallest complete demonstration (grasp, move, release) and so serves
the demonstration-format tests and quick demos of the machinery.
"""

from __future__ import annotations

import numpy as np

from policies.scripted.base import READY, ScriptedDemonstrator
from policies.scripted.motion import Keyframe
from policies.scripted.rope_features import arc_lengths, frame_at

GRASP_HEIGHT = 0.016  # m above the table: the pads just clear it
APPROACH = 0.08  # m above the grasp
LIFT = 0.15  # m
MOVE = np.array([-0.08, -0.05, 0.0])  # m, where the end is put down relative to where it was


class GraspLiftDemonstrator(ScriptedDemonstrator):
    """Grasp the left end 4 cm from its tip, lift it 15 cm, put it down 9 cm away, release."""

    SEGMENTS = ("lift_end",)

    def keyframes(self, k: int, rope: np.ndarray) -> list[Keyframe]:
        table_z = self.env.spec_scene.table.height - float(self.env.physics.base_pose()[2, 3])
        s = arc_lengths(rope)[-1] - 0.04
        p, t, n = frame_at(rope, s)
        z = table_z + GRASP_HEIGHT

        def at(q: np.ndarray, h: float) -> np.ndarray:
            from policies.scripted.rope_features import down_pose

            q = q.copy()
            q[2] = z + h
            return down_pose(q, n)

        return [
            Keyframe({"left": at(p, APPROACH)}, {"left": 0.08}, 2.0),
            Keyframe({"left": at(p, 0.0)}, {}, 0.8, d_safe=0.0),
            Keyframe({}, {"left": 0.0}, 0.5, d_safe=0.0),
            Keyframe({"left": at(p, LIFT)}, {}, 1.0),
            Keyframe({"left": at(p + MOVE, LIFT)}, {}, 1.0),
            Keyframe({"left": at(p + MOVE, 0.01)}, {}, 1.0, d_safe=0.0),
            Keyframe({}, {"left": 0.08}, 0.5, d_safe=0.0),
            Keyframe({"left": READY["left"]}, {}, 1.5),
        ]
