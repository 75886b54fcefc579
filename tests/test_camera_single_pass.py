"""One render pass per observation (issue #28): the head camera's single-pass point cloud equals
the two-pass one bit for bit, and the camera makes its GL context only when it first renders."""

import copy
import os
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import lfd_env  # noqa: F401  (registers the tasks)
from benchmarks.tie import DEMO_FILES, shipped_demos
from lfd_env.camera import CameraParams, HeadCamera, ObjectSelector
from lfd_env.demos import load_demos

SIZES = [(640, 480), (320, 240)]


def _states(task):
    """Every recorded state of the task's shipped demonstrations: each segment's start, the end."""
    lib = load_demos(shipped_demos(task), task)
    out = [s.state for d in lib.demos for s in d.segments]
    return out + [d.final_state for d in lib.demos if d.final_state is not None]


@pytest.fixture(scope="module", params=sorted(DEMO_FILES))
def task_env(request):
    env = gym.make(request.param, disable_env_checker=True).unwrapped
    yield request.param, env
    env.close()


def _same(a, b):
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_single_pass_cloud_is_bit_identical_to_two_passes(task_env, size):
    task, env = task_env
    cam = HeadCamera(env.model, CameraParams(width=size[0], height=size[1]))
    try:
        states = _states(task)
        assert len(states) >= 2  # every segment's start and the end (the plate's one segment: 2)
        for i, state in enumerate(states):
            env.set_state(state)
            base = env.physics.base_inv()
            mask1, z1 = cam._render_object_depth(env.data, env.selector)
            mask2, z2 = cam._object_depth_two_pass(env.data, env.selector)
            assert mask1.sum() > 100, (task, i)
            assert np.array_equal(mask1, mask2), (task, size, i)
            assert _same(z1, z2), (task, size, i)  # float64, same order, before the base transform
            assert _same(cam.object_points(env.data, env.selector, base),
                         cam._object_points_two_pass(env.data, env.selector, base)), (task, size, i)
    finally:
        cam.close()


def test_single_pass_with_depth_noise_and_geoms(task_env):
    """Same rng seed, same cloud; with geoms selected too (the table and anything else)."""
    task, env = task_env
    cam = HeadCamera(env.model, CameraParams(width=320, height=240, depth_noise=0.002))
    sel = ObjectSelector(flexes=env.selector.flexes, geoms=tuple(range(env.model.ngeom)))
    try:
        for state in _states(task)[:2]:
            env.set_state(state)
            base = env.physics.base_inv()
            for select in (env.selector, sel):
                a = cam.object_points(env.data, select, base, np.random.default_rng(7))
                b = cam._object_points_two_pass(env.data, select, base, np.random.default_rng(7))
                assert len(a) > 100
                assert _same(a, b)
            with pytest.raises(ValueError, match="random generator"):
                cam.object_points(env.data, env.selector, base)
    finally:
        cam.close()


def test_constructing_an_env_makes_no_gl_context():
    env = gym.make("OverhandKnot-v0", disable_env_checker=True).unwrapped
    assert env.camera._renderer is None and env._render_cam is None
    env.close()  # nothing rendered: nothing to free
    env = gym.make("OverhandKnot-v0", obs_points=64, disable_env_checker=True).unwrapped
    assert env.camera._renderer is None
    env.reset(seed=0)  # the first observation makes the renderer
    assert env.camera._renderer is not None
    env.close()


def test_camera_pickles_and_deep_copies_without_its_renderer():
    env = gym.make("OverhandKnot-v0", obs_points=64, disable_env_checker=True).unwrapped
    env.reset(seed=0)
    base = env.physics.base_inv()
    pts = env.camera.object_points(env.data, env.selector, base)
    for cam in (pickle.loads(pickle.dumps(env.camera)), copy.deepcopy(env.camera)):
        assert cam._renderer is None and env.camera._renderer is not None
        assert cam.model is not env.model and cam.model.ngeom == env.model.ngeom
        assert _same(cam.object_points(env.data, env.selector, base), pts)
        cam.close()
    env.close()


_FORK_SCRIPT = """
import gymnasium as gym, numpy as np, lfd_env
from mujoco import egl
make = lambda: gym.make("OverhandKnot-v0", obs_points=64, disable_env_checker=True)
env = make().unwrapped                       # built in the parent, never rendered there
assert env.camera._renderer is None
venv = gym.vector.AsyncVectorEnv([make, make], context="fork")  # its dummy env is built here too
obs, info = venv.reset(seed=[0, 0])
assert obs["points"].shape == (2, 64, 3) and np.array_equal(obs["points"][0], obs["points"][1])
assert (info["visible_points"] > 100).all(), info["visible_points"]
venv.close()
assert egl.EGL_DISPLAY is None, "the parent initialised EGL"
print("ok")
"""


def test_env_built_in_parent_renders_in_forked_workers():
    """AsyncVectorEnv with fork builds an env in the parent (for its spaces); no GL context is made
    there, and the forked workers render their own. A fresh interpreter, so the parent is clean."""
    if os.environ.get("MUJOCO_GL", "egl") != "egl":
        pytest.skip("checks EGL's display")
    r = subprocess.run([sys.executable, "-c", _FORK_SCRIPT], capture_output=True, text=True, timeout=300,
                       env={**os.environ, "MUJOCO_GL": "egl"})
    assert r.returncode == 0 and r.stdout.strip().endswith("ok"), r.stdout + r.stderr


@pytest.mark.parametrize("size", SIZES, ids=lambda s: f"{s[0]}x{s[1]}")
def test_cloud_without_multisampling_equals_the_scenes_four_samples(task_env, size):
    """The head camera renders without MSAA (OBSERVATION_OFFSAMPLES); the cloud is the one a
    4-sample context gives, bit for bit, on every recorded state and mid-motion frames."""
    task, env = task_env
    params = CameraParams(width=size[0], height=size[1])
    fast = HeadCamera(env.model, params)
    assert env.model.vis.quality.offsamples == 4
    ref = HeadCamera(env.model, params)
    ref._renderer = lfd_env.camera.make_renderer(env.model, size[1], size[0])  # the scene's 4 samples
    try:
        lib = load_demos(shipped_demos(task), task)
        env.set_state(lib.demos[0].segments[0].state)
        for i, state in enumerate(_states(task) + [None] * 4):
            if state is None:  # mid-motion: the arms in view, over the rope
                for a in lib.demos[0].segments[0].actions[:12]:
                    env.step(a)
            else:
                env.set_state(state)
            m1, z1 = fast._render_object_depth(env.data, env.selector)
            m2, z2 = ref._render_object_depth(env.data, env.selector)
            assert np.array_equal(m1, m2) and _same(z1, z2), (task, size, i)
    finally:
        fast.close()
        ref.close()
