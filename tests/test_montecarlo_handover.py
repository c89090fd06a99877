"""The hand-over Monte Carlo (issue 6, section 4): K worker processes, every
rule over the same seeds, montecarlo.json and the printed table."""

import json

import numpy as np
import pytest

from drake_handover.studies.montecarlo_handover import (
    format_handover_table, montecarlo_handover, summarize_handover)
from drake_handover.scenario import load_scenario

from conftest import SCENARIOS


def test_two_seeds_two_workers_write_json_and_table(tmp_path, capsys):
    # Short runs (the person is still on the way): this tests the plumbing;
    # the statistics are tested below on known runs.
    scenario = load_scenario(
        SCENARIOS / "handover.yaml",
        scenario_text="{duration_s: 0.3, montecarlo_rules: [{name: conf}, "
                      "{name: thr, selector: threshold}]}")
    result = montecarlo_handover(scenario, 2, 2, tmp_path, progress=False)
    data = json.loads((tmp_path / "montecarlo.json").read_text())
    assert data["seeds"] == 2 and data["workers"] == 2
    assert [r["rule"] for r in data["rules"]] == ["conf", "thr"]
    for name in ("conf", "thr"):
        assert [run["seed"] for run in data["runs"][name]] == [0, 1]
    out = capsys.readouterr().out
    assert "| conf | 2 |" in out and "| thr | 2 |" in out
    assert "2 seeds x 2 rules" in out
    assert result["rules"][0]["runs_without_switch"] == 2


def _run(success, transitions, false, delay, slip, dropped=False):
    return {"seed": 0, "success": success, "transition_count": transitions,
            "false_transitions": false, "detection_delay_s": delay,
            "slip_m": slip, "dropped": dropped}


def test_summary_statistics_are_those_of_the_runs():
    runs = [_run(True, 1, 0, 0.02, 0.003), _run(True, 1, 0, 0.04, 0.005),
            _run(False, 5, 2, -0.03, 0.09, dropped=True),
            _run(False, 0, 0, None, None)]
    row = summarize_handover("r", runs)
    assert row["seeds"] == 4
    assert row["success_rate"] == 0.5
    assert row["mean_transitions"] == pytest.approx(7 / 4)
    assert row["max_transitions"] == 5
    assert row["runs_with_false_transition"] == 1
    assert row["runs_without_switch"] == 1
    assert row["median_delay_s"] == pytest.approx(0.02)
    assert row["p95_delay_s"] == pytest.approx(
        np.percentile([0.02, 0.04, -0.03], 95))
    assert row["median_slip_m"] == pytest.approx(0.005)
    assert row["dropped"] == 1
    table = format_handover_table([row])
    assert "| r | 4 | 0.50 | 1.75 | 5 | 1 | 1 | 20.0 |" in table


def test_summary_counts_false_entries_and_exits_apart():
    runs = [dict(_run(True, 1, 0, 0.02, 0.003), exit_count=1,
                 false_entries=0, false_exits=0),
            dict(_run(False, 2, 1, 0.03, 0.004), exit_count=2,
                 false_entries=0, false_exits=1),
            dict(_run(False, 3, 3, 0.01, 0.005, dropped=True), exit_count=3,
                 false_entries=1, false_exits=2)]
    row = summarize_handover("r", runs)
    assert row["runs_with_false_transition"] == 2
    assert row["runs_with_false_entry"] == 1
    assert row["runs_with_false_exit"] == 2
    assert row["mean_exits"] == pytest.approx(2.0)
    table = format_handover_table([row])
    assert table.splitlines()[0].count("|") == table.splitlines()[1].count(
        "|") == 15
    assert table.splitlines()[2].endswith("| 2.00 | 1 | 2 | 1 |")


def test_cli_runs_the_scenarios_rule_by_default_into_results_montecarlo(
        tmp_path, monkeypatch, capsys):
    from drake_handover import cli
    monkeypatch.chdir(tmp_path)
    assert cli.main(["montecarlo", "handover", "--seeds", "1",
                     "--scenario_text", "{duration_s: 0.2}"]) == 0
    out = tmp_path / "results" / "handover" / "montecarlo"
    data = json.loads((out / "montecarlo.json").read_text())
    # handover.yaml's own rule only; its baselines on request (--rules).
    assert [r["rule"] for r in data["rules"]] == ["posterior_hysteresis"]
    assert (out / "table.md").read_text().startswith("| rule |")
    assert (out / "montecarlo.png").stat().st_size > 10_000
    assert "rule posterior_hysteresis, seed 0" in capsys.readouterr().err


def test_rules_flag_picks_rules_and_names_a_misspelled_one(tmp_path,
                                                          capsys):
    from drake_handover import cli
    from drake_handover.studies.montecarlo import select_rules
    scenario = load_scenario("handover")
    assert select_rules(scenario, "threshold_eq2,posterior_hysteresis") == [
        "threshold_eq2", "posterior_hysteresis"]
    assert [r.name for r in scenario.montecarlo_rules] == [
        "threshold_eq2", "posterior_hysteresis"]
    assert select_rules(load_scenario("handover"), "all") == [
        "posterior_hysteresis", "paper_normal", "threshold_eq2", "fused",
        "observer_hysteresis", "observer_cusum"]
    assert cli.main(["montecarlo", "handover", "--seeds", "1", "--rules",
                     "treshold_eq2", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "did you mean 'threshold_eq2'?" in err[0]
    assert "posterior_hysteresis" in err[0] and "'all'" in err[0]
