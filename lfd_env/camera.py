"""The head camera's point cloud: depth + segmentation rendering, back-projected into the base frame.

Rays (``mj_ray``) do not see flexes, the renderer does (DESIGN.md), so the cloud comes from the
renderer's depth and segmentation images. MuJoCo's depth image is the distance along the
camera's optical axis, in metres.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import mujoco
import numpy as np

#: Reference: PR2.md, Kinect range 0.01..5 m.
KINECT_RANGE = (0.01, 5.0)  # m


def make_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A MuJoCo renderer, with a clear error when no OpenGL backend could be loaded."""
    try:
        return mujoco.Renderer(model, height, width)
    except mujoco.FatalError as e:
        raise RuntimeError(
            "MuJoCo could not create an OpenGL context for the head camera "
            f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', 'unset')}). On a machine without a display set "
            "MUJOCO_GL=egl (or osmesa) before mujoco is first imported, e.g. import lfd_env before "
            f"mujoco, and install the GL libraries (bash scripts/setup.sh). Original error: {e}") from None


@dataclass(frozen=True)
class CameraParams:
    """Resolution and noise of the head camera's depth image.

    The default is the Kinect's 640x480: at 1.2 m a pixel is about 2 mm, so the 1.2 cm rope is
    about 6 pixels wide and a 1.5 m rope gives some 4,000 points. 320x240 renders faster.
    """

    width: int = 640
    height: int = 480
    depth_noise: float = 0.0  # m, standard deviation of Gaussian noise on depth (off by default)
    name: str = "head_camera"


@dataclass(frozen=True)
class ObjectSelector:
    """Which rendered objects belong to the task: flex ids and geom ids."""

    flexes: tuple[int, ...] = ()
    geoms: tuple[int, ...] = ()


class HeadCamera:
    """Renders the head camera and turns its depth into task-object points in the base frame."""

    def __init__(self, model: mujoco.MjModel, params: CameraParams = CameraParams()) -> None:
        self.model = model
        self.params = params
        self.cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, params.name)
        if self.cam_id < 0:
            raise ValueError(f"the model has no camera named {params.name!r}")
        self._renderer = make_renderer(model, params.height, params.width)
        fovy = np.deg2rad(model.cam_fovy[self.cam_id])
        self._f = 0.5 * params.height / np.tan(0.5 * fovy)  # focal length in pixels
        u = np.arange(params.width) + 0.5 - 0.5 * params.width
        v = np.arange(params.height) + 0.5 - 0.5 * params.height
        self._uu, self._vv = np.meshgrid(u / self._f, -v / self._f)

    def close(self) -> None:
        """Free the renderer's GL context."""
        self._renderer.close()

    def render_depth_and_segmentation(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Depth (H, W) in metres and segmentation (H, W, 2) = (object id, object type)."""
        r = self._renderer
        r.update_scene(data, camera=self.cam_id)
        r.enable_depth_rendering()
        depth = r.render().copy()
        r.disable_depth_rendering()
        r.enable_segmentation_rendering()
        seg = r.render().copy()
        r.disable_segmentation_rendering()
        return depth, seg

    def object_points(self, data: mujoco.MjData, select: ObjectSelector,
                      world_to_base: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """All pixels of the selected objects as points (M, 3) in the base frame.

        Args:
            data: simulator data (kinematics must be current).
            select: the task's objects.
            world_to_base: 4x4 transform from world to the robot base frame.
            rng: random generator for depth noise (required when ``depth_noise > 0``).
        """
        depth, seg = self.render_depth_and_segmentation(data)
        mask = np.zeros(depth.shape, dtype=bool)
        oid, otype = seg[..., 0], seg[..., 1]
        for f in select.flexes:
            mask |= (otype == int(mujoco.mjtObj.mjOBJ_FLEX)) & (oid == f)
        if select.geoms:
            mask |= (otype == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(oid, select.geoms)
        z = depth[mask].astype(np.float64)
        if self.params.depth_noise > 0:
            if rng is None:
                raise ValueError("depth noise needs a random generator")
            z = z + rng.normal(0.0, self.params.depth_noise, size=z.shape)
        keep = (z > KINECT_RANGE[0]) & (z < KINECT_RANGE[1])
        z = z[keep]
        cam = np.stack([self._uu[mask][keep] * z, self._vv[mask][keep] * z, -z], axis=1)
        R = data.cam_xmat[self.cam_id].reshape(3, 3)
        world = cam @ R.T + data.cam_xpos[self.cam_id]
        return world @ world_to_base[:3, :3].T + world_to_base[:3, 3]


def resample(points: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Exactly ``n`` points: a random subset without replacement, or with repeats if too few.

    An empty cloud gives ``n`` zeros (the caller reports how many points were visible).
    """
    m = len(points)
    if m == 0:
        return np.zeros((n, 3), dtype=np.float32)
    idx = rng.choice(m, size=n, replace=m < n)
    return points[idx].astype(np.float32)
