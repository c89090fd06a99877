"""The hand-over end to end (issue 6): one full run through the command
line, asserted as a user would judge it; the eq. (2) baseline on the same
seed; the phase supervisor on its own."""

import json

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator

from drake_handover import cli
from drake_handover.scenario import load_scenario, scenario_to_yaml
from drake_handover.planning.phases import Phase
from drake_handover.systems.phase_supervisor import PhaseSupervisor

from conftest import SCENARIOS

HANDOVER = str(SCENARIOS / "handover.yaml")
THRESHOLD = str(SCENARIOS / "handover_threshold.yaml")
PAPER = str(SCENARIOS / "handover_paper.yaml")

# The same hand-over as handover.yaml (same approach, same detection),
# with a quicker carry, lowering and retreat, to keep the test short.
QUICK = ("{duration_s: 12.0, handover: {carry_delay_s: 1.4, "
         "carry_duration_s: 1.2, lower_duration_s: 0.9, settle_s: 0.2, "
         "retreat_duration_s: 0.5}}")


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("handover")
    rc = cli.main(["run", HANDOVER, "--out", str(out), "--quiet",
                   "--scenario_text", QUICK])
    assert rc == 0
    return out, json.loads((out / "metrics.json").read_text())


def test_full_handover_switches_once_at_the_touch_and_places_the_box(
        full_run):
    out, m = full_run
    assert m["success"] is True, m
    assert m["transition_count"] == 1
    assert m["false_transitions"] == 0
    # From the first moment both pads truly touch (contact results) to the
    # switch: at the touch, within a few mocap samples either way (the
    # window mean crosses delta_p while the last millimetres close), with
    # both pads within 3 mm of their faces.
    assert abs(m["detection_delay_s"]) < 0.25
    assert max(m["gap_at_switch_m"]) < 0.003
    assert m["dropped"] is False
    assert m["place_error_m"] < 0.02
    assert m["slip_m"] < 0.01
    assert m["qp_failures"] == 0
    # The robots never touch the person's hands (under the box), and keep
    # some centimetres from them.
    assert m["hand_contacts"] == 0 and m["hand_contact_time_s"] is None
    assert m["min_hand_clearance_m"] > 0.03
    # The person let go after the switch (the robots carried the weight),
    # the robots released the box after placing it.
    assert m["switch_time_s"] < m["person_release_time_s"] \
        < m["robot_release_time_s"]
    assert m["real_time_factor"] > 0
    # The run ends once the retreat is done and the box has rested
    # end_after_retreat_s (0.5 s; checked every 0.1 s chunk), before its
    # 12 s limit.
    done = m["robot_release_time_s"] + 0.5 + 0.5
    assert done - 1e-9 <= m["sim_time_s"] <= done + 0.1 + 1e-9 < 12.0


def test_full_handover_writes_fig5_and_the_replay(full_run):
    out, m = full_run
    assert (out / "fig5.png").stat().st_size > 20_000
    html = (out / "replay.html").read_text()
    assert len(html) > 100_000 and "<html" in html.lower()
    series = json.loads((out / "series.json").read_text())
    mode = np.array(series["mode"])
    assert set(np.unique(mode)) == {0.0, 1.0}
    # The true contact (both pads) is on for most of the contact mode.
    touching = np.array(series["touching"], bool)
    assert touching[mode > 0.5].mean() > 0.95


def test_threshold_baseline_runs_and_differs(full_run, tmp_path):
    _, m_conf = full_run
    out = tmp_path / "threshold"
    rc = cli.main(["run", THRESHOLD, "--out", str(out), "--quiet",
                   "--scenario_text", "{duration_s: 6.4}"])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["rule"] == "threshold_eq2"
    assert m["transition_count"] >= 1
    # Eq. (2) decides on the first single noisy sample within delta: it
    # switches earlier than the windowed confidence rule, before the touch.
    assert m["switch_time_s"] < m_conf["switch_time_s"]
    assert m["detection_delay_s"] < m_conf["detection_delay_s"]


