"""The hand-over meets the person where they stop (issue 20): the planner is
told only a prior, the person stops elsewhere.  Within reach the arms take
the box there; out of reach they wait at their start posture and the run
says why (exit status 0: the program worked, the task could not be done)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import SCENARIOS
from drake_handover.jobs.handover import simulate
from drake_handover.scenario import load_scenario

HANDOVER = SCENARIOS / "handover.yaml"
PRIOR = "planner: {intercept_xyz: [0.6, 0.0, 0.7]}"


@pytest.mark.parametrize("seed, y", [(2468, 0.13), (14, 0.17)])
def test_a_stop_to_the_side_of_the_prior_is_taken_once(seed, y):
    """13 and 17 cm to the side: at 17 cm the pad waiting around the prior
    is inside the incoming box's footprint unless the planner follows the
    box's line of travel and keeps the pads out of its faces."""
    scenario = load_scenario(HANDOVER, seed=seed, scenario_text=(
        "{" + PRIOR + f", operator: {{handover_xyz: [0.6, {y}, 0.7], "
        "handover_half_extent: [0.0, 0.0, 0.0]}}"))
    m, series, _ = simulate(scenario)
    assert m["success"], m
    assert m["failure_reason"] is None
    assert m["hand_contacts"] == 0 and not m["dropped"]
    assert m["transition_count"] == 1 and m["false_transitions"] == 0
    assert m["detection_delay_s"] <= 0.08
    # A switch before the first touch is one within delta of it: every
    # pad's true gap then is below the criterion's contact distance, up to
    # three stds of the window mean the criterion decides on (delta / r,
    # confidence.evidence_ratio r: seed 2468 on the realistic robot
    # switched 7 ms early, a pad 1.47 mm off).
    c = scenario.confidence
    if m["detection_delay_s"] < 0.0:
        assert max(m["gap_at_switch_m"]) <= c.delta * (
            1.0 + 3.0 / c.evidence_ratio)
    # The planner's intercept went to where the box stopped.
    ic = series["intercept"][:, np.searchsorted(series["t"],
                                                m["switch_time_s"])]
    assert abs(ic[1] - y) < 0.02


def test_an_unreachable_stop_ends_with_its_reason_and_status_0(tmp_path):
    out = tmp_path / "far"
    proc = subprocess.run(
        [sys.executable, "-m", "drake_handover.cli", "run", str(HANDOVER),
         "--out", str(out), "--quiet", "--scenario_text",
         "{duration_s: 5.0, " + PRIOR + ", operator: {handover_xyz: "
         "[0.95, 0.0, 0.7], handover_half_extent: [0.0, 0.0, 0.0]}}"],
        capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["success"] is False and m["transition_count"] == 0
    assert "out of reach" in m["failure_reason"]
    assert "out of reach" in proc.stdout
