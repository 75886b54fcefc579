"""Props: the objects a task puts in the scene, each with its own MJCF (:class:`Prop`).

- :class:`RopeProp`: the rope, with its perturbation handles and grasp constraints;
- :class:`PoleProp`: a vertical pole fixed to the table (the clove hitch's);
- :class:`ClothProp`: a T-shirt, a 2-D shell (:mod:`lfd_env.props.cloth`; ShirtFold-v0's);
- :class:`PlateProp`: a rigid dinner plate with a free joint, round, oval or rect
  (:mod:`lfd_env.props.plate`; PlatePick-v0's);
- :class:`MjcfProp`: any fixed object given as MJCF (tests, experiments).
"""

from lfd_env.props.base import MjcfProp, Prop
from lfd_env.props.cloth import SHIRT_SIZES, ClothProp, ShirtParams
from lfd_env.props.plate import PlateParams, PlateProp
from lfd_env.props.pole import PoleParams, PoleProp
from lfd_env.props.rope import ROLLING_RESISTANCE, RopeParams, RopeProp, rope_xml

__all__ = ["SHIRT_SIZES", "ClothProp", "ShirtParams", "MjcfProp", "PlateParams", "PlateProp", "PoleParams", "PoleProp", "Prop", "ROLLING_RESISTANCE", "RopeParams", "RopeProp", "rope_xml"]