def test_baseline_scenarios_differ_from_handover_only_in_the_rule():
    # The threshold baseline sees the same evidence (the per-pad normal gap
    # and its delta); the paper's rule also keeps the paper's literal
    # criterion: one 6-D window of the pads against the grab points, with
    # the 6-D contact tolerance.
    base = load_scenario(HANDOVER)
    for path, selector in ((THRESHOLD, "threshold"), (PAPER, "confidence")):
        other = load_scenario(path)
        assert other.rule.selector == selector
        other.rule = base.rule
        if path == PAPER:
            assert other.confidence.criterion == "joint_6d"
            assert other.confidence.distance == "point"
            other.confidence.criterion = base.confidence.criterion
            other.confidence.distance = base.confidence.distance
            other.confidence.delta = base.confidence.delta
        assert scenario_to_yaml(other) == scenario_to_yaml(base), path
    assert load_scenario(PAPER).rule.model == "paper_normal"
    assert load_scenario(PAPER).rule.exit_threshold == 0.99


# ---------------------------------------------------------------------------
# PhaseSupervisor on its own.
# ---------------------------------------------------------------------------

# The pure-logic tests' parameters (tests/test_phases.py).
from test_phases import P as PARAMS  # noqa: E402

GRABS = np.array([0.6, 0.2, 0.7, 0.6, -0.2, 0.7])
# Desired +z of each pad: into the box (left pad looks -y, right +y).
NORMALS = np.array([0.0, -1.0, 0.0, 0.0, 1.0, 0.0])
STANDOFF_PADS = GRABS - 0.005 * NORMALS


def _supervisor(box_speed=0.0):
    sup = PhaseSupervisor(PARAMS)
    ctx = sup.CreateDefaultContext()
    fix = lambda name, v: sup.GetInputPort(name).FixValue(ctx, v)  # noqa
    fix("planner_pad_positions", STANDOFF_PADS)
    fix("planner_pad_velocities", np.zeros(6))
    fix("planner_pad_normals", NORMALS)
    fix("pad_positions", STANDOFF_PADS)
    fix("pad_normals", NORMALS)
    fix("grab_points", GRABS)
    fix("object_estimate", np.array([0.6, 0.0, 0.7, box_speed, 0.0, 0.0]))
    fix("mean_relative", STANDOFF_PADS - GRABS)
    fix("mode", [0.0])
    fix("decision", [0.42])
    return sup, ctx, fix


def test_supervisor_closes_from_the_standoff_into_the_faces():
    sup, ctx, _ = _supervisor()
    sim = Simulator(sup, ctx)
    sim.AdvanceTo(0.03)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.APPROACH
    np.testing.assert_allclose(
        sup.GetOutputPort("desired_pad_positions").Eval(ctx), STANDOFF_PADS)
    sim.AdvanceTo(0.06)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CLOSING
    sim.AdvanceTo(0.06 + PARAMS.close_duration_s + 0.01)
    # Each pad aims `squeeze` inside its face, along its normal.
    np.testing.assert_allclose(
        sup.GetOutputPort("desired_pad_positions").Eval(ctx),
        GRABS + 0.003 * NORMALS, atol=1e-12)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CLOSING
    np.testing.assert_allclose(
        sup.GetOutputPort("desired_pad_velocities").Eval(ctx), 0, atol=1e-12)
    # The decision reaches the selector untouched.
    assert sup.GetOutputPort("decision").Eval(ctx)[0] == 0.42


def test_supervisor_waits_for_the_pads_to_align_across_their_normals():
    sup, ctx, fix = _supervisor()
    # Both pads sit 3 mm behind their grab points in x (the window mean).
    fix("mean_relative", STANDOFF_PADS - GRABS + [0.003, 0.0, 0.0] * 2)
    sim = Simulator(sup, ctx)
    sim.AdvanceTo(0.2)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.APPROACH
    # Aligned (only a normal offset left): it closes after the dwell.
    fix("mean_relative", STANDOFF_PADS - GRABS + [0.0, 0.002, 0.0] * 2)
    sim.AdvanceTo(0.26)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CLOSING


def test_supervisor_closes_unaligned_after_the_timeout():
    sup, ctx, fix = _supervisor()
    fix("mean_relative", STANDOFF_PADS - GRABS + [0.003, 0.0, 0.0] * 2)
    sim = Simulator(sup, ctx)
    sim.AdvanceTo(0.54)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.APPROACH
    sim.AdvanceTo(0.56)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CLOSING


def test_supervisor_does_not_close_onto_a_fast_box():
    sup, ctx, _ = _supervisor(box_speed=0.2)
    Simulator(sup, ctx).AdvanceTo(0.3)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.APPROACH


