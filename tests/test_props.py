"""Props (lfd_env.props): scenes composed with MjSpec compile to the same model as one MJCF file."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from lfd_env import perturb
from lfd_env.paths import asset_path
from lfd_env.props import MjcfProp, PoleParams, PoleProp, RopeParams, RopeProp, rope_xml
from lfd_env.scene import SceneSpec, TableParams, build_model, room_xml


def _one_file(spec: SceneSpec, strands: int, pole: PoleParams | None) -> mujoco.MjModel:
    """The scene written out as one MJCF file, as the scene was built before props existed."""
    bodies, eqs = perturb.handles_xml("rope_0")
    grasp = []
    for arm, palm in (("l", "l_gripper_palm_link"), ("r", "r_gripper_palm_link")):
        for k in range(strands):
            name = f"{arm}_grasp" if k == 0 else f"{arm}_grasp_{k + 1}"
            grasp.append(f'<connect name="{name}" body1="rope_0" body2="{palm}" anchor="0 0 0" active="false" '
                         'solref="0.004 1" solimp="0.95 0.99 0.001"/>')
    extra = "" if pole is None else PoleProp(pole).worldbody(spec.table)
    xml = room_xml(spec).replace("  </worldbody>", f"{extra}{bodies}{rope_xml(spec.rope)}</worldbody>"
                                 f"<equality>{''.join(grasp)}{eqs}</equality>")
    return mujoco.MjModel.from_xml_string(xml, {"pr2.xml": asset_path("pr2", "pr2.xml").read_bytes()})


def _differences(a: mujoco.MjModel, b: mujoco.MjModel) -> list[str]:
    """Numeric model fields that differ (names aside)."""
    out = []
    for k in dir(a):
        if k.startswith(("_", "name")):
            continue
        x = getattr(a, k)
        if isinstance(x, np.ndarray) and x.dtype != object:
            y = getattr(b, k)
            if x.shape != y.shape or not np.array_equal(x, y, equal_nan=True):
                out.append(k)
    for f in ("timestep", "cone", "solver", "integrator", "impratio"):
        if getattr(a.opt, f) != getattr(b.opt, f):
            out.append(f"opt.{f}")
    if not np.array_equal(a.stat.center, b.stat.center) or a.stat.extent != b.stat.extent:
        out.append("stat")
    return out


@pytest.mark.parametrize("strands, pole", [(1, None), (2, None), (1, PoleParams())])
def test_composed_scene_is_the_one_file_scene(strands, pole):
    props = (RopeProp(RopeParams(), strands),) if pole is None else (PoleProp(pole), RopeProp(RopeParams(), strands))
    spec = SceneSpec(props=props)
    composed, reference = build_model(spec), _one_file(spec, strands, pole)
    assert composed.nbody == reference.nbody and composed.neq == reference.neq
    assert _differences(composed, reference) == []


def test_prop_elements_are_named_under_the_prop():
    rope, pole = RopeProp(RopeParams()), PoleProp()
    m = build_model(SceneSpec(props=(pole, rope)))
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_FLEX, rope.flex_name) >= 0 and rope.flex_name == "rope/rope"
    assert m.body(rope.vertex_body(63)).id > m.body(rope.vertex_body(0)).id
    assert m.geom(pole.geom_name).name == "pole/pole"
    for n in rope.handle_names:  # each handle is a mocap body and its constraint
        assert m.body(n).mocapid[0] >= 0 and m.equality(n).obj2id[0] == m.body("rope/rope_0").id
    assert m.equality("l_grasp").obj1id[0] == m.body("rope/rope_0").id  # the robot's side joins both


def test_two_props_of_one_name_or_two_ropes_are_refused():
    with pytest.raises(ValueError, match="distinct names"):
        SceneSpec(props=(MjcfProp("box", ""), MjcfProp("box", "")))
    with pytest.raises(ValueError, match="at most one rope"):
        SceneSpec(props=(RopeProp(RopeParams()), RopeProp(RopeParams(), name="rope2")))
    for bad in ("", "a/b"):
        with pytest.raises(ValueError, match="prop's name"):
            MjcfProp(bad, "")


def test_a_prop_whose_mjcf_does_not_parse_is_named():
    with pytest.raises(ValueError, match="prop 'crate'"):
        build_model(SceneSpec(props=(MjcfProp("crate", "<body><geom type='box' size='oops'/></body>"),)))


def test_a_fixed_prop_sits_where_its_mjcf_puts_it():
    table = TableParams()
    m = build_model(SceneSpec(props=(PoleProp(PoleParams(x=0.6, y=0.1)),)))
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    g = m.geom("pole/pole").id
    np.testing.assert_allclose(d.geom_xpos[g], (0.6, 0.1, table.height + 0.05), atol=1e-9)
