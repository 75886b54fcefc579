"""A scripted demonstrator that picks the plate of :class:`lfd_env.tasks.plate.PlatePickEnv` up.

One segment, both arms at once: each gripper, level across the table and pitched down along the
plate's wall, slides onto the rim from outside with its pads nearly closed (the lower pad under
the rim's edge, the upper above it), pinches the wall, and both lift the plate together, then
hold it still. The grasps sit on the rim :data:`AZIMUTH` round from the plate's sides toward the
robot (where both arms reach them with room to lift). Privileged: it reads the plate's pose and
knows its shape.
"""

from __future__ import annotations

import numpy as np

from lfd_env import robot
from policies.scripted import demonstrates
from policies.scripted.base import ScriptedDemonstrator
from policies.scripted.motion import Keyframe

AZIMUTH = 30.0  # deg from the plate's sides toward the robot
INSET = 0.005  # m, the tool frame inside the rim's edge (along the wall)
APPROACH = 0.05  # m, the slide onto the rim
GAP = 0.010  # m, the pads' gap while sliding on (the wall is 4 mm)
LIFT = 0.18  # m


def rim_distance(outline: np.ndarray, direction: np.ndarray) -> float:
    """Distance from the centre to where a ray along ``direction`` (2-D) leaves the closed,
    centred, convex ``outline`` (N, 2)."""
    a, b = outline, np.roll(outline, -1, axis=0)
    e = b - a
    # solve a + s e = t direction for s in [0, 1], t > 0
    den = e[:, 0] * direction[1] - e[:, 1] * direction[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = (a[:, 1] * direction[0] - a[:, 0] * direction[1]) / den
        t = (a[:, 0] * e[:, 1] - a[:, 1] * e[:, 0]) / -den
    ok = (den != 0) & (s >= 0) & (s <= 1) & (t > 0)
    return float(t[ok].min())


@demonstrates("PlatePick-v0")
class PlatePickDemonstrator(ScriptedDemonstrator):
    """Pinch the plate's rim with both grippers and lift it 18 cm (see the module)."""

    SEGMENTS = ("pick",)
    STATE_KEY = "plate"
    IK_AT_GAP = True  # the pads come level with the rim nearly closed: plan them so
    PARAMS = {"azimuth": (0, "azimuth"), "inset": (0, "inset"), "lift": (0, "lift")}

    def rim_pose(self, arm: str, pose: np.ndarray, azimuth: float, inset: float, rise: float = 0.0,
                 back: float = 0.0) -> np.ndarray:
        """The tool pose pinching the wall ``inset`` inside the rim on ``arm``'s side, ``rise`` m
        higher and ``back`` m back along the approach."""
        from lfd_env.props.plate import outline

        p = self.env.plate_params
        w, z = pose[3], pose[6]
        yaw = 2.0 * np.arctan2(z, w)
        sgn = 1.0 if arm == "left" else -1.0
        phi = np.deg2rad(azimuth)
        u = np.array([-np.sin(phi), sgn * np.cos(phi), 0.0])
        c, s = np.cos(-yaw), np.sin(-yaw)
        local = np.array([c * u[0] - s * u[1], s * u[0] + c * u[1]])  # u in the plate's frame
        rim = rim_distance(outline(p), local)
        foot = p.foot * rim
        slope = np.arctan2(p.height - p.wall, rim - foot)
        r = rim - inset * np.cos(slope)
        table_z = self.env.spec_scene.table.height - float(self.env.physics.base_pose()[2, 3])
        wall_z = table_z + p.wall / 2 + (r - foot) / (rim - foot) * (p.height - p.wall)
        up = np.array([0.0, 0.0, 1.0])
        x = -np.cos(slope) * u - np.sin(slope) * up  # the approach: inward and down the wall
        y = -np.sin(slope) * u + np.cos(slope) * up  # the pads' opening: across the wall
        T = np.eye(4)
        T[:3, :3] = np.stack([x, y, np.cross(x, y)], axis=1)
        T[:3, 3] = np.array([pose[0], pose[1], 0.0]) + r * u + up * (wall_z + rise) - back * x
        return T

    def keyframes(self, k: int, plate: np.ndarray) -> list[Keyframe]:
        kw = {"azimuth": AZIMUTH, "inset": INSET, "lift": LIFT, **self.segment_kwargs(k)}
        lift = kw.pop("lift")
        at = lambda **extra: {a: self.rim_pose(a, plate, **kw, **extra) for a in robot.ARMS}  # noqa: E731
        both = lambda g: {a: g for a in robot.ARMS}  # noqa: E731
        return [
            Keyframe(at(back=APPROACH), both(GAP), 2.5, d_safe=0.0),
            Keyframe(at(), {}, 1.5, d_safe=0.0),
            Keyframe({}, both(0.0), 0.8, d_safe=0.0),
            Keyframe(at(rise=lift), {}, 2.5, d_safe=0.0),
            Keyframe({}, {}, 1.5, d_safe=0.0),
        ]