def test_supervisor_carries_places_then_commands_the_release():
    sup, ctx, fix = _supervisor()
    sim = Simulator(sup, ctx)
    sim.AdvanceTo(0.1)
    enabled = sup.GetOutputPort("planner_enabled")
    assert enabled.Eval(ctx)[0] == 1.0        # the planner is read
    fix("mode", [1.0])
    sim.AdvanceTo(0.1005)
    t_switch = sup.switch_time(ctx)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CONTACT
    assert enabled.Eval(ctx)[0] == 0.0        # and never again
    # The pad references no longer read the planner's.
    fix("planner_pad_positions", np.full(6, np.nan))
    mid = STANDOFF_PADS.reshape(2, 3).mean(axis=0)
    x = sup.GetOutputPort("desired_object_state").Eval(ctx)
    np.testing.assert_allclose(x[:3], mid)
    sim.AdvanceTo(t_switch + PARAMS.lift_delay_s + PARAMS.lift_duration_s)
    x = sup.GetOutputPort("desired_object_state").Eval(ctx)
    np.testing.assert_allclose(x[:3], mid + [0, 0, 0.02], atol=1e-12)
    # In contact, u2's references follow the measured pads.
    np.testing.assert_allclose(
        sup.GetOutputPort("desired_pad_positions").Eval(ctx), STANDOFF_PADS)
    sim.AdvanceTo(t_switch + PARAMS.release_delay_s - 0.01)
    x = sup.GetOutputPort("desired_object_state").Eval(ctx)
    np.testing.assert_allclose(x[:3], [0.55, 0.12, 0.547], atol=1e-12)
    assert sup.GetOutputPort("decision").Eval(ctx)[0] == 0.42
    sim.AdvanceTo(t_switch + PARAMS.release_delay_s + 0.01)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.RETREAT
    assert sup.GetOutputPort("decision").Eval(ctx)[0] == 0.0
    sim.AdvanceTo(sup.release_time(ctx) + PARAMS.retreat_duration_s)
    out = sup.GetOutputPort("desired_pad_positions").Eval(ctx).reshape(2, 3)
    expect = STANDOFF_PADS.reshape(2, 3) - 0.1 * NORMALS.reshape(2, 3) + \
        [0, 0, 0.1]
    np.testing.assert_allclose(out, expect, atol=1e-12)


def test_supervisor_releases_at_once_if_contact_ends_after_the_lowering():
    """Seeds 24 and 41 of the hand-over: pressing the box onto the table
    crept the pads past delta, the selector left contact 0.2 s before the
    timed release, and u2 then dragged the box 8 cm off the target.  Once
    the box is lowered, an exit of the selector is the release."""
    sup, ctx, fix = _supervisor()
    sim = Simulator(sup, ctx)
    sim.AdvanceTo(0.1)
    fix("mode", [1.0])
    sim.AdvanceTo(0.1005)
    t_switch = sup.switch_time(ctx)
    lowered = PARAMS.release_delay_s - PARAMS.settle_s
    # An exit during the carry is not a release (u2 follows the pads).
    fix("mode", [0.0])
    sim.AdvanceTo(t_switch + lowered - 0.05)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CONTACT
    fix("mode", [1.0])
    sim.AdvanceTo(t_switch + lowered + 0.02)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CONTACT
    fix("pad_positions", STANDOFF_PADS + 0.001)
    fix("mode", [0.0])
    sim.AdvanceTo(t_switch + lowered + 0.03)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.RETREAT
    assert sup.release_time(ctx) < t_switch + PARAMS.release_delay_s - 0.05
    # The retreat starts from where the pads are (~10 ms into its
    # min-jerk opening, which has moved them by well under 0.1 mm).
    np.testing.assert_allclose(
        sup.GetOutputPort("desired_pad_positions").Eval(ctx),
        STANDOFF_PADS + 0.001, atol=1e-4)


