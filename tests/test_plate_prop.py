"""The plate prop (lfd_env.props.plate): its meshes, and a plate lying on the table, seen and still."""

import numpy as np
import pytest

from lfd_env.env import LfdEnv
from lfd_env.props.plate import PlateParams, PlateProp, outline, plate_mesh, plate_parts
from lfd_env.scene import SceneSpec


@pytest.mark.parametrize("shape,length,width", [("round", 0.27, 0.27), ("round", 0.21, 0.21),
                                                ("oval", 0.30, 0.22), ("rect", 0.28, 0.20)])
def test_the_plate_is_closed_convex_parts_of_a_dish_of_the_stated_size(shape, length, width):
    p = PlateParams(shape=shape, length=length, width=width)
    parts = plate_parts(p)
    assert len(parts) == p.segments + 1 and all(m.is_watertight and m.is_convex for m in parts)
    m = plate_mesh(p)
    lo, hi = m.bounds
    size = hi - lo
    expect_x = width if shape == "round" else length
    np.testing.assert_allclose(size, [expect_x, width, p.height], atol=2e-3)
    assert lo[2] == 0.0
    foot = m.vertices[np.isclose(m.vertices[:, 2], 0.0)]
    assert np.ptp(foot[:, 1]) == pytest.approx(p.foot * width, abs=2e-3)  # the underside rises to the rim
    # under the rim's edge there is room: a vertical line just inside the rim meets the wall only
    # near the top
    column = np.c_[np.zeros(50), np.full(50, 0.5 * width - 0.01), np.linspace(0.0, p.height, 50)]
    solid = np.zeros(50, bool)
    for part in parts:  # inside a convex part: behind every face's plane
        d = np.einsum(
            "pfk,fk->pf", column[:, None, :] - part.triangles[None, :, 0, :], part.face_normals)
        solid |= (d <= 1e-9).all(axis=1)
    assert solid.any() and column[solid, 2].min() > 0.6 * p.height


def test_outlines_are_centred_and_the_rect_has_rounded_corners():
    for shape in ("round", "oval", "rect"):
        o = outline(PlateParams(shape=shape, length=0.3, width=0.2))
        np.testing.assert_allclose(0.5 * (o.max(axis=0) + o.min(axis=0)), 0.0, atol=1e-3)
    o = outline(PlateParams(shape="rect", length=0.3, width=0.2, corner=0.03))
    assert np.linalg.norm(o, axis=1).max() < np.hypot(0.15, 0.10) - 0.005  # the corners are cut


@pytest.mark.parametrize("kw,match", [({"shape": "square"}, "unknown plate shape"), ({"width": -0.1}, "width"),
                                      ({"mass": float("nan")}, "mass"), ({"foot": 1.0}, "foot"),
                                      ({"shape": "rect", "corner": 0.2}, "corner")])
def test_bad_plates_are_named(kw, match):
    with pytest.raises(ValueError, match=match):
        PlateParams(**kw)


class _PlateOnTable(LfdEnv):
    """A test scene: the plate where the prop lays it."""

    def _scene_spec(self) -> SceneSpec:
        return SceneSpec(props=(PlateProp(PlateParams(shape="oval", length=0.30, width=0.22)),))

    def _layout(self, rng: np.random.Generator) -> None:
        pass

    def _evaluate(self) -> dict:
        return {"success": False}


def test_a_plate_lies_still_on_the_table_is_seen_and_its_pose_is_its_state():
    env = _PlateOnTable(obs_mode="state", camera={"width": 320, "height": 240})
    obs, info = env.reset(seed=0)
    start = obs["plate"].copy()
    for _ in range(10):  # 1 s, the arms holding still
        obs, *_ = env.step(env.hold_action())
    assert np.linalg.norm(obs["plate"][:3] - start[:3]) < 5e-4
    np.testing.assert_allclose(np.abs(obs["plate"][3:]), [1, 0, 0, 0], atol=1e-3)  # flat
    body = env.model.body("plate/plate").id
    assert env.data.xpos[body][2] == pytest.approx(env.spec_scene.table.height, abs=1e-3)  # the foot on the top
    pts = obs["points"]
    centre = obs["plate"][:3]
    assert np.all(np.abs(pts[:, 0] - centre[0]) <= 0.15 + 0.01) and np.all(np.abs(pts[:, 1] - centre[1]) <= 0.11 + 0.01)
    assert np.all((pts[:, 2] >= centre[2] - 0.005) & (pts[:, 2] <= centre[2] + 0.03 + 0.005))
    env.close()
