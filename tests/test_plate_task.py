"""PlatePick-v0 (lfd_env.tasks.plate), its demonstrator and lfd-bench plate."""

import pickle

import gymnasium as gym
import numpy as np
import pytest

import lfd_env  # noqa: F401
from benchmarks import plate as bench
from benchmarks.cli import main
from lfd_env.props.plate import PlateParams, outline
from lfd_env.tasks.plate import LIFT_MIN, PLACEMENTS, PLATES, PlatePickEnv
from policies.scripted.plate_pick import PlatePickDemonstrator, rim_distance


def test_bad_plates_and_placements_are_named():
    with pytest.raises(ValueError, match="unknown plate"):
        PlatePickEnv(plate="saucer")
    with pytest.raises(ValueError, match="unknown placement"):
        PlatePickEnv(placement="far")


@pytest.mark.parametrize("placement", sorted(PLACEMENTS))
def test_placements_lie_within_their_ranges_flat_on_the_table(placement):
    env = PlatePickEnv(plate="rect", placement=placement, obs_mode="state", camera={"width": 64, "height": 48})
    (x0, x1), ys, yaw_max = PLACEMENTS[placement]
    for seed in range(8):
        obs, info = env.reset(seed=seed)
        p = obs["plate"].astype(float)
        assert x0 - 1e-3 <= p[0] <= x1 + 1e-3 and abs(p[1]) <= ys + 1e-3
        assert abs(np.rad2deg(2 * np.arctan2(p[6], p[3]))) <= yaw_max + 0.1 and abs(p[4]) + abs(p[5]) < 1e-3
        assert abs(info["lift"]) < 2e-3 and not info["is_success"] and not (info["held_left"] or info["held_right"])
    env.close()


def test_rim_distance_follows_the_outline():
    circle = outline(PlateParams())
    for a in np.linspace(0, 2 * np.pi, 7):
        assert rim_distance(circle, np.array([np.cos(a), np.sin(a)])) == pytest.approx(0.135, abs=2e-3)
    rect = outline(PlateParams(shape="rect", length=0.22, width=0.28))
    assert rim_distance(rect, np.array([1.0, 0.0])) == pytest.approx(0.11, abs=1e-3)
    assert rim_distance(rect, np.array([0.0, -1.0])) == pytest.approx(0.14, abs=1e-3)


def test_a_plate_lifted_without_a_grasp_does_not_count():
    env = PlatePickEnv(obs_mode="state", camera={"width": 64, "height": 48})
    env.reset(seed=0)
    q = env.model.joint("plate/plate").qposadr[0]
    env.data.qpos[q + 2] += 0.15
    import mujoco

    mujoco.mj_forward(env.model, env.data)
    ev = env._evaluate()
    assert ev["lift"] > LIFT_MIN and not ev["success"] and not (ev["held_left"] or ev["held_right"])
    env.close()


def test_the_demonstrator_lifts_the_plate_with_both_grippers_and_the_state_round_trips():
    env = gym.make("PlatePick-v0", plate="oval", obs_mode="state", camera={"width": 64, "height": 48})
    obs, info = env.reset(seed=5)
    pol = PlatePickDemonstrator(env)
    copy = None
    for t in range(300):
        a = pol.act(obs)
        assert not pol.done
        obs, r, term, trunc, info = env.step(a)
        if info["steady_s"] > 0 and copy is None:
            copy = pickle.loads(pickle.dumps(env.unwrapped))  # mid-hold: the steady time travels with it
            assert copy._steady_since == env.unwrapped._steady_since
            np.testing.assert_array_equal(copy.get_state(), env.unwrapped.get_state())
        if term or trunc:
            break
    assert term and r == 1.0 and info["is_success"], info
    assert info["held_left"] and info["held_right"] and info["lift"] >= LIFT_MIN and info["steady_s"] >= 1.0
    env.close()


def test_the_bench_names_what_a_failure_missed_and_its_rows_make_their_envs():
    assert bench.failed_parts({"lift": 0.02, "held_left": False, "held_right": False, "steady_s": 0.0}) == \
        ["lift", "held", "steady"]
    assert bench.failed_parts({"lift": 0.12, "held_left": True, "held_right": False, "steady_s": 0.4}) == ["steady"]
    assert bench.failed_parts({"physics_error": "x"}) == []
    assert bench.env_kwargs("round_wide") == {"plate": "round", "placement": "wide"}
    assert all(bench.env_kwargs(p)["plate"] in PLATES for p in bench.PLATES)


def test_lfd_bench_plate_runs_the_oracle_and_refuses_an_unknown_plate(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["plate", "--plates", "saucer", "--out", str(tmp_path / "x")])
    assert "unknown plates" in capsys.readouterr().err
    out = tmp_path / "run"
    assert main(["plate", "--policy", "oracle", "--plates", "rect", "--trials", "1", "--out", str(out)]) == 0
    assert "| rect | 1/1 |" in (out / "table.md").read_text()
    assert (out / "frames" / f"rect_{bench.BASE_SEED}.png").stat().st_size > 1000


def test_a_held_plate_stays_put_and_a_grasp_on_the_rim_alone_slips_out(tmp_path):
    from benchmarks import plate_grasp

    good = plate_grasp.run_trial({"inset": 0.005, "seed": 1000})
    assert good["held"] and good["lift"] >= LIFT_MIN and good["slip_mm"] < 0.5, good
    bad = plate_grasp.run_trial({"inset": -0.005, "seed": 1000})
    assert bad["highest_lift"] > 0.05 and bad["lift"] < 0.01 and not bad["held"], bad  # it rose, then slipped out
    from benchmarks import meta

    md = plate_grasp.table_markdown([good, bad], {**meta.header(), "seeds": [1000]})
    assert "| 5 | 1000 | yes |" in md and "| -5 | 1000 | no |" in md


def test_the_speed_section_measures_every_plate():
    from benchmarks.speed import SECTIONS
    from benchmarks.speed import plate as speed

    assert "plate" in SECTIONS
    sec = speed.run(quick=True)
    assert [r["plate"] for r in sec.rows] == list(PLATES)
    assert all(0 < r["env / physics limit"] <= 1.5 and r["env steps/s"] > 0 for r in sec.rows)
