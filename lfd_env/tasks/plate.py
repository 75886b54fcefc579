"""Plate picking (issue #32): lift a dinner plate off the table with both grippers.

The plate (:mod:`lfd_env.props.plate`) lies flat; a plate flat on a table cannot be pinched from
above, so the grippers pinch its rim from the sides, each with its lower pad under the rim's
edge, and lift together. The grasps are the pads' physical contacts with friction (no grasp
constraint), so a poor grasp slips or misses as it would on the robot.

Success, judged from the plate's pose and contacts: its lowest point at least :data:`LIFT_MIN`
above the table top, held (some gripper has both pads on the plate), and steady (moving under
:data:`STEADY_SPEED` and :data:`STEADY_SPIN`) for :data:`STEADY_TIME` without a break.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from lfd_env import robot
from lfd_env.catalogue import TaskSpec, task
from lfd_env.env import LfdEnv
from lfd_env.props.plate import PlateParams, PlateProp
from lfd_env.scene import SceneSpec

#: The plates by name: the demonstration's (``round``, a 27 cm dinner plate) and the test shapes.
PLATES: dict[str, PlateParams] = {
    "round": PlateParams(),
    "round_24": PlateParams(width=0.24, length=0.24),
    "round_30": PlateParams(width=0.30, length=0.30),
    "oval": PlateParams(shape="oval", length=0.24, width=0.30),
    "rect": PlateParams(shape="rect", length=0.22, width=0.28),
}
#: Where the plate's centre is drawn, uniformly, by ``placement``: (x range ahead of the robot's
#: base (m), y either way (m), yaw either way (deg)). ``wide``: the placement test, twice the
#: demonstration's range.
PLACEMENTS: dict[str, tuple[tuple[float, float], float, float]] = {
    "default": ((0.47, 0.53), 0.03, 15.0),
    "wide": ((0.44, 0.56), 0.06, 30.0),
}
LIFT_MIN = 0.10  # m, the plate's lowest point above the table top
STEADY_SPEED = 0.02  # m/s
STEADY_SPIN = 0.2  # rad/s
STEADY_TIME = 1.0  # s


@task(TaskSpec("PlatePick-v0", 300, demos="plate_pick.h5", tags=("rigid",)))
class PlatePickEnv(LfdEnv):
    """Pick a dinner plate up off the table with both grippers.

    ## Action Space
    As the knot tasks (:class:`lfd_env.tasks.knots.KnotEnv`): ``pd_joint_pos`` (default)
    ``Box(-1, 1, (16,))`` mapped onto the joint ranges [left arm 7, left gripper gap, right arm 7,
    right gripper gap], ``pd_joint_delta_pos`` and ``pd_ee_delta_pose`` (``Box(-1, 1, (14,))``).
    NaN, infinite or wrongly shaped actions raise ``ValueError``.

    ## Observation Space
    ``Dict``: ``points`` float32 ``(obs_points, 3)``: the plate's pixels in the head camera's depth
    image, in the robot base frame; ``robot`` float32 ``(16,)``. ``obs_mode="state"`` adds
    ``plate`` float32 ``(7,)``: its pose in the base frame (position, quaternion w x y z).

    ## Rewards
    1 on success (see the module), else 0.

    ## Starting State
    The plate lies flat, its centre and yaw drawn uniformly within the ``placement``'s ranges
    (:data:`PLACEMENTS`). The plate has no ``perturb`` option (its placement varies).

    ## Episode End
    Terminates on success; truncated by the time limit or by a physics error.

    ## Arguments
    ``plate``: a name of :data:`PLATES` (default ``"round"``, the demonstration's); ``placement``:
    ``"default"`` or ``"wide"`` (:data:`PLACEMENTS`); the rest as :class:`lfd_env.env.LfdEnv`.

    ## Version History
    v0: initial release.
    """

    def __init__(self, plate: str = "round", placement: str = "default", **kwargs: Any) -> None:
        if plate not in PLATES:
            raise ValueError(f"unknown plate {plate!r}; plates: {sorted(PLATES)}")
        if placement not in PLACEMENTS:
            raise ValueError(f"unknown placement {placement!r}; placements: {sorted(PLACEMENTS)}")
        self.plate, self.placement = plate, placement
        self.plate_params = PLATES[plate]
        self._steady_since: float | None = None
        super().__init__(**kwargs)
        self._init_kwargs.update(plate=plate, placement=placement)
        self._plate_body = self.model.body("plate/plate").id
        self._plate_geoms = set(self.selector.geoms)
        self._pads = {a: {self.model.geom(f"{a[0]}_gripper_{s}_pad_col").id for s in "lr"} for a in robot.ARMS}
        self._plate_points = np.asarray(self.spec_scene.props[0].mesh.vertices, dtype=float)
        self._qadr = self.model.joint("plate/plate").qposadr[0]

    def _scene_spec(self) -> SceneSpec:
        return SceneSpec(props=(PlateProp(self.plate_params),))

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        self._steady_since = None
        return super().reset(seed=seed, options=options)

    def _layout(self, rng: np.random.Generator) -> None:
        xs, ys, yaw_max = PLACEMENTS[self.placement]
        x, y = rng.uniform(*xs), rng.uniform(-ys, ys)
        yaw = np.deg2rad(rng.uniform(-yaw_max, yaw_max))
        q = self._qadr
        self.data.qpos[q:q + 3] = (x, y, self.spec_scene.table.height + 0.0005)  # the base's xy is the world's
        self.data.qpos[q + 3:q + 7] = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
        v = self.model.joint("plate/plate").dofadr[0]
        self.data.qvel[v:v + 6] = 0.0

    def holding(self) -> dict[str, bool]:
        """Which grippers have both pads on the plate now."""
        touching: dict[int, bool] = {}
        for c in self.data.contact[: self.data.ncon]:
            for g, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
                if other in self._plate_geoms:
                    touching[int(g)] = True
        return {a: all(touching.get(g, False) for g in pads) for a, pads in self._pads.items()}

    def _evaluate(self) -> dict[str, Any]:
        d, b = self.data, self._plate_body
        lowest = float((self._plate_points @ d.xmat[b].reshape(3, 3).T + d.xpos[b])[:, 2].min())
        lift = lowest - self.spec_scene.table.height
        vel = np.empty(6)
        mujoco.mj_objectVelocity(self.model, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
        speed, spin = float(np.linalg.norm(vel[3:])), float(np.linalg.norm(vel[:3]))
        held = self.holding()
        ok = lift >= LIFT_MIN and any(held.values()) and speed < STEADY_SPEED and spin < STEADY_SPIN
        if not ok:
            self._steady_since = None
        elif self._steady_since is None:
            self._steady_since = float(d.time)
        steady = 0.0 if self._steady_since is None else float(d.time) - self._steady_since
        return {"success": bool(ok and steady >= STEADY_TIME - 1e-9), "lift": lift, "steady_s": steady,
                "plate_speed": speed, "held_left": held["left"], "held_right": held["right"]}

    def __getstate__(self) -> dict[str, Any]:
        return {**super().__getstate__(), "steady_since": self._steady_since}

    def __setstate__(self, st: dict[str, Any]) -> None:
        super().__setstate__(st)
        self._steady_since = st.get("steady_since")
