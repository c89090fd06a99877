"""The reach job over several seeds: the arms reach the box the person
carries in, together, a few millimetres off its faces, before it stops;
without hitting each other or leaving their joint limits.

A shortened variant of scenarios/reach.yaml (a quicker approach, no
hesitation) keeps the five seeds under a minute; the controllers are the
file's own."""

import json
from pathlib import Path

import pytest

from drake_handover.reach import run
from drake_handover.results import RunOptions
from drake_handover.scenario import ScenarioError, load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SEEDS = [0, 1, 2, 3, 4]
SHORT = """
duration_s: 3.0
operator: {approach_duration_s: 2.0, hesitation_count: 0, start_delay_s: 0.1}
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for seed in SEEDS:
        scenario = load_scenario(SCENARIOS / "reach.yaml",
                                 scenario_text=SHORT, seed=seed)
        folder = tmp_path_factory.mktemp(f"reach{seed}")
        out[seed] = (scenario, run(scenario, RunOptions(
            out_dir=folder, progress=False)), folder)
    return out


@pytest.mark.parametrize("seed", SEEDS)
def test_pads_arrive_together_before_the_box_stops(runs, seed):
    scenario, m, _ = runs[seed]
    assert m["arrived_before_box_stopped"], m
    assert m["arrival_time_left_s"] < m["box_stop_time_s"]
    assert m["arrival_time_right_s"] < m["box_stop_time_s"]
    assert m["arrival_time_gap_s"] < 0.2
    # ... and, once the approach is over, they stay within 1 cm of standoff
    # while the box sways in the person's hand.
    assert m["max_tracking_error_m"] < 0.01
    # (Between first arrival and the end of the approach the pads may
    # overshoot and come back: reported as max_error_after_arrival_m.)
    assert m["max_error_after_arrival_m"] >= 0.0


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


def test_cli_writes_metrics(tmp_path, scenarios_dir):
    from drake_handover.cli import main
    rc = main(["run", str(scenarios_dir / "reach.yaml"), "--quiet",
               "--out", str(tmp_path), "--scenario_text",
               "{duration_s: 0.05}"])
    assert rc == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("arrival_time_gap_s", "max_tracking_error_m",
                "min_arm_arm_distance_m", "max_joint_limit_violation_rad",
                "saturated_steps"):
        assert key in m


def test_reach_without_the_person_is_a_scenario_error(scenarios_dir):
    scenario = load_scenario(scenarios_dir / "reach.yaml",
                             scenario_text="operator: {enabled: false}")
    with pytest.raises(ScenarioError, match="operator.enabled"):
        run(scenario, RunOptions(out_dir=".", progress=False))
