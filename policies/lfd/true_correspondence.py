"""A diagnostic variant of the paper's agent that registers with the rope's true correspondences.

It reads privileged state: the warp f is the thin-plate spline fitted to the demonstration's rope
vertices at the segment's start (from the stored state) and the same vertices in the current
scene, exact correspondences instead of TPS-RPM's soft ones from point clouds. Everything else
(transfer, trajectory optimisation, timing) is the agent's. Comparing it with the agent on the
same trials separates what registration costs from what the transfer of the motion costs: if
exact correspondences tie no more knots, registration is not what fails. Not a policy to
benchmark against (``privileged = True``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd_env.demos import Segment
from policies.lfd.agent import TrajectoryTransferAgent
from policies.registration.rpm import unit_box
from policies.registration.tps import tps_fit


class TrueCorrespondenceAgent(TrajectoryTransferAgent):
    """The agent with f fitted to the rope's true vertex correspondences (privileged).

    Args:
        env, library, **settings: as :class:`~policies.lfd.TrajectoryTransferAgent`; the
            registration's final regulariser and linear-part weights (``registration``,
            ``rot_reg``) are the spline's, in the same unit box.
    """

    privileged = True

    def _demo_vertices(self, seg: Segment) -> np.ndarray:
        """The rope's vertices (base frame) in the state stored at the segment's start."""
        return self.env.physics.rope_vertices_in(seg.state)

    def _register(self, seg: Segment, y: np.ndarray) -> Any:
        x = self._demo_vertices(seg)
        z = self.env.physics.rope_vertices("base")  # privileged: the rope as it lies now
        scale, cx, cz = unit_box(x, z)
        s = self._transfer_settings
        spline = tps_fit((x - cx) * scale, (z - cz) * scale, s.reg_final, np.asarray(s.rot_reg, dtype=float))
        return spline.rescaled(scale, cx, scale, cz)


__all__ = ["TrueCorrespondenceAgent"]
