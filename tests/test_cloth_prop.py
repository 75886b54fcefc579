"""The cloth prop (lfd_env.props.cloth): the shirt's mesh, and the shell lying and folding on the table."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import trimesh

from lfd_env.props import SHIRT_SIZES, ClothProp, Prop, ShirtParams
from lfd_env.scene import SceneSpec, TableParams, room_xml


@pytest.mark.parametrize("size", sorted(SHIRT_SIZES))
def test_the_mesh_is_the_t_outline_in_one_piece(size):
    p = SHIRT_SIZES[size]
    mesh = ClothProp(p).mesh
    nx, nb, ns, nw = p.cells()
    assert mesh.area == pytest.approx((nx * nb + 2 * ns * nw) * p.spacing ** 2)
    assert len(mesh.faces) == 2 * (nx * nb + 2 * ns * nw)
    assert mesh.is_winding_consistent
    _, per_edge = np.unique(mesh.edges_sorted, axis=0, return_counts=True)
    assert per_edge.max() == 2  # every edge in one or two triangles: a surface, no fins
    assert len(trimesh.graph.connected_components(mesh.edges)) == 1
    v = mesh.vertices
    assert np.ptp(v[:, 0]) == pytest.approx(nx * p.spacing) and np.ptp(v[:, 1]) == pytest.approx((nb + 2 * ns) * p.spacing)
    assert np.all(v[:, 2] == 0)


def test_sizes_grow_and_a_shirt_too_small_for_its_grid_is_refused():
    s, m, l = (SHIRT_SIZES[k] for k in "SML")
    for f in ("body_width", "body_length"):
        assert getattr(s, f) < getattr(m, f) < getattr(l, f)
    with pytest.raises(ValueError, match="too small"):
        ClothProp(ShirtParams(body_width=0.03, body_length=0.03))


def _scene(prop: ClothProp):
    """The table and the shirt alone (no robot), with one mocap hand to pinch a vertex."""
    table = TableParams()
    spec = mujoco.MjSpec.from_string(room_xml(SceneSpec()).replace('<include file="pr2.xml"/>', ""))
    Prop.attach(prop, spec, table)  # the shell alone: no grippers' grasp constraints without a robot
    spec.worldbody.add_body(name="hand", mocap=True, pos=[0, 0, -1])
    e = spec.add_equality(name="pinch", type=mujoco.mjtEq.mjEQ_CONNECT, objtype=mujoco.mjtObj.mjOBJ_BODY,
                          name1="hand", name2=f"{prop.name}/cloth_0", active=False)
    e.solref = [0.01, 1.0]
    m = spec.compile()
    return m, mujoco.MjData(m), table


def test_a_shirt_lies_flat_and_a_sleeve_folds_over_the_body_without_passing_through():
    prop = ClothProp(SHIRT_SIZES["L"])
    m, d, table = _scene(prop)
    mujoco.mj_forward(m, d)
    rest = prop.vertices(m, d)
    for _ in range(300):
        mujoco.mj_step(m, d)
    flat = prop.vertices(m, d)
    assert np.abs(flat[:, :2] - rest[:, :2]).max() < 1e-3  # it stays where it was laid
    assert np.ptp(flat[:, 2]) < 2e-3 and flat[:, 2].min() > table.height  # flat, on the table

    tip = prop.mesh.vertices  # the shirt's frame; the left sleeve's tip goes to the body's far side
    from lfd_env.props.cloth import shirt_keypoints

    k = shirt_keypoints(prop.mesh)["left_sleeve"]
    f = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_FLEX, prop.flex_name)
    body = m.flex_vertbodyid[m.flex_vertadr[f] + k]
    e, hand = m.equality("pinch").id, int(m.body("hand").mocapid[0])
    m.eq_obj2id[e] = body
    m.eq_data[e, :6] = 0.0  # both anchors at the body origins
    d.mocap_pos[hand] = d.xpos[body]
    d.eq_active[e] = 1
    start = d.mocap_pos[hand].copy()
    target = start - np.array([0.0, 2 * prop.params.sleeve_length, 0.0])  # the sleeve laid over the body
    n = 1000
    for i in range(1, n + 1):
        s = i / n
        d.mocap_pos[hand] = start + s * (target - start) + np.array([0, 0, 0.05 * np.sin(np.pi * s)])
        mujoco.mj_step(m, d)
    d.eq_active[e] = 0
    for _ in range(300):
        mujoco.mj_step(m, d)
    folded = prop.vertices(m, d)
    assert np.linalg.norm(folded[k, :2] - target[:2]) < 0.03
    assert folded[:, 2].min() > table.height  # nothing through the table
    # the sleeve lies on the body: its vertices over body vertices are higher than those by a shell's thickness
    sleeve = tip[:, 1] > prop.params.body_width / 2 + 1e-9
    over = folded[sleeve]
    under = folded[~sleeve]
    close = np.linalg.norm(over[:, None, :2] - under[None, :, :2], axis=2) < 0.5 * prop.params.spacing
    i, j = np.nonzero(close)
    assert len(i) > 3  # the sleeve came over the body
    assert np.all(over[i, 2] - under[j, 2] > prop.params.radius)  # on top of it, not through it
    assert d.warning.number.sum() == 0
