"""Kind `handover`, end to end: the product's main job.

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

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pydrake.systems.framework import DiagramBuilder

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
from drake_handover.planning.phases import PhaseParams
from drake_handover.systems.phase_supervisor import PhaseSupervisor
from drake_handover.systems.selector import HybridSelector
from drake_handover.jobs.handover_metrics import compute_metrics  # noqa: F401 (its API)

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
    # The run's RunRecord (simulator, context, times), set by `simulate`.
    record: object = None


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
    parts.record = record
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
