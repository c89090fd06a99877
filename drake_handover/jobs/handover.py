"""Kind `handover`, end to end (issue 6): the product's main job.

One `DiagramBuilder` holds every block (see docs/diagram.svg,
docs/make_diagram.py):

  the world (chains/world.py: MultibodyPlant + SceneGraph, two arms, box,
  table, the person, the mocap at 240 Hz, the pads' FK on the encoders);
  the switching (chains/switching.py): the criterion of eq. (8) per pad
  (confidence.criterion, confidence.distance: the pads' FK, time-aligned,
  against the grab points the mocap reports), T_k = confidence.window,
  delta = confidence.delta (a CONTACT tolerance: docs/paper_reading.md),
  and the selector of `rule` (eq. 9 with hysteresis, or a baseline,
  eq. 2 ...) switching the arms' torque between
    u2, free space (chains/free_space.py): VirtualObjectPlanner (eqs.
        14-16) -> PhaseSupervisor (standoff, then closing INTO the faces)
        -> CentralizedIk -> JointImpedanceController (eq. 18), and
    u1, contact (chains/contact.py): ProjectedInverseDynamics (eqs. 19-27)
        with the selector's mode on its `contact_mode` input and the
        supervisor's phase on `armed`, tracking the supervisor's object
        trajectory (hold, lift, carry, lower);
  after placing, the PhaseSupervisor commands the release (the decision
  value seen by the selector is overridden) and u2 retreats.

Ground truth for the metrics (chains/ground_truth.py, ground_truth.py):
the plant's contact results (the force each pad exerts on the box) and the
true geometry (the pads' frames against the box's grab faces).

Layer: jobs (composes chains and systems; runs with runner.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pydrake.systems.framework import DiagramBuilder

from drake_handover.scene import truth as gt
from drake_handover.chains.robot import add_friction_compensation
from drake_handover.chains.contact import (add_contact_chain,
                                           check_carry_capacity)
from drake_handover.chains.free_space import add_free_space_chain
from drake_handover.chains.ground_truth import add_ground_truth
from drake_handover.chains.numerics import handover_posture, rest_height
from drake_handover.chains.switching import (add_switching,
                                             mocap_relative_noise_std)
from drake_handover.chains.station import World, add_world, make_local_meshcat
from drake_handover.results import RunOptions, write_json
from drake_handover.runner import (LiveControls, measure_series,
                                   run_simulation)
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.control.carried_load import G
from drake_handover.scene.outcome import RunFacts, failure_reason
from drake_handover.planning.phases import PhaseParams
from drake_handover.systems.phase_supervisor import PhaseSupervisor
from drake_handover.systems.projected_inverse_dynamics import QP_STATUS
from drake_handover.systems.selector import HybridSelector

@dataclass
class HandoverParts:
    """Named parts of the hand-over diagram."""
    world: World
    planner: object
    supervisor: PhaseSupervisor
    ik: object
    impedance: object
    estimator: object
    selector: object
    contact: object
    sensor: object
    logs: dict
    z_rest: float
    scenario: Scenario
    probability_colour: object = None
    extra: dict = field(default_factory=dict)


def build_handover_diagram(scenario: Scenario, meshcat=None,
                           with_logs: bool = True, selector=None):
    """The one diagram of the hand-over (module doc).  Returns
    (diagram, HandoverParts).  `with_logs` False leaves out the loggers
    behind the metrics (for drawing docs/diagram.svg).  `selector`: a
    LeafSystem instead of the rule's (chains/switching.py says what it
    needs).  Raises ScenarioError for a scenario that cannot make a
    hand-over (no person)."""
    if not scenario.operator.enabled:
        raise ScenarioError("operator.enabled = false: the hand-over needs "
                            "the person carrying the box; allowed: true")
    builder = DiagramBuilder()
    world = add_world(builder, scenario, meshcat=meshcat)
    z_rest = rest_height(world, scenario)

    # u2: planner -> supervisor -> IK -> joint impedance.
    free = add_free_space_chain(builder, world, scenario,
                                phase_params=PhaseParams.from_scenario(
                                    scenario, z_rest))
    supervisor = free.supervisor
    # A box beyond what the arms carry is refused before simulating.
    check_carry_capacity(world.arms, scenario, handover_posture(
        free.ik, scenario, world.arms.q0))
    # u1: projected inverse dynamics, on when the selector says so.
    contact = add_contact_chain(
        builder, world, scenario,
        supervisor.GetOutputPort("desired_object_state"), armed=True,
        bias_torque=free.integral_torque)
    # The criterion (eq. 8, d = 6) and the selector (eq. 9 or a baseline);
    # the decision passes through the supervisor's release override.
    switching = add_switching(
        builder, scenario, scenario.rule,
        system_state=world.ports["pad_positions"],
        agent_state=world.ports["mocap_grab_points"],
        valid=world.ports["mocap_all_valid"],
        pads_valid=world.ports["mocap_valid"],
        pad_normals=world.ports["pad_normals"],
        derived_noise_std=mocap_relative_noise_std(scenario),
        period=1.0 / scenario.mocap.rate_hz, u_free=free.actuation,
        u_contact=contact.actuation, connect_decision=False,
        selector=selector)
    estimator, selector = switching.estimator, switching.selector
    builder.Connect(switching.outputs["mean_relative"],
                    supervisor.GetInputPort("mean_relative"))
    builder.Connect(switching.decision, supervisor.GetInputPort("decision"))
    builder.Connect(supervisor.GetOutputPort("decision"),
                    switching.decision_input)
    builder.Connect(switching.mode, contact.contact_mode)
    builder.Connect(supervisor.GetOutputPort("phase"), contact.armed)
    if contact.load_carried is not None:
        builder.Connect(contact.load_carried,
                        supervisor.GetInputPort("load_carried"))
    builder.Connect(switching.mode, supervisor.GetInputPort("mode"))
    builder.Connect(switching.mode, free.ik.GetInputPort("hold"))
    if free.integral_hold is not None:
        builder.Connect(switching.mode, free.integral_hold)
    builder.Connect(add_friction_compensation(
        builder, scenario, world.robot_state, switching.control,
        world.arms), world.robot_actuation)

    # Ground truth and logs.
    measured = ({} if contact.load_estimator is None else {
        "carried_load": contact.load_estimator.GetOutputPort("estimate")})
    truth = add_ground_truth(builder, world, scenario.handover.log_period_s, {
        **measured,
        "probability": switching.outputs["probability"],
        "measured_distance": switching.outputs["measured_distance"],
        "mode": switching.mode,
        "phase": supervisor.GetOutputPort("phase"),
        "grab_points": world.ports["mocap_grab_points"],
        "qp_status": contact.qp_status,
        "released": world.ports["operator_released"],
        "intercept": free.planner.GetOutputPort("intercept"),
        "out_of_reach": free.planner.GetOutputPort("out_of_reach"),
    }, with_logs=with_logs)

    colour = None
    if meshcat is not None:
        from drake_handover.systems.meshcat_controls import ProbabilityColour
        colour = builder.AddNamedSystem("probability_colour", ProbabilityColour(
            meshcat, ["/overlays/grab_left", "/overlays/grab_right"],
            scenario.visualization.publish_period_s))
        builder.Connect(switching.outputs["probability"],
                        colour.get_input_port())
    diagram = builder.Build()
    diagram.set_name("handover")
    return diagram, HandoverParts(
        world=world, planner=free.planner, supervisor=supervisor, ik=free.ik,
        impedance=free.impedance, estimator=estimator, selector=selector,
        contact=contact.controller, sensor=truth.sensor, logs=truth.logs,
        z_rest=z_rest, scenario=scenario, probability_colour=colour)


# ---------------------------------------------------------------------------
# Metrics (the vocabulary of scene/truth.py).
# ---------------------------------------------------------------------------

def _transitions(parts: HandoverParts, context, t, mode) -> list:
    """The selector's transitions: its own log, or (a selector of the
    user's, without one) the changes of the logged mode, at the log's
    sample times."""
    if hasattr(parts.selector, "transitions"):
        return parts.selector.transitions(
            parts.selector.GetMyContextFromRoot(context))
    mode = np.rint(np.asarray(mode)).astype(int)
    changes = np.nonzero(np.diff(mode, prepend=0))[0]
    return [{"time_s": float(t[k]), "from": int(1 - mode[k]),
             "to": int(mode[k])} for k in changes]


def compute_metrics(parts: HandoverParts, context, wall_s: float,
                    sim_s: float):
    """metrics (dict) and series (dict of arrays) of a (partial) run."""
    sc = parts.scenario
    logs = {k: v.FindLog(context) for k, v in parts.logs.items()}
    t = logs["robot"].sample_times()
    data = {k: v.data() for k, v in logs.items()}
    robot, box = data["robot"], data["box"]
    geometry = gt.true_geometry(sc, robot, box)
    touch = gt.touching(data["true_wrenches"], sc.metrics.touch_force_n)
    gap = gt.gaps(geometry, touch)
    both = touch.all(axis=1)
    t_touch = gt.first_time(t, both)

    transitions = _transitions(parts, context, t, data["mode"][0])
    entries = [tr for tr in transitions if tr["to"] == 1]
    t_switch = entries[0]["time_s"] if entries else None
    delay = (t_switch - t_touch if (t_switch is not None and
                                    t_touch is not None) else None)

    sup_ctx = parts.supervisor.GetMyContextFromRoot(context)
    t_close = parts.supervisor.close_time(sup_ctx)
    t_release_robot = parts.supervisor.release_time(sup_ctx)
    t_release = gt.first_time(t, data["released"][0] > 0.5)
    p = parts.supervisor.params
    robot_release = None if math.isnan(t_release_robot) else t_release_robot
    false_in = gt.false_entries(t, transitions, gap, sc.metrics.false_gap_m)
    false_out = gt.false_exits(t, transitions, touch, robot_release,
                               slack=p.period)
    t_reentry = parts.supervisor.reentry_time(sup_ctx)
    t_place_end = (None if t_switch is None else t_switch + p.carry_delay_s
                   + parts.supervisor.carry_shift(sup_ctx)
                   + p.carry_duration_s + p.lower_duration_s)
    if t_place_end is not None and not math.isnan(t_reentry):
        # A re-grasp blends back into the timeline (phases module doc).
        t_place_end = max(t_place_end, t_reentry + p.regrasp_blend_s)
    # Slip (both pads), from just after the person lets go to the end of
    # the lowering; dropped: it exceeds the limit in that window.
    slip_m, dropped, t_drop = None, False, None
    if t_release is not None and t_place_end is not None:
        t_ref = t_release + sc.metrics.slip_reference_delay_s
        slip = gt.slip_series(t, geometry.box_in_pads, t_ref)
        slip_m = gt.window_max(t, slip, t_ref, t_place_end)
        held = (t >= t_ref) & (t <= t_place_end)
        dropped = gt.dropped(slip, held, sc.metrics.drop_slip_m)
        t_drop = gt.first_time(t, held & (slip > sc.metrics.drop_slip_m))
    # The box must end resting on the table (not on the floor, not in a hand).
    final = box[4:7, -1]
    on_table = gt.on_table(final, parts.z_rest, sc.metrics.rest_tolerance_m)
    if t_release is not None and not on_table:
        dropped = True
    place_error = gt.place_error(final, sc.world.place_target_xy)
    qp = data["qp_status"][:, -1]
    before = t < t_switch if t_switch is not None else np.ones(len(t), bool)
    # The robots against the person's hands (HandoverSim: any contact fails).
    hands = gt.hand_contacts(logs["hand_clearance"].sample_times(),
                             data["hand_clearance"][0])
    reason = failure_reason(RunFacts(
        switched=bool(entries),
        out_of_reach=bool(data["out_of_reach"][0, -1] > 0.5),
        close_started=not math.isnan(t_close),
        closest_gap_m=(float(np.min(np.max(gap[before], axis=1)))
                       if before.any() else None),
        max_probability=(float(np.max(data["probability"][0][before]))
                         if before.any() else None),
        entry_threshold=(sc.rule.entry_threshold
                         if sc.rule.selector == "confidence" else None),
        hand_contacts=hands["hand_contacts"],
        hand_contact_time_s=hands["hand_contact_time_s"],
        person_released=t_release is not None,
        measured_load_n=(G * float(data["carried_load"][0, -1])
                         if "carried_load" in data else None),
        weight_n=G * sc.world.box_mass,
        dropped=dropped, drop_time_s=t_drop, on_table=on_table,
        place_error_m=place_error,
        place_tolerance_m=sc.metrics.place_tolerance_m))
    success = reason is None
    metrics = {
        "success": success,
        "failure_reason": reason,
        "rule": sc.rule.name,
        "transition_count": len(entries),
        "exit_count": sum(1 for tr in transitions if tr["to"] == 0),
        "false_entries": len(false_in),
        "false_exits": len(false_out),
        "false_transitions": len(false_in) + len(false_out),
        "detection_delay_s": delay,
        "slip_m": slip_m,
        "place_error_m": place_error,
        "dropped": dropped,
        "qp_failures": int(qp[QP_STATUS["failures"]]),
        **hands,
        "real_time_factor": sim_s / wall_s if wall_s > 0 else None,
        "switch_time_s": t_switch,
        "true_touch_time_s": t_touch,
        "close_start_time_s": None if math.isnan(t_close) else t_close,
        "person_release_time_s": t_release,
        "robot_release_time_s": robot_release,
        "last_reentry_time_s": (None if math.isnan(t_reentry)
                                else t_reentry),
        "gap_at_switch_m": (None if t_switch is None else gap[max(0, int(
            np.searchsorted(t, t_switch, side="right")) - 1)].tolist()),
        "false_transition_details": false_in,
        "false_exit_details": false_out,
        "box_final_xyz": final.tolist(),
        "qp_saturated_steps": int(qp[QP_STATUS["saturated_steps"]]),
        **carried_load_metrics(parts, sup_ctx, data),
        "delta_m": float(sc.confidence.delta),
        # The window in use (evidence_ratio may lengthen confidence.window,
        # the minimum, at this noise: chains/switching.confidence_params).
        "window": int(parts.estimator.params.window),
        "window_min": int(sc.confidence.window),
        "sim_time_s": float(sim_s),
        "wall_time_s": float(wall_s),
    }
    series = {"t": t, "box_xyz": box[4:7], "pads": geometry.pads,
              "grabs": geometry.grabs, "mocap_grabs": data["grab_points"],
              "gap": gap, "probability": data["probability"][0],
              "mode": data["mode"][0], "phase": data["phase"][0],
              "touching": both,
              "measured_distance": data["measured_distance"][0],
              "intercept": data["intercept"],
              "t_switch": t_switch, "t_touch": t_touch,
              "t_release": t_release}
    return metrics, series


def carried_load_metrics(parts: HandoverParts, sup_ctx, data) -> dict:
    """With grasp.estimate_mass: the mass the controller measured and held
    for the carry (kg, the last sample with the load carried; None if
    never) and when the supervisor saw the load carried (s, None if
    never); else {}."""
    if "carried_load" not in data:
        return {}
    est = data["carried_load"]
    held = np.flatnonzero(est[4] > 0.5)
    t_carried = parts.supervisor.carried_time(sup_ctx)
    return {"measured_mass_kg": (float(est[0, held[-1]]) if held.size
                                 else None),
            "load_carried_time_s": (None if math.isnan(t_carried)
                                    else t_carried)}


# ---------------------------------------------------------------------------
# The job.
# ---------------------------------------------------------------------------

def _live_controls(parts: HandoverParts, scenario: Scenario, meshcat,
                   source) -> LiveControls:
    """The Meshcat controls of a live hand-over: "Push box" (the first
    `operator.pushes` force and duration, else 15 N along +x for 0.2 s, on
    the box's centre of mass), "Stop", and the delta_p slider on the
    selector's entry threshold (`source`: anything with MeshcatControls'
    poll()/close(); None makes MeshcatControls on `meshcat`)."""
    world, selector = parts.world, parts.selector
    hybrid = isinstance(selector, HybridSelector)
    if source is None:
        from drake_handover.systems.meshcat_controls import MeshcatControls
        source = MeshcatControls(
            meshcat, scenario.rule.entry_threshold if hybrid else None)
    pushes = scenario.operator.pushes
    force = pushes[0].force if pushes else [15.0, 0.0, 0.0]
    port = world.plant.get_applied_generalized_force_input_port()
    # The box's free joint's v is [w_WB, v_WB] in the world, so the
    # generalized force pushing its centre of mass is [0, f].
    tau = np.zeros(port.size())
    start = world.box_body.floating_velocities_start_in_v()
    tau[start + 3:start + 6] = force

    def push(context, on):
        port.FixValue(world.plant.GetMyMutableContextFromRoot(context),
                      tau if on else np.zeros(port.size()))

    def sel(context):
        return selector.GetMyMutableContextFromRoot(context)

    return LiveControls(
        source=source, push=push,
        push_duration_s=pushes[0].duration_s if pushes else 0.2,
        entry_threshold=((lambda c: selector.entry_threshold(sel(c)))
                         if hybrid else None),
        set_entry_threshold=((lambda c, v: selector.set_thresholds(
            sel(c), entry_threshold=v)) if hybrid else None),
        push_probe=lambda c: world.plant.EvalBodySpatialVelocityInWorld(
            world.plant.GetMyContextFromRoot(c),
            world.box_body).translational().copy())


def finished(parts: HandoverParts, context) -> bool:
    """The hand-over is over: the retreat done and the box left resting
    for handover.end_after_retreat_s (the run may end here, before
    duration_s)."""
    h = parts.scenario.handover
    t_release = parts.supervisor.release_time(
        parts.supervisor.GetMyContextFromRoot(context))
    return context.get_time() >= (t_release + h.retreat_duration_s
                                  + h.end_after_retreat_s - 1e-9)


def simulate(scenario: Scenario, meshcat=None, live: bool = False,
             progress: bool = False, html: Path | None = None,
             controls=None):
    """Build and run the hand-over.  Returns (metrics, series, parts).
    `live`: real time, with the Meshcat controls (`_live_controls`;
    `controls`: their source, None makes MeshcatControls on `meshcat`)."""
    diagram, parts = build_handover_diagram(scenario, meshcat=meshcat)
    selector = parts.selector
    mode_port = selector.GetOutputPort("mode")

    def mode_text(context):
        mode = mode_port.Eval(selector.GetMyContextFromRoot(context))[0]
        return f"mode={'contact' if mode > 0.5 else 'free'}"

    record = run_simulation(
        diagram, scenario, meshcat=meshcat, live=live, progress=progress,
        html=html, label="handover", status_text=mode_text,
        finished=lambda context: finished(parts, context),
        controls=(_live_controls(parts, scenario, meshcat, controls)
                  if live else None))
    metrics, series = measure_series(record, lambda: compute_metrics(
        parts, record.context, record.wall_s, record.sim_s))
    parts.extra["simulator"] = record.simulator
    parts.extra["context"] = record.context
    parts.extra["record"] = record
    return metrics, series, parts


def run(scenario: Scenario, options: RunOptions) -> dict:
    """Kind `handover`: the whole hand-over.  Writes fig5.png, series.json
    and replay.html (options.html, default out_dir/replay.html) into
    options.out_dir; returns the metrics."""
    from drake_handover.plots import plot_fig5

    out = Path(options.out_dir)
    html = Path(options.html) if options.html is not None else \
        out / "replay.html"
    meshcat = options.meshcat
    if meshcat is None:
        meshcat = make_local_meshcat()
    metrics, series, parts = simulate(
        scenario, meshcat=meshcat, live=options.meshcat is not None,
        progress=options.progress, html=html)
    if series:
        fig = plot_fig5(
            series, out / "fig5.png",
            entry_threshold=(scenario.rule.entry_threshold
                             if scenario.rule.selector == "confidence"
                             else None),
            title=f"hand-over, rule {scenario.rule.name}, "
                  f"seed {scenario.seed}")
        write_json(out / "series.json", {
            k: v for k, v in series.items() if k in (
                "t", "box_xyz", "probability", "mode", "phase", "touching",
                "gap")})
        metrics["fig5"] = str(fig)
    metrics["replay_html"] = str(html)
    return metrics
