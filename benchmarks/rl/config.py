"""Every hyperparameter of the RL baselines, in one file (CleanRL and the SB3 zoo keep theirs so).

The env settings make a step cheap enough for learning on two CPU cores: the head camera at
160x120 (about 250 visible rope points, resampled to 256), end-effector control with a gripper
opening per arm (``pd_ee_delta_pose``: 2 cm and 0.1 rad per step at most), the dense reward, and
episodes of 200 steps (20 s).
"""

from __future__ import annotations

from typing import Any

ENV: dict[str, Any] = {"control_mode": "pd_ee_delta_pose", "obs_points": 256, "reward_mode": "dense",
                       "camera": {"width": 160, "height": 120}}
EPISODE_STEPS = 200

ALGOS: dict[str, dict[str, Any]] = {
    "ppo": {"n_steps": 1024, "batch_size": 64, "n_epochs": 10, "learning_rate": 3e-4, "gamma": 0.99,
            "gae_lambda": 0.95, "ent_coef": 0.0, "clip_range": 0.2},
    "sac": {"buffer_size": 100_000, "batch_size": 256, "learning_rate": 3e-4, "gamma": 0.99, "tau": 0.005,
            "learning_starts": 1000, "train_freq": 1, "gradient_steps": 1},
}
FEATURES: dict[str, Any] = {"point_sizes": (64, 128), "other_size": 64}
NET_ARCH = [256, 256]
