"""The scene: floor, table, lights, the PR2 in front of the table, and the task's props.

The room (floor, table, lights, cameras) and the robot are one MJCF model; the robot comes from
``assets/pr2/pr2.xml`` through ``<include>``, so its names stay the URDF's. Each task lists its
props (:mod:`lfd_env.props`: the rope, a pole, ...), and :func:`build_model` attaches them to the
room's ``mujoco.MjSpec`` one after another, each under its own name prefix.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

from lfd_env.paths import asset_path
from lfd_env.props import ClothProp, Prop, RopeParams, RopeProp

TIMESTEP = 0.002  # s: the rod and contact settings were measured at 2 ms (docs/simulation.md)


@dataclass(frozen=True)
class TableParams:
    """The table in front of the robot (m)."""

    height: float = 0.70  # top surface above the floor
    front: float = 0.36  # x of the edge nearest the robot, in the base frame
    depth: float = 0.80
    width: float = 1.60
    thickness: float = 0.04
    friction: float = 1.0

    @property
    def centre(self) -> np.ndarray:
        """Centre of the table top's upper surface."""
        return np.array([self.front + self.depth / 2, 0.0, self.height])


@dataclass(frozen=True)
class RobotPose:
    """Joint positions the robot holds outside the action (torso, head) and its home arm pose."""

    torso: float = 0.30  # m, torso lift: shoulders 1.09 m above the floor, the head camera sees the table
    head_pan: float = 0.0  # rad
    head_tilt: float = 1.0  # rad, positive tilts down: the camera looks at the table
    #: Arms raised to the sides out of the camera's view: [pan, lift, uroll, elbow, froll, wflex, wroll].
    left_arm: tuple[float, ...] = (1.5, -0.3, 1.6, -1.9, 0.0, -1.0, 0.0)
    right_arm: tuple[float, ...] = (-1.5, -0.3, -1.6, -1.9, 0.0, -1.0, 0.0)
    gripper_gap: float = 0.08  # m, open


@dataclass
class SceneSpec:
    """What a task puts in the scene: the table, the robot's fixed pose, and its props in order."""

    table: TableParams = field(default_factory=TableParams)
    robot: RobotPose = field(default_factory=RobotPose)
    props: Sequence[Prop] = ()

    def __post_init__(self) -> None:
        self.props = tuple(self.props)
        names = [p.name for p in self.props]
        if len(set(names)) != len(names):
            raise ValueError(f"props must have distinct names, got {names}")
        if sum(isinstance(p, (RopeProp, ClothProp)) for p in self.props) > 1:
            raise ValueError("a scene has at most one rope or cloth (the deformable object the grippers grasp)")

    @property
    def rope_prop(self) -> RopeProp | None:
        """The scene's rope prop, if any."""
        return next((p for p in self.props if isinstance(p, RopeProp)), None)

    @property
    def deformable(self) -> RopeProp | ClothProp | None:
        """The scene's deformable object (a rope or a cloth), which the grippers grasp, if any."""
        return next((p for p in self.props if isinstance(p, (RopeProp, ClothProp))), None)

    @property
    def rope(self) -> RopeParams | None:
        """The rope's parameters, if the scene has a rope."""
        p = self.rope_prop
        return None if p is None else p.params


#: The "overview" camera: over the robot's right shoulder, looking at the table (world frame, m).
OVERVIEW_EYE = (1.55, -1.25, 1.75)
OVERVIEW_TARGET = (0.62, 0.05, 0.72)


def _vec(v) -> str:
    return " ".join(f"{x:.4f}" for x in v)


def _look_at(eye, target) -> str:
    """MJCF ``xyaxes`` of a camera at ``eye`` looking at ``target`` with the world z up."""
    f = np.asarray(target, float) - np.asarray(eye, float)
    f /= np.linalg.norm(f)
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, f)
    return _vec([*x, *y])


def room_xml(spec: SceneSpec) -> str:
    """The MJCF text of the room and the robot (no props)."""
    t = spec.table
    c = t.centre
    return f"""
<mujoco model="lfd_env_scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{TIMESTEP}" integrator="discrete" solver="Newton" cone="pyramidal"/>
  <size memory="64M"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="2048"/>
    <map znear="0.01" zfar="10"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".35 .38 .42" rgb2=".3 .33 .37" width="512" height="512"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="table" rgba="0.62 0.5 0.38 1"/>
  </asset>
  <include file="pr2.xml"/>
  <worldbody>
    <light name="key" pos="0.8 -0.8 2.5" dir="0 0.3 -1" diffuse="0.7 0.7 0.7" castshadow="true"/>
    <light name="fill" pos="-0.5 0.8 2.5" dir="0.3 -0.3 -1" diffuse="0.4 0.4 0.4" castshadow="false"/>
    <geom name="floor" type="plane" size="4 4 0.1" material="floor" contype="1" conaffinity="2"/>
    <body name="table" pos="{c[0]} {c[1]} {t.height - t.thickness / 2}">
      <geom name="table_top" type="box" size="{t.depth / 2} {t.width / 2} {t.thickness / 2}"
            material="table" friction="{t.friction} 0.005 0.0001" contype="1" conaffinity="3"/>
      <geom name="table_leg" type="box" size="0.05 0.05 {(t.height - t.thickness) / 2}"
            pos="0.1 0 {-(t.height) / 2}" material="table" contype="1" conaffinity="2"/>
    </body>
    <camera name="overview" pos="{_vec(OVERVIEW_EYE)}" xyaxes="{_look_at(OVERVIEW_EYE, OVERVIEW_TARGET)}" fovy="45"/>
    <camera name="top" pos="{c[0]} 0 2.0" xyaxes="0 -1 0 1 0 0" fovy="50"/>
  </worldbody>
</mujoco>"""


def scene_mjspec(spec: SceneSpec, room: str | None = None) -> mujoco.MjSpec:
    """The scene's ``mujoco.MjSpec``: the room and robot, then each prop attached in order.

    ``room``: the room's MJCF text in place of :func:`room_xml` (e.g. with other ``<option>``s).
    """
    assets = {"pr2.xml": asset_path("pr2", "pr2.xml").read_bytes()}
    out = mujoco.MjSpec.from_string(room_xml(spec) if room is None else room, assets)
    for prop in spec.props:
        prop.attach(out, spec.table)
    return out


def build_model(spec: SceneSpec) -> mujoco.MjModel:
    """Compile the scene."""
    return scene_mjspec(spec).compile()
