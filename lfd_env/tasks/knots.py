"""The knot tasks: a rope on the table, tied into a knot judged by its topology."""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd_env.env import LfdEnv
from lfd_env.layouts import wave_layout
from lfd_env.catalogue import TaskSpec, task
from lfd_env.props import RopeParams, RopeProp
from lfd_env.scene import SceneSpec
from lfd_env.topology import knot_type


#: The rope lies on the table: its ends are closed by lifting them straight up (base frame z).
UP = (0.0, 0.0, 1.0)


class KnotEnv(LfdEnv):
    """A rope lying on the table in front of the PR2, to be tied into ``TARGET_KNOT``.

    ## Description
    The rope (1.2 m, 1.2 cm thick, see :mod:`lfd_env.props.rope`) lies across the table in front of
    the robot in a gentle S (one period of a sine wave, the right half farther away), within
    reach of both arms and in view of the head camera. The robot sees it as a point cloud from its head camera and handles it with
    both grippers (:mod:`lfd_env.grasp`).

    ## Action Space
    ``pd_joint_pos`` (default): ``Box(-1, 1, (16,))`` mapped linearly onto joint ranges, in the
    order [left arm 7, left gripper gap, right arm 7, right gripper gap]. Arm joints, in each arm:
    shoulder_pan, shoulder_lift, upper_arm_roll, elbow_flex, forearm_roll, wrist_flex, wrist_roll
    (rad; the continuous rolls map onto [-2 pi, 2 pi]); the gripper gap onto [0, 0.09] m (a command
    below 0.04 m closes the gripper and grasps). ``pd_joint_delta_pos``: the same vector, arm entries
    as steps of at most 0.1 rad, grippers absolute. ``pd_ee_delta_pose``: ``Box(-1, 1, (14,))``, per arm
    (left, right) [dx, dy, dz] (at most 2 cm), rotation vector (at most 0.1 rad) in the base frame and
    the gripper gap. Values outside [-1, 1] are clipped; NaN, infinite or wrongly shaped actions raise
    ``ValueError``.

    ## Observation Space
    ``Dict``: ``points`` float32 ``(obs_points, 3)``: the rope's pixels in the head camera's depth
    image, back-projected into the robot base frame (m) and resampled to exactly ``obs_points``;
    ``robot`` float32 ``(16,)``: measured joints in the action's order (grippers: gap in m).
    ``obs_mode="state"`` adds ``rope`` float32 ``(64, 3)``: the rope's vertices (privileged).

    ## Rewards
    Sparse: 1.0 on the step the knot is tied, else 0.

    ## Starting State and Randomisation
    The wave's amplitude (10-13 cm) and phase, the rope's yaw (+-5 deg) and position (+-2 cm) vary
    with the seed; the arms start raised
    to the sides. ``reset(options={"state": s})`` restores a saved state;
    ``options={"perturb": {"distance": d, "points": 5}}`` then drags 5 evenly spaced rope points by
    ``d`` m in random horizontal directions (the paper's perturbation; directions that would leave
    rope below the table top, pushed through it or off its edge, are drawn again from the same
    seeded generator).

    ## Success
    ``knot_type(rope, lift=(0, 0, 1)) == TARGET_KNOT`` (:mod:`lfd_env.topology`): the rope is
    closed by lifting both ends straight up, as a person would check a knot on a table, and
    neither gripper holds the rope (a strand held up in the air can read as a knot for a moment).
    ``info["knot_type"]`` reports the current type on every step.

    ## Episode End
    Terminates on success; truncated by the time limit or by a physics error
    (``info["physics_error"]``).

    ## Version History
    v0: initial release.
    """

    TARGET_KNOT = "3_1"
    ROPE = RopeParams()

    def _scene_spec(self) -> SceneSpec:
        return SceneSpec(props=(RopeProp(self.ROPE, self.GRASP_STRANDS),))

    def _layout(self, rng: np.random.Generator) -> None:
        spec = self.spec_scene
        z = spec.table.height + spec.rope.radius + 0.0005
        pts = wave_layout(spec.rope.length, spec.rope.vertices, centre_x=0.57,
                          amplitude=rng.uniform(0.10, 0.13), periods=1.0, phase=rng.uniform(-0.2, 0.2),
                          yaw=np.deg2rad(rng.uniform(-5, 5)), offset=tuple(rng.uniform(-0.02, 0.02, size=2)), z=z)
        self._place_rope(pts)

    def _place_rope(self, pts: np.ndarray) -> None:
        """Lay the rope at ``pts`` (n, 3): xy in the base frame, z in the world (the base sits at
        the world origin, raised 0.051 m)."""
        base = self.physics.base_pose()
        world = pts.copy()
        world[:, :2] = pts[:, :2] @ base[:2, :2].T + base[:2, 3]
        self.physics.set_rope_vertices(world)

    def _evaluate(self) -> dict[str, Any]:
        kt = knot_type(self.physics.rope_vertices(), lift=UP)
        released = self.grasper is None or all(v is None for v in self.grasper.held.values())
        return {"success": kt == self.TARGET_KNOT and released, "knot_type": kt}


@task(TaskSpec("OverhandKnot-v0", 600, demos="overhand.h5", tags=("knot", "rope", "table1"), paper_table1={0.03: 5, 0.10: 4}))
class OverhandKnotEnv(KnotEnv):
    __doc__ = (KnotEnv.__doc__ or "").replace("``TARGET_KNOT``", "an overhand knot (``3_1``)").replace(
        "TARGET_KNOT", '"3_1"')
    TARGET_KNOT = "3_1"


@task(TaskSpec("FigureEightKnot-v0", 700, demos="figure_eight.h5", tags=("knot", "rope", "table1"), paper_table1={0.03: 5, 0.10: 1}))
class FigureEightKnotEnv(KnotEnv):
    __doc__ = (KnotEnv.__doc__ or "").replace("``TARGET_KNOT``", "a figure-eight knot (``4_1``)").replace(
        "TARGET_KNOT", '"4_1"')
    TARGET_KNOT = "4_1"


@task(TaskSpec("DoubleOverhandKnot-v0", 700, demos="double_overhand.h5", tags=("knot", "rope", "table1"), paper_table1={0.03: 3, 0.10: 3}))
class DoubleOverhandKnotEnv(KnotEnv):
    __doc__ = (KnotEnv.__doc__ or "").replace("``TARGET_KNOT``", "a double overhand knot (``5_1``)").replace(
        "TARGET_KNOT", '"5_1"').replace(
        "handles it with\n    both grippers (:mod:`lfd_env.grasp`).",
        "handles it with\n    both grippers (:mod:`lfd_env.grasp`); a gripper closing across two strands lying\n"
        "    side by side holds both (``GRASP_STRANDS = 2``), as the cover of both turns needs.")
    TARGET_KNOT = "5_1"
    GRASP_STRANDS = 2


@task(TaskSpec("SquareKnot-v0", 800, demos="square.h5", tags=("knot", "rope", "table1"), paper_table1={0.03: 5, 0.10: 3}))
class SquareKnotEnv(KnotEnv):
    __doc__ = (KnotEnv.__doc__ or "").replace(
        "``TARGET_KNOT``", "a square (reef) knot with its two ends (``square``; a granny, the same\n"
        "    two half knots of the same hand, reads ``granny`` and is a failure)").replace("TARGET_KNOT", '"square"')
    TARGET_KNOT = "square"
