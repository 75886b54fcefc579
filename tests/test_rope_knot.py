"""Knot integrity: a loose overhand knot laid in the rope and pulled tight stays a trefoil."""

import os

import gymnasium as gym
import mujoco
import numpy as np

from lfd_env.layouts import arc_length_resample
from lfd_env.perturb import hold_vertices
from lfd_env.tasks.knots import UP
from lfd_env.topology import knot_type
from test_topology import long_knot, rope, trefoil


def _loose_overhand(length, n):
    """A loose long trefoil (about 0.55 m of rope in the knot) between straight tails along x: (n, 3)."""
    knot = long_knot(trefoil, 300, spacing=0.02)
    knot[:, 2] *= 1.5  # strands at the crossings well apart
    arc = np.linalg.norm(np.diff(knot, axis=0), axis=1).sum()
    c = rope([knot], tail=(length - arc - 0.02) / 2, n_tail=20)
    c *= length / np.linalg.norm(np.diff(c, axis=0), axis=1).sum()
    return arc_length_resample(c, n)


def test_loose_overhand_pulled_tight_stays_a_trefoil():
    env = gym.make("OverhandKnot-v0", obs_points=64, disable_env_checker=True).unwrapped
    env.reset(seed=0)
    rope_params = env.spec_scene.rope
    pts = _loose_overhand(rope_params.length, rope_params.vertices)
    gaps = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    near = np.abs(np.subtract.outer(np.arange(len(pts)), np.arange(len(pts)))) < 3
    assert gaps[~near].min() > 2 * rope_params.radius  # laid without interpenetration
    lift = env.spec_scene.table.height + rope_params.radius + 0.001 - pts[:, 2].min()
    env.physics.set_rope_vertices(pts - pts.mean(axis=0) * [1, 1, 0] + [0.6, 0.0, lift])
    mujoco.mj_forward(env.model, env.data)
    assert knot_type(env.physics.rope_vertices()) == "3_1"  # in the air: radial closure
    # Hold both ends just above the table (a loose knot with free ends can slip undone), drop it.
    handles = hold_vertices(env.physics, np.array([0, rope_params.vertices - 1]))
    env.data.mocap_pos[handles, 2] = env.spec_scene.table.height + 0.01
    env._settle(1.0)
    assert knot_type(env.physics.rope_vertices(), lift=UP) == "3_1"  # on the table: ends lifted up
    start = env.data.mocap_pos[handles].copy()
    axis = (start[1] - start[0]) / np.linalg.norm(start[1] - start[0])
    ends = np.array([-axis, axis])  # pull the ends apart along the line joining them
    n = 1500  # 3 s: pull each end 0.25 m outward (and 2 cm up)
    for i in range(1, n + 1):
        env.data.mocap_pos[handles] = start + (i / n) * (0.25 * ends + [0, 0, 0.02])
        env._physics_step_held()
        if i % 100 == 0:
            assert knot_type(env.physics.rope_vertices(), lift=UP) == "3_1", f"knot lost at step {i}"
    assert env._physics_error() is None
    r = env.physics.rope_vertices()
    span = np.linalg.norm(r[0] - r[-1])
    if os.environ.get("LFD_TEST_FRAMES"):  # look at it: LFD_TEST_FRAMES=dir pytest ...
        import imageio.v2 as imageio

        imageio.imwrite(os.path.join(os.environ["LFD_TEST_FRAMES"], "tight_overhand.png"), env.render_frame("top"))
    assert span > 0.7  # it really was pulled: the ends are far apart (0.2 m before)
    env.close()