def test_supervisor_holds_the_pads_after_an_exit_and_re_closes():
    """The safe exit on the LeafSystem (phases' module doc): after the
    selector leaves contact during the hold, the references stay at the
    latched pads whatever the planner and the measured pads say; with the
    box between the pads they re-close along the normals; on the re-entry
    the object reference starts where the box is, at rest."""
    sup, ctx, fix = _supervisor()
    sim = Simulator(sup, ctx)
    sim.AdvanceTo(0.1)
    fix("mode", [1.0])
    sim.AdvanceTo(0.12)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CONTACT
    latched = STANDOFF_PADS + [0.0, 0.0, 0.001] * 2
    fix("pad_positions", latched)
    fix("grab_points", GRABS + 0.1)          # the box away from the pads
    fix("mode", [0.0])
    sim.AdvanceTo(0.13)
    # The planner chases a box 30 cm away, the pads move: the references
    # hold the latched pads (no opening, no chasing).
    fix("planner_pad_positions", STANDOFF_PADS + [0.3, 0.0, 0.0] * 2)
    fix("pad_positions", latched + 0.004)
    sim.AdvanceTo(1.0 + PARAMS.release_delay_s)
    out = sup.GetOutputPort("desired_pad_positions")
    np.testing.assert_allclose(out.Eval(ctx), latched, atol=1e-12)
    np.testing.assert_allclose(
        sup.GetOutputPort("desired_pad_velocities").Eval(ctx), 0, atol=1e-12)
    # No release without the contact, and the decision passes untouched.
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.CONTACT
    assert sup.GetOutputPort("decision").Eval(ctx)[0] == 0.42
    np.testing.assert_allclose(
        sup.GetOutputPort("desired_object_state").Eval(ctx),
        [*(latched + 0.004).reshape(2, 3).mean(0), 0, 0, 0, 0, 0, 0])
    # The box is back between the pads (grab points on them): re-close.
    fix("grab_points", latched)
    t0 = sim.get_context().get_time()
    sim.AdvanceTo(t0 + PARAMS.regrasp_close_s + 0.02)
    depth = PARAMS.regrasp_squeeze_m
    np.testing.assert_allclose(
        out.Eval(ctx), latched + depth * NORMALS, atol=1e-12)
    # Re-entry: the desired object state is the pads' midpoint, at rest.
    here = latched + depth * NORMALS
    fix("pad_positions", here)
    fix("mode", [1.0])
    sim.AdvanceTo(sim.get_context().get_time() + 0.002)
    t_re = sup.reentry_time(ctx)
    assert t_re == pytest.approx(sim.get_context().get_time(), abs=0.002)
    x = phases_object(sup, ctx, t_re)
    np.testing.assert_allclose(x, [*here.reshape(2, 3).mean(0), 0, 0, 0, 0,
                                   0, 0], atol=1e-12)


def phases_object(sup, ctx, t):
    """The supervisor's object reference at time t from its own state."""
    from drake_handover.planning import phases
    return phases.object_reference(sup.state(ctx), t, None, sup.params)


# ---------------------------------------------------------------------------
# The live controls, driven by a stand-in for the Meshcat buttons/slider.
# ---------------------------------------------------------------------------

class _FakeControls:
    """Clicks "Push box" at the first poll, holds the delta_p slider at
    0.95, and clicks "Stop" at poll `stop_poll` (one poll per 0.05 s
    simulated chunk of a live run)."""

    def __init__(self, stop_poll):
        self.stop_poll, self.polls, self.closed = stop_poll, 0, 0

    def poll(self):
        self.polls += 1
        return (1 if self.polls == 1 else 0, self.polls >= self.stop_poll,
                0.95)

    def close(self):
        self.closed += 1


def test_live_controls_push_the_box_set_delta_p_and_stop():
    from drake_handover.jobs import handover
    scenario = load_scenario(HANDOVER, scenario_text=(
        "{duration_s: 2.0, visualization: {realtime_rate: 100.0}, "
        "operator: {pushes: [{time_s: 0.0, force: [0.0, 30.0, 0.0], "
        "duration_s: 0.5}]}}"))
    controls = _FakeControls(stop_poll=6)
    m, series, parts = handover.simulate(scenario, live=True,
                                         controls=controls)
    # "Stop" ended the run after 6 chunks of 0.05 s.
    assert m["sim_time_s"] == pytest.approx(0.3, abs=1e-9)
    assert controls.closed == 1
    # The 30 N sideways push moved the box in the person's grip
    # (2000 N/m: ~1.5 cm); the person's hand sways by a few millimetres.
    assert series["box_xyz"][1, -1] > 0.008
    # The slider set delta_p on the selector during the run.
    sel_ctx = parts.selector.GetMyContextFromRoot(parts.record.context)
    assert parts.selector.entry_threshold(sel_ctx) == pytest.approx(0.95)


