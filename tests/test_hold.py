"""The hold job end to end: a real MultibodyPlant (SAP, hydroelastic pads)
with the contact controller holding, resisting a push, carrying and placing
the box.  A shortened variant of scenarios/hold.yaml keeps it fast."""

import numpy as np
import pytest

from drake_handover.jobs import hold
from drake_handover.scenario import load_scenario

from conftest import IDEAL, SCENARIOS

# hold.yaml, shortened: the push 0.4 s after the release, the carry at
# 2.2 s (1.3 s), the lowering 0.9 s, then 0.3 s on the table.
SHORT = """
duration_s: 4.7
operator: {pushes: [{time_s: 0.4, force: [-20.0, 0.0, 0.0], duration_s: 0.3}]}
hold: {carry_start_s: 2.2, carry_duration_s: 1.3, lower_duration_s: 0.9}
"""

# SHORT with a 50 N push along the faces (+x): ~26 N of shear per pad.
PUSH_50 = SHORT.replace("force: [-20.0, 0.0, 0.0]", "force: [50.0, 0.0, 0.0]")

# Only the grasp and the hold, no push, no carry.
HOLD_ONLY = """
duration_s: 1.2
operator: {pushes: []}
hold: {carry_start_s: 1.15}
"""


def _run(text, seed=0, extra=""):
    scenario = load_scenario(SCENARIOS / "hold.yaml", scenario_text=text,
                             seed=seed)
    if extra:
        scenario = load_scenario(SCENARIOS / "hold.yaml",
                                 scenario_text=text + extra, seed=seed)
    metrics, series, _ = hold.simulate(scenario)
    return metrics, series


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hold_push_carry_place(seed):
    """The realistic robot (hold.yaml's): held through the push, carried
    and placed."""
    m, series = _run(SHORT, seed)
    assert m["release_time_s"] is not None          # the person let go
    assert not m["dropped"]
    assert m["slip_m"] < 0.01
    assert m["held_after_push"] is True
    assert m["place_error_m"] < 0.02
    assert abs(m["place_height_error_m"]) < 0.01    # resting on the table
    assert m["qp_failures"] == 0
    assert np.all(np.isfinite(series["fz_pred"]))


@pytest.mark.parametrize("seed", [0, 2])
def test_on_the_ideal_robot_the_qp_predicts_the_true_squeeze(seed):
    """The contact law's own precision, where its model is the truth: the
    QP's predicted pad forces against the contact results (the realistic
    robot's model error shows here first: docs/robot.md)."""
    m, _ = _run(IDEAL + SHORT, seed)
    assert not m["dropped"] and m["slip_m"] < 0.005
    assert m["max_predicted_vs_true_normal_force_error_N"] < 8.0


def test_grip_follows_a_50N_push():
    """Grip-load coupling (hold.yaml: grasp.grip_load_coupling): the
    momentum observer's pad wrenches make a second load case of the QP, so
    the squeeze rises with the push and the box stays put in the grip.
    Without it (grip_load_coupling: false, the model's squeeze alone) the
    pads tilt on the faces and the box moves 56 mm in the grip: dropped."""
    m, series = _run(PUSH_50)
    assert not m["dropped"] and m["held_after_push"] is True
    # (The first ~50 ms of the push, before the observer and the squeeze
    # catch up, tilt the pads ~7 mm at the box's centre; it recovers.)
    assert m["slip_m"] < 0.01
    assert series["slip"][series["t"] < 2.2][-1] < 0.003    # before the carry
    assert m["qp_failures"] == 0
    assert m["place_error_m"] < 0.02
    t, fz = series["t"], series["fz_true"]
    t_push = series["t_release"] + 0.4
    during = (t > t_push + 0.05) & (t < t_push + 0.3)
    before = (t > t_push - 0.2) & (t < t_push)
    # The squeeze follows the load: up during the push ...
    assert fz[:, during].min() > 1.5 * fz[:, before].mean()
    # ... and most of the way back down 0.6 s after it (the ramp-down,
    # grasp.load_ramp_down_s 0.5 s), before the carry at 2.2 s.
    after = (t > t_push + 0.9) & (t < 2.2)
    rise = fz[:, during].mean() - fz[:, before].mean()
    assert fz[:, after].mean() < fz[:, before].mean() + 0.5 * rise
    # The prediction still follows the plant's squeeze outside the push.
    quiet = before | after
    assert np.abs(series["fz_pred"] - fz)[:, quiet].max() < 0.1 * fz[
        :, quiet].mean()


def test_seeds_differ_but_repeat():
    # Before the switch: the person's seeded sway moves the box.
    short = "duration_s: 0.3\nhold: {switch_time_s: 0.25, carry_start_s: 1.0}\n"
    a, _ = _run(short, seed=3)
    b, _ = _run(short, seed=3)
    c, _ = _run(short, seed=4)
    assert a["box_final_xyz"] == b["box_final_xyz"]
    assert a["box_final_xyz"] != c["box_final_xyz"]


def test_minimal_squeeze_heavier_box_and_halved_friction():
    # On the ideal robot: the squeeze law of eq. (27) where the grip-load
    # observer reads the load alone (on the realistic robot its encoder
    # noise raises every squeeze: docs/robot.md, "Not done yet").
    base, _ = _run(IDEAL + HOLD_ONLY)
    heavy, _ = _run(IDEAL + HOLD_ONLY, extra="world: {box_mass: 2.5}\n")
    slippery, _ = _run(IDEAL + HOLD_ONLY, extra=(
        "world: {pad_friction: 0.5, box_friction: 0.5}\n"))
    for m in (base, heavy, slippery):
        assert not m["dropped"] and m["slip_m"] < 0.005
        assert m["qp_failures"] == 0
    # The true squeeze (from the plant's contact results).
    assert heavy["mean_squeeze_N"] > 1.4 * base["mean_squeeze_N"]
    ratio = slippery["mean_squeeze_N"] / base["mean_squeeze_N"]
    assert 1.8 < ratio < 2.2


def test_cli_run_writes_metrics_and_plots(tmp_path, capsys):
    import json
    from drake_handover.cli import main
    rc = main(["run", str(SCENARIOS / "hold.yaml"), "--out", str(tmp_path),
               "--quiet", "--scenario_text",
               "duration_s: 0.5\nhold: {switch_time_s: 0.3, carry_start_s: 2.0}"])
    assert rc == 0
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("slip_m", "dropped", "place_error_m",
                "max_predicted_vs_true_normal_force_error_N", "qp_failures",
                "saturated_steps"):
        assert key in metrics
    for name in ("contact_forces.png", "box_height.png", "internal_force.png"):
        assert (tmp_path / name).stat().st_size > 1000


@pytest.mark.parametrize("text, field", [
    ("grasp: {friction_margin: 1.5}", "grasp.friction_margin"),
    ("grasp: {cone: cube}", "grasp.cone"),
    ("hold: {carry_start_s: 0.1}", "hold.carry_start_s"),
    ("grasp: {load_observer_gain: 1000}", "grasp.load_observer_gain"),
    ("grasp: {load_friction_margin: 0}", "grasp.load_friction_margin"),
])
def test_bad_grasp_fields_name_the_field(tmp_path, capsys, text, field):
    from drake_handover.cli import main
    rc = main(["run", str(SCENARIOS / "hold.yaml"), "--out", str(tmp_path),
               "--scenario_text", text])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert field in err and len(err.splitlines()) == 1
