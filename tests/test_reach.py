"""The reach job on the FULL scenarios/reach.yaml (hesitations included):
the arms reach the box the person carries in, together, a few millimetres
off its faces, before it stops, and stay there while it sways; without
hitting each other or leaving their joint limits.

Three seeds chosen for what they exercise (the draws are the scenario's):
seed 1 hesitates late (1.9 s) and stops late (3.2 s); seed 4 hesitates
twice and stops early (2.53 s; it used to arrive after the box had
stopped); seed 2 has no hesitation and comes in fastest (its pads used to
fly past the box and fall 6 cm behind).  The run is cut at 4 s (every
seed's box has stopped by 3.3 s).  All ten seeds: benchmarks/bench_reach.py."""

import json
from pathlib import Path

import numpy as np
import pytest

from drake_handover.jobs.reach import run
from drake_handover.jobs.reach_metrics import (ARRIVAL_TOL, STAY_TOL,
                                               _arrival_time)
from drake_handover.results import RunOptions
from drake_handover.scenario import ScenarioError, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SEEDS = [1, 2, 4]
CUT = "duration_s: 4.0"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for seed in SEEDS:
        scenario = load_scenario(SCENARIOS / "reach.yaml",
                                 scenario_text=CUT, seed=seed)
        folder = tmp_path_factory.mktemp(f"reach{seed}")
        out[seed] = (scenario, run(scenario, RunOptions(
            out_dir=folder, progress=False)), folder)
    return out


@pytest.mark.parametrize("seed", SEEDS)
def test_pads_arrive_together_before_the_box_stops(runs, seed):
    scenario, m, _ = runs[seed]
    # Arrival = within 1 cm of standoff and never more than 2 cm off
    # again (a fly-by does not count).
    assert m["arrived_before_box_stopped"], m
    assert m["arrival_time_left_s"] < m["box_stop_time_s"]
    assert m["arrival_time_right_s"] < m["box_stop_time_s"]
    assert m["arrival_time_gap_s"] < 0.2
    assert m["max_error_after_arrival_m"] <= STAY_TOL
    # Once the approach is over they stay within 1 cm while the box sways.
    assert m["max_tracking_error_m"] < ARRIVAL_TOL
    # The first touch of the 1 cm ball does not overshoot by more than
    # 2.5 cm (it was 6 cm with the authors' exponential gamma).
    assert m["max_overshoot_m"] < 0.025


@pytest.mark.parametrize("seed", SEEDS)
def test_arms_keep_apart_and_within_limits(runs, seed):
    scenario, m, _ = runs[seed]
    assert m["min_arm_arm_distance_m"] >= scenario.ik.safety_distance
    assert m["max_joint_limit_violation_rad"] == 0.0


def test_runs_differ_between_seeds_and_write_their_plot(runs):
    arrivals = {runs[s][1]["arrival_time_left_s"] for s in SEEDS}
    assert len(arrivals) > 1
    for seed in SEEDS:
        folder = runs[seed][2]
        assert (folder / "reach_distances.png").stat().st_size > 1000


def test_arrival_ignores_a_fly_by():
    t = np.arange(10) * 0.1
    err = np.array([0.2, 0.05, 0.005, 0.03, 0.025, 0.012, 0.008, 0.015,
                    0.009, 0.007])
    # The first entry (0.2 s) is followed by a 3 cm excursion: arrival is
    # the entry after it (0.6 s); a wobble within 2 cm is tolerated.
    assert _arrival_time(t, err) == pytest.approx(0.6)
    assert np.isnan(_arrival_time(t, np.full(10, 0.015)))


def test_cli_writes_metrics(tmp_path, scenarios_dir):
    from drake_handover.cli import main
    rc = main(["run", str(scenarios_dir / "reach.yaml"), "--quiet",
               "--out", str(tmp_path), "--scenario_text",
               "{duration_s: 0.05}"])
    assert rc == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("arrival_time_gap_s", "max_tracking_error_m",
                "min_arm_arm_distance_m", "max_joint_limit_violation_rad",
                "saturated_steps", "max_overshoot_m"):
        assert key in m


def test_reach_without_the_person_is_a_scenario_error(scenarios_dir):
    scenario = load_scenario(scenarios_dir / "reach.yaml",
                             scenario_text="operator: {enabled: false}")
    with pytest.raises(ScenarioError, match="operator.enabled"):
        run(scenario, RunOptions(out_dir=".", progress=False))


def test_bad_gamma_power_is_a_scenario_error(scenarios_dir):
    with pytest.raises(ScenarioError, match="planner.gamma_power"):
        load_scenario(scenarios_dir / "reach.yaml",
                      scenario_text="planner: {gamma_power: 2.0}")
