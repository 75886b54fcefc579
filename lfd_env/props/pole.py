"""The pole prop: a short vertical cylinder fixed to the table top (the clove hitch is tied round it)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from lfd_env.props.base import Prop

if TYPE_CHECKING:
    from lfd_env.scene import TableParams


@dataclass(frozen=True)
class PoleParams:
    """The pole, in the robot base frame (m).

    Short enough that a top-down gripper (about 18 cm from fingertips to wrist) reaches round
    behind it with the forearm passing over its top; 4 cm thick, so that a wrap of the 1.2 cm
    rope bends it no tighter than 2.6 cm radius.
    """

    x: float = 0.64  # axis, base frame
    y: float = 0.0
    radius: float = 0.02
    height: float = 0.10  # above the table top
    friction: float = 0.8


#: Geom of the pole. It collides with the rope (the flex has contype 1) and with the robot
#: (contype 2), like the table top; the trajectory optimiser sees it as a world obstacle.
_POLE_XML = """<body name="pole" pos="{x:.4f} {y:.4f} {z:.4f}">
      <geom name="pole" type="cylinder" size="{r:.4f} {hh:.4f}" rgba="0.25 0.45 0.75 1"
            friction="{f} 0.005 0.0001" contype="1" conaffinity="3"/>
    </body>"""


class PoleProp(Prop):
    """A pole standing on the table top; its body and geom are ``<name>/pole`` in the scene.

    The base frame's x and y are the world's (the robot stands at the world origin).
    """

    def __init__(self, params: PoleParams = PoleParams(), name: str = "pole") -> None:
        super().__init__(name)
        self.params = params

    @property
    def geom_name(self) -> str:
        """The pole geom's name in the scene."""
        return self.scoped("pole")

    def worldbody(self, table: TableParams) -> str:
        p = self.params
        return _POLE_XML.format(x=p.x, y=p.y, z=table.height + p.height / 2, r=p.radius, hh=p.height / 2, f=p.friction)
