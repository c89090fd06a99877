"""The paper's 1-D example (eqs. 10-11, Fig. 2) as a Drake diagram."""

import dataclasses
import json
import math

import numpy as np
import numpy.testing as npt
import pytest

from drake_handover.jobs.paper_1d import (U_CONTACT, U_FREE, build_1d_diagram,
                                       find_rule, run, simulate_case)
from drake_handover.results import RunOptions, write_metrics
from drake_handover.scenario import load_scenario

# The true distance first reaches delta = 0.02 at ln(1/0.6) under u2
# (docs/paper_reading.md); the first 1 ms tick at or after it.
T_STAR = math.log(1 / 0.6)
FIRST_TICK = math.ceil(T_STAR * 1000) / 1000


@pytest.fixture(scope="module")
def scenario(request):
    from conftest import SCENARIOS
    return load_scenario(SCENARIOS / "paper_1d.yaml")


@pytest.fixture(scope="module")
def run_output(scenario, tmp_path_factory):
    """`run` on the shipped scenario (the four Fig. 2 cases), cut to 1.5 s:
    every event of interest happens before 0.7 s."""
    out = tmp_path_factory.mktemp("paper_1d")
    short = dataclasses.replace(scenario, duration_s=1.5)
    metrics = run(short, RunOptions(out_dir=out, progress=False))
    write_metrics(out, metrics)
    return out, metrics


def _case(metrics, name):
    return next(c for c in metrics["cases"] if c["name"] == name)


def test_diagram_wires_the_rule_and_the_estimator(scenario):
    built = build_1d_diagram(scenario, find_rule(scenario, "threshold"), 0.007)
    assert built.selector.decision_input().get_name() == "measured_distance"
    assert built.estimator.params.dim == 1
    assert built.estimator.params.window == 30
    built = build_1d_diagram(scenario,
                             find_rule(scenario, "posterior_hysteresis"),
                             0.007)
    assert built.selector.decision_input().get_name() == "probability"
    # sigma~ of the relative vector: both states carry sigma = 0.007.
    npt.assert_allclose(built.estimator.params.noise_std,
                        math.sqrt(2) * 0.007)
    npt.assert_array_equal(built.sensor.noise_std, [0.007, 0.007])


def test_run_writes_fig2_and_the_metrics_of_every_case(run_output):
    out, metrics = run_output
    assert (out / "fig2.png").stat().st_size > 20_000
    on_disk = json.loads((out / "metrics.json").read_text())
    assert [c["name"] for c in on_disk["cases"]] == [
        "noiseless_eq2", "noiseless_eq9", "noisy_eq2", "noisy_eq9"]
    for case in on_disk["cases"]:
        for key in ("name", "rule", "noise_std", "switch_count",
                    "false_contacts", "first_contact_time_s",
                    "detection_delay_s", "transitions"):
            assert key in case
        assert len(case["transitions"]) == case["switch_count"]


def test_noiseless_eq2_and_eq9_each_switch_exactly_once(run_output):
    _, metrics = run_output
    for name in ("noiseless_eq2", "noiseless_eq9"):
        case = _case(metrics, name)
        assert case["switch_count"] == 1, name
        assert case["false_contacts"] == 0
        assert case["transitions"][0]["from"] == 0
        assert case["transitions"][0]["to"] == 1
        npt.assert_allclose(case["true_contact_time_s"], FIRST_TICK)
    # Eq. (2) reacts after the 2-tick pipeline latency; eq. (9) waits for
    # the window mean (15 ms behind) to fall inside delta as well.
    npt.assert_allclose(_case(metrics, "noiseless_eq2")["first_contact_time_s"],
                        FIRST_TICK + 0.002, atol=1e-9)
    delay9 = _case(metrics, "noiseless_eq9")["detection_delay_s"]
    assert 0.010 < delay9 < 0.030


def test_noisy_eq2_chatters_and_eq9_switches_once(run_output):
    _, metrics = run_output
    eq2 = _case(metrics, "noisy_eq2")
    eq9 = _case(metrics, "noisy_eq9")
    assert eq2["switch_count"] > 50
    assert eq2["false_contacts"] > 0
    assert eq9["switch_count"] == 1
    assert eq9["false_contacts"] == 0
    assert eq9["transitions"][0]["probability"] > 0.99
    assert 0 < eq9["detection_delay_s"] < 0.1


def test_control_laws_use_the_true_states(scenario):
    # Only the switching sees the noise: u is u1 or u2 of the TRUE states.
    rule = find_rule(scenario, "threshold")
    short = dataclasses.replace(scenario, duration_s=0.8)
    r = simulate_case(short, rule, 0.007, seed=3)
    # control[k] is sampled at t_k^-: the law of mode k-1 at the state at t_k.
    states = np.stack([r.x, r.xe], axis=1)[1:]
    u1 = states @ U_CONTACT[0] + U_CONTACT[1]
    u2 = states @ U_FREE[0] + U_FREE[1]
    mode = r.mode[:-1]
    assert set(np.unique(mode)) == {0.0, 1.0}
    npt.assert_allclose(r.control[1:], np.where(mode > 0.5, u1, u2),
                        atol=1e-12)
    # And the measurements do carry the noise.
    assert 0.005 < np.nanstd(r.x_measured[:-1] - r.x[:-1]) < 0.009


def test_same_seed_same_numbers_other_seed_other_numbers(scenario):
    rule = find_rule(scenario, "threshold")
    short = dataclasses.replace(scenario, duration_s=0.7)
    a = simulate_case(short, rule, 0.007, seed=11)
    b = simulate_case(short, rule, 0.007, seed=11)
    c = simulate_case(short, rule, 0.007, seed=12)
    assert a.transitions == b.transitions
    npt.assert_array_equal(a.x_measured, b.x_measured)
    assert not np.array_equal(a.x_measured[1:-1], c.x_measured[1:-1])


def test_without_cases_run_simulates_the_scenario_rule(scenario, tmp_path):
    ex = dataclasses.replace(scenario.example_1d, cases=[])
    short = dataclasses.replace(scenario, duration_s=0.7, example_1d=ex)
    metrics = run(short, RunOptions(out_dir=tmp_path, progress=False))
    [case] = metrics["cases"]
    assert case["name"] == case["rule"] == scenario.rule.name
    assert case["noise_std"] == scenario.example_1d.noise_std
    assert case["switch_count"] == 1
    assert (tmp_path / "fig2.png").exists()
