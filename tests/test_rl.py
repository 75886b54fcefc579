"""RL baselines (policies.rl, benchmarks.rl): the PointNet extractor, a smoke run of each algorithm,
its learning curves, and the trained model evaluated like any policy."""

import json

import gymnasium as gym
import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("stable_baselines3")

from benchmarks.rl.plot import plot  # noqa: E402
from benchmarks.rl.train import train  # noqa: E402
from policies.rl.features import PointNetExtractor  # noqa: E402

SMOKE = {"ppo": {"n_steps": 32, "batch_size": 16, "n_epochs": 1},
         "sac": {"learning_starts": 16, "buffer_size": 1000, "batch_size": 16}}


def test_pointnet_features_do_not_depend_on_the_points_order():
    space = gym.spaces.Dict({"points": gym.spaces.Box(-5, 5, (50, 3)), "robot": gym.spaces.Box(-5, 5, (16,)),
                             "rope": gym.spaces.Box(-5, 5, (64, 3))})
    net = PointNetExtractor(space)
    obs = {k: torch.as_tensor(np.stack([s.sample() for _ in range(2)])) for k, s in space.spaces.items()}
    a = net(obs)
    assert a.shape == (2, net.features_dim) == (2, 128 + 2 * 64)
    shuffled = dict(obs, points=obs["points"][:, torch.randperm(50)])
    assert torch.allclose(a, net(shuffled), atol=1e-6)
    moved = dict(obs, points=obs["points"] + 0.5)
    assert not torch.allclose(a, net(moved))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for algo in ("ppo", "sac"):
        d = tmp_path_factory.mktemp(algo)
        train(algo, "OverhandKnot-v0", "pointcloud", "dense", 64, seed=0, out=d, overrides=SMOKE[algo], episode_steps=16)
        out[algo] = d
    return out


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_a_smoke_run_leaves_a_model_its_log_and_its_description(runs, algo):
    d = runs[algo]
    run = json.loads((d / "run.json").read_text())
    assert run["algo"] == algo and run["steps"] == 64 and run["seed"] == 0
    assert (d / "model.zip").is_file() and list((d / "checkpoints").glob("*.zip"))
    lines = (d / "monitor.csv").read_text().splitlines()
    assert len(lines) == 2 + 64 // 16  # SB3's JSON header, the columns, one line per episode
    with pytest.raises(ValueError, match="already holds a run"):
        train(algo, "OverhandKnot-v0", "pointcloud", "dense", 64, seed=0, out=d, overrides=SMOKE[algo])


def test_learning_curves_are_drawn(runs, tmp_path):
    png = plot([runs["ppo"], runs["sac"]], tmp_path / "curves.png")
    assert png.stat().st_size > 10_000
    with pytest.raises(ValueError, match="no run.json"):
        plot([tmp_path], tmp_path / "x.png")


def test_a_trained_model_is_evaluated_as_a_policy(runs, tmp_path):
    from benchmarks.evaluate import run as evaluate
    from policies.rl import SB3Policy

    path = runs["ppo"] / "model.zip"
    kwargs = json.loads((runs["ppo"] / "run.json").read_text())["eval_env_kwargs"]
    s = evaluate("policies.rl:SB3Policy", ["OverhandKnot-v0"], ["table1-3cm"], tmp_path / "ev",
                 policy_kwargs={"path": str(path)}, episodes=1, max_steps=3, env_kwargs=kwargs)
    assert s["cells"][0]["episodes"] == 1
    row = json.loads((tmp_path / "ev" / "episodes.jsonl").read_text().splitlines()[0])
    assert row["error"] is None and row["steps"] == 3
    env = gym.make("OverhandKnot-v0", disable_env_checker=True)  # joint control: not the model's actions
    with pytest.raises(ValueError, match="control_mode"):
        SB3Policy(env, str(path))
    env.close()


def test_the_command_line_refuses_bad_input(capsys):
    from benchmarks.cli import main

    with pytest.raises(SystemExit):
        main(["rl", "train", "--algo", "dqn", "--task", "OverhandKnot-v0", "--steps", "10"])
    assert "invalid choice" in capsys.readouterr().err
    assert main(["rl", "train", "--algo", "ppo", "--task", "OverhandKnot-v0,SquareKnot-v0", "--steps", "10"]) == 2
    assert "one task" in capsys.readouterr().err
    assert main(["rl", "plot", "/nonexistent"]) == 2
