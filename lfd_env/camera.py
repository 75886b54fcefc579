"""The head camera's point cloud: depth + segmentation rendering, back-projected into the base frame.

Rays (``mj_ray``) do not see flexes, the renderer does (docs/simulation.md), so the cloud comes from the
renderer's depth and segmentation images. MuJoCo's depth image is the distance along the
camera's optical axis, in metres.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import mujoco
import numpy as np

#: The Kinect's depth range (docs/robot.md).
KINECT_RANGE = (0.01, 5.0)  # m
#: Multisamples of the head camera's offscreen buffer (the scene's own, 4, stays for pictures).
OBSERVATION_OFFSAMPLES = 0


class ForkedAfterRenderError(RuntimeError):
    """This process was forked from one that had already rendered: its GL state is unusable."""


#: Whether this process has made a GL context, and whether it was forked from one that had.
_GL_STATE = {"rendered": False, "forked_after_render": False}


def _after_fork_in_child() -> None:
    _GL_STATE["forked_after_render"] = _GL_STATE["rendered"]


os.register_at_fork(after_in_child=_after_fork_in_child)


def make_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """A MuJoCo renderer, with a clear error when no OpenGL backend could be loaded.

    A process forked from one that has already rendered inherits the GL driver's state without
    its threads, and a context made there hangs forever (EGL and OSMesa alike, measured): that
    case raises :class:`ForkedAfterRenderError` instead. Environments made before anything
    renders fork fine (their renderers are made on first use), as do spawned processes.
    """
    if _GL_STATE["forked_after_render"]:
        raise ForkedAfterRenderError(
            "this process was forked from one that had already rendered with MuJoCo, and a GL context "
            "made here would hang; start workers with the 'spawn' or 'forkserver' method (e.g. "
            "gym.make_vec(..., vectorization_mode='async', vector_kwargs={'context': 'spawn'})), or "
            "create and fork the environments before the parent renders anything")
    try:
        r = mujoco.Renderer(model, height, width)
        _GL_STATE["rendered"] = True
        return r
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
    """Renders the head camera and turns its depth into task-object points in the base frame.

    The renderer (and with it the OpenGL context) is made on first use, not here: an env can be
    built in one process and forked (e.g. Gymnasium's ``AsyncVectorEnv`` with ``fork``) before
    any context exists, and :meth:`close` is free when nothing was rendered. Pickling or
    deep-copying a camera drops its renderer (``__getstate__``); the copy makes its own on first
    use. The model itself pickles (``mujoco.MjModel`` supports it).
    """

    def __init__(self, model: mujoco.MjModel, params: CameraParams = CameraParams()) -> None:
        self.model = model
        self.params = params
        self.cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, params.name)
        if self.cam_id < 0:
            raise ValueError(f"the model has no camera named {params.name!r}")
        self._renderer: mujoco.Renderer | None = None
        fovy = np.deg2rad(model.cam_fovy[self.cam_id])
        self._f = 0.5 * params.height / np.tan(0.5 * fovy)  # focal length in pixels
        u = np.arange(params.width) + 0.5 - 0.5 * params.width
        v = np.arange(params.height) + 0.5 - 0.5 * params.height
        self._uu, self._vv = np.meshgrid(u / self._f, -v / self._f)

    @property
    def renderer(self) -> mujoco.Renderer:
        """The camera's renderer, made (with its GL context) on first use.

        Its context has no multisampling (:data:`OBSERVATION_OFFSAMPLES`): the segmentation pass
        the cloud comes from does not blend samples, so the cloud is the same bit for bit as with
        the scene's 4 samples (tests/test_camera_single_pass.py), and rendering it takes about
        half the time on a CPU renderer.
        """
        if self._renderer is None:
            q = self.model.vis.quality
            samples = q.offsamples
            q.offsamples = OBSERVATION_OFFSAMPLES  # read when the context is made
            try:
                self._renderer = make_renderer(self.model, self.params.height, self.params.width)
            finally:
                q.offsamples = samples
        return self._renderer

    def close(self) -> None:
        """Free the renderer's GL context, if one was made (a later render makes a new one)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_renderer"] = None  # a GL context does not pickle; the copy makes its own
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    def render_depth_and_segmentation(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Depth (H, W) in metres and segmentation (H, W, 2) = (object id, object type).

        Two render passes (``mujoco.Renderer``'s depth, then its segmentation); whole images, for
        tests and pictures. :meth:`object_points` renders once and converts only the object's pixels.
        """
        r = self.renderer
        r.update_scene(data, camera=self.cam_id)
        r.enable_depth_rendering()
        depth = r.render().copy()
        r.disable_depth_rendering()
        r.enable_segmentation_rendering()
        seg = r.render().copy()
        r.disable_segmentation_rendering()
        return depth, seg

    def _render_object_depth(self, data: mujoco.MjData, select: ObjectSelector) -> tuple[np.ndarray, np.ndarray]:
        """One render pass: the selected objects' pixel mask (H, W) and their depth (float64, in
        the mask's row-major order), equal bit for bit to masking the two-pass images.

        The frame is rendered as ``mujoco.Renderer.render`` renders its depth and segmentation
        passes (both set ``mjRND_SEGMENT`` and ``mjRND_IDCOLOR``, so the two passes draw the same
        frame), and the colour (segmentation ids) and depth buffers are read from that one frame.
        The nonlinear depth is converted to metres as ``mujoco.Renderer`` does (float32 planes,
        float64 arithmetic, cast to float32), but only at the object's pixels. Uses the
        renderer's ``_scene``, ``_mjr_context``, ``_rect`` and ``_gl_context`` (mujoco 4.0.1;
        tests/test_camera_single_pass.py checks the result against the two-pass path).
        """
        r = self.renderer
        r.update_scene(data, camera=self.cam_id)
        scene, con = r.scene, r._mjr_context
        if con is None:
            raise RuntimeError("render cannot be called after close.")
        h, w = self.params.height, self.params.width
        rgb = np.empty((h, w, 3), dtype=np.uint8)
        raw = np.empty((h, w), dtype=np.float32)
        flags = scene.flags.copy()
        try:
            scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
            scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
            if r._gl_context:
                r._gl_context.make_current()
            mujoco.mjr_render(r._rect, scene, con)
            mujoco.mjr_readPixels(rgb, raw, r._rect, con)
        finally:
            np.copyto(scene.flags, flags)
        if r._gl_context:  # EGL, OSMesa and GLFW images are bottom-up (as mujoco.Renderer flips them)
            rgb, raw = rgb[::-1], raw[::-1]

        # Segmentation colour -> scene geom: colour value s is scene geom segid s - 1.
        segids = []
        flex, geom = int(mujoco.mjtObj.mjOBJ_FLEX), int(mujoco.mjtObj.mjOBJ_GEOM)
        for g in scene.geoms[:scene.ngeom]:
            if g.segid != -1 and ((g.objtype == flex and g.objid in select.flexes)
                                  or (g.objtype == geom and g.objid in select.geoms)):
                segids.append(g.segid + 1)
        if len(segids) == 1:  # compare the colour's three bytes (no whole-image integer decode)
            s0 = segids[0]
            mask = rgb[..., 0] == (s0 & 0xFF)
            mask &= rgb[..., 1] == ((s0 >> 8) & 0xFF)
            mask &= rgb[..., 2] == ((s0 >> 16) & 0xFF)
        else:
            rgb32 = rgb.astype(np.int32)
            seg = rgb32[..., 0] | (rgb32[..., 1] << 8) | (rgb32[..., 2] << 16)
            mask = np.isin(seg, np.array(segids, dtype=np.int32))

        # Depth -> metres, exactly as mujoco.Renderer.render (depth mode) does, at the mask only.
        extent = self.model.stat.extent
        near = self.model.vis.map.znear * extent
        far = self.model.vis.map.zfar * extent
        zfar, znear = np.float32(far), np.float32(near)
        z64 = raw[mask].astype(np.float64)
        if scene.camera[0].orthographic:
            z64 = zfar - z64 * (zfar - znear)
        else:
            c_coef = -(zfar + znear) / (zfar - znear)
            d_coef = -(np.float32(2) * zfar * znear) / (zfar - znear)
            c_coef = np.float32(-0.5) * c_coef - np.float32(0.5)
            d_coef = np.float32(-0.5) * d_coef
            z64 = d_coef / (z64 + c_coef)
        return mask, z64.astype(np.float32).astype(np.float64)

    def _object_depth_two_pass(self, data: mujoco.MjData, select: ObjectSelector) -> tuple[np.ndarray, np.ndarray]:
        """Reference for :meth:`_render_object_depth`: the same from two whole-image passes."""
        depth, seg = self.render_depth_and_segmentation(data)
        mask = np.zeros(depth.shape, dtype=bool)
        oid, otype = seg[..., 0], seg[..., 1]
        for f in select.flexes:
            mask |= (otype == int(mujoco.mjtObj.mjOBJ_FLEX)) & (oid == f)
        if select.geoms:
            mask |= (otype == int(mujoco.mjtObj.mjOBJ_GEOM)) & np.isin(oid, select.geoms)
        return mask, depth[mask].astype(np.float64)

    def object_points(self, data: mujoco.MjData, select: ObjectSelector,
                      world_to_base: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """All pixels of the selected objects as points (M, 3) in the base frame (one render pass).

        Args:
            data: simulator data (kinematics must be current).
            select: the task's objects.
            world_to_base: 4x4 transform from world to the robot base frame.
            rng: random generator for depth noise (required when ``depth_noise > 0``).
        """
        return self._points(data, *self._render_object_depth(data, select), world_to_base, rng)

    def _object_points_two_pass(self, data: mujoco.MjData, select: ObjectSelector,
                                world_to_base: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """:meth:`object_points` from two whole-image render passes (the implementation before
        issue #28), kept as the reference the single pass must equal bit for bit."""
        return self._points(data, *self._object_depth_two_pass(data, select), world_to_base, rng)

    def _points(self, data: mujoco.MjData, mask: np.ndarray, z: np.ndarray, world_to_base: np.ndarray,
                rng: np.random.Generator | None) -> np.ndarray:
        """Back-project the masked pixels at depths ``z`` (float64) into the base frame."""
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


#: How the visible points are reduced to the observation's fixed count.
SAMPLING_MODES = ("stride", "random")


def resample(points: np.ndarray, n: int, rng: np.random.Generator | None = None,
             mode: str = "random") -> np.ndarray:
    """Exactly ``n`` of ``points`` (in the camera's pixel order).

    ``"stride"``: evenly spaced in pixel order (every ``m / n``-th point; cyclic repeats if there
    are fewer than ``n``), so the same scene always gives the same cloud. ``"random"``: a random
    subset without replacement (with repeats if too few), drawn from ``rng``.

    An empty cloud gives ``n`` zeros (the caller reports how many points were visible).
    """
    m = len(points)
    if m == 0:
        return np.zeros((n, 3), dtype=np.float32)
    if mode == "stride":
        idx = (np.arange(n) * m) // n if m >= n else np.arange(n) % m
    elif mode == "random":
        if rng is None:
            raise ValueError("random resampling needs a random generator")
        idx = rng.choice(m, size=n, replace=m < n)
    else:
        raise ValueError(f"unknown sampling mode {mode!r}; supported: {SAMPLING_MODES}")
    return points[idx].astype(np.float32)
