"""What every prop is: an object with its own MJCF model, attached to the scene under its name.

A prop's MJCF is a complete ``<mujoco>`` model of the object alone (in the world frame of the
scene it joins). :meth:`Prop.attach` parses it into its own ``mujoco.MjSpec`` and attaches that to
the scene's spec with the prefix ``"<name>/"``, so every body, geom and constraint of the prop
is named ``<name>/<its name>`` and two props cannot clash. Attaching keeps MuJoCo's element order
(the prop's bodies and constraints after those already in the scene), so a scene composed this
way compiles to the same model, number for number, as the same MJCF written out in one file
(tests/test_props.py).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from lfd_env.camera import ObjectSelector

if TYPE_CHECKING:
    from lfd_env.physics import Physics
    from lfd_env.scene import TableParams

#: The compiler settings every prop's MJCF is written for (the scene's own).
COMPILER = '<compiler angle="radian" autolimits="true"/>'


class Prop:
    """An object in the scene. Subclasses give :meth:`worldbody` (and, optionally, :meth:`equality`);
    what the head camera's cloud shows of it (:meth:`observed`) and its privileged state
    (:meth:`state_obs`) are empty unless a subclass says otherwise."""

    def __init__(self, name: str) -> None:
        if not name or "/" in name:
            raise ValueError(f"a prop's name must be non-empty and contain no '/', got {name!r}")
        self.name = name

    @property
    def prefix(self) -> str:
        """What the prop's element names are prefixed with in the scene."""
        return f"{self.name}/"

    def scoped(self, local: str) -> str:
        """The scene's name of the prop's element ``local``."""
        return self.prefix + local

    def worldbody(self, table: TableParams) -> str:
        """The prop's ``<worldbody>`` children (MJCF), for a table top ``table``."""
        raise NotImplementedError

    def equality(self) -> str:
        """The prop's ``<equality>`` children (MJCF) among its own elements."""
        return ""

    def asset(self) -> str:
        """The prop's ``<asset>`` children (MJCF), e.g. its meshes."""
        return ""

    def mjcf(self, table: TableParams) -> str:
        """The prop's whole MJCF model."""
        asset = self.asset()
        return (f'<mujoco model="{self.name}">{COMPILER}' + (f"<asset>{asset}</asset>" if asset else "")
                + f"<worldbody>{self.worldbody(table)}</worldbody><equality>{self.equality()}</equality></mujoco>")

    def attach(self, spec: mujoco.MjSpec, table: TableParams) -> None:
        """Add the prop to the scene's ``spec`` (at the end of its world body and constraints)."""
        try:
            child = mujoco.MjSpec.from_string(self.mjcf(table))
        except ValueError as e:
            raise ValueError(f"prop {self.name!r}: its MJCF does not parse: {e}") from None
        spec.attach(child, frame=spec.worldbody.add_frame(), prefix=self.prefix)

    def observed(self, model: mujoco.MjModel) -> ObjectSelector:
        """The prop's elements that the observation's point cloud shows (none by default)."""
        return ObjectSelector()

    def state_shapes(self, model: mujoco.MjModel) -> dict[str, tuple[int, ...]]:
        """Shapes of the prop's privileged observations (``obs_mode="state"``), by key."""
        return {}

    def state_obs(self, physics: Physics) -> dict[str, np.ndarray]:
        """The prop's privileged observations (float32), by key (see :meth:`state_shapes`)."""
        return {}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


def merge_selectors(selectors: list[ObjectSelector]) -> ObjectSelector:
    """One selector of every flex and geom the given ones select, in order."""
    return ObjectSelector(flexes=tuple(f for s in selectors for f in s.flexes),
                          geoms=tuple(g for s in selectors for g in s.geoms))


class MjcfProp(Prop):
    """A prop given as MJCF ``<worldbody>`` children (e.g. a fixed box or pole for a test)."""

    def __init__(self, name: str, worldbody_xml: str) -> None:
        super().__init__(name)
        self.xml = worldbody_xml

    def worldbody(self, table: TableParams) -> str:
        return self.xml