def test_a_forced_false_exit_mid_carry_re_grasps_and_places_the_box():
    # A test double of a lost criterion: at 5.6 s (carrying) the pads'
    # windows are emptied with P := 0, so the selector exits while both
    # pads touch.  u2 holds and re-closes with the holding offsets, the
    # criterion re-enters, u1 carries on and places the box.
    import dataclasses
    from drake_handover.jobs import handover
    from drake_handover.runner import run_simulation
    from drake_handover.confidence.windows import make_window
    sc = load_scenario(HANDOVER)
    diagram, parts = handover.build_handover_diagram(sc)
    est = parts.estimator
    point = dataclasses.replace(est.params, dim=3, model="posterior",
                                delta_in=0.0)
    assert est.windows == [est.params] * 2 + [point] * 2

    def force_exit(t, context):
        if abs(t - 5.6) < 1e-9:
            c = est.GetMyMutableContextFromRoot(context)
            est.set_windows(c, [make_window(p)[0] for p in est.windows])

    rec = run_simulation(diagram, sc, on_chunk=force_exit, chunk_s=0.05)
    m, _ = handover.compute_metrics(parts, rec.context, rec.wall_s,
                                    rec.sim_s)
    assert m["false_exits"] == 1 and m["false_entries"] == 0
    assert m["transition_count"] == 2
    assert m["last_reentry_time_s"] < 5.9
    assert m["dropped"] is False and m["slip_m"] < 0.015
    assert m["success"] is True, m


def test_a_run_that_touches_the_persons_hands_is_not_a_success(
        full_run, tmp_path):
    # The same hand-over with the person's palms on the left grab face,
    # where the left pad closes: the physics is the same (the hands are
    # geometry the robots pass through, watched by a clearance query), so
    # everything else succeeds as before; the hand contact alone fails it.
    _, nominal = full_run
    out = tmp_path / "hands_on_the_grab_face"
    rc = cli.main(["run", HANDOVER, "--out", str(out), "--quiet",
                   "--scenario_text", QUICK[:-1] + ", operator: {hand_face: "
                   "'+y', hand_spacing_m: 0.0}}"])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["switch_time_s"] == nominal["switch_time_s"]
    assert m["place_error_m"] == nominal["place_error_m"]
    assert m["hand_contacts"] >= 1 and m["min_hand_clearance_m"] < 0.0
    # The pad reaches the hands on its way to the face, before the switch.
    assert m["hand_contact_time_s"] < m["switch_time_s"]
    assert m["success"] is False
    assert m["failure_reason"].startswith("touched the person's hand at")


# ---------------------------------------------------------------------------
# A box of unknown weight (issue 20, item 3).
# ---------------------------------------------------------------------------

def test_a_box_three_times_the_prior_is_lifted_let_go_and_placed(tmp_path):
    # The controller is told 1.5 kg (grasp.object_mass); the box weighs
    # 4.5 kg.  With the prior alone the person never let go.
    rc = cli.main(["run", HANDOVER, "--out", str(tmp_path), "--quiet",
                   "--seed", "777", "--scenario_text",
                   "{world: {box_mass: 4.5}, grasp: {object_mass: 1.5}, "
                   + QUICK[1:]])
    assert rc == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["success"] is True, m
    assert m["false_transitions"] == 0 and m["dropped"] is False
    # The person let go after the switch, the load was measured carried
    # after that, and the robots released the box after placing it.
    assert m["switch_time_s"] < m["person_release_time_s"] \
        < m["load_carried_time_s"] < m["robot_release_time_s"]
    assert m["measured_mass_kg"] == pytest.approx(4.5, rel=0.05)
    assert m["place_error_m"] < 0.02


def test_a_box_beyond_the_arms_capacity_is_refused_before_simulating(
        tmp_path, capsys):
    rc = cli.main(["run", HANDOVER, "--out", str(tmp_path), "--quiet",
                   "--scenario_text", "{world: {box_mass: 12.0}}"])
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "world.box_mass" in err[0] and "kg" in err[0]
    assert "allowed: in (0, 9.17] kg" in err[0]
