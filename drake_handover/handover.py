"""The hand-over, end to end (issue 6): the product's main job.

One `DiagramBuilder` holds every block (see docs/diagram.svg):

  world (MultibodyPlant + SceneGraph, two arms, box, table) + the person
  (Operator) + the mocap (240 Hz) + the pads' forward kinematics on the
  encoders;
  ConfidenceEstimator, eq. (8), d = 6: the two pad positions (FK) against
  the two grab points the mocap reports, T_k = confidence.window, delta =
  confidence.delta (a CONTACT tolerance: the mocap reports the grab points
  computed from the measured box pose, so the relative vector pad - grab
  point is ~0 at contact; the paper's delta = 0.17 m is its marker offset,
  because it compared the end effectors with markers inside the box);
  the selector of `rule` (eq. 9 with hysteresis, or a baseline, eq. 2 ...)
  switching the arms' torque between
    u2, free space: VirtualObjectPlanner (eqs. 14-16) -> PhaseSupervisor
        (standoff, then closing INTO the faces) -> CentralizedIk ->
        JointImpedanceController (eq. 18), and
    u1, contact: ProjectedInverseDynamics (eqs. 19-27) with the selector's
        mode on its `contact_mode` input (while free it re-latches its
        references at the current pose every tick, so its torque is ready
        on the switch tick; `ArmedProjectedInverseDynamics` skips that idle
        work until the supervisor starts closing), tracking the
        supervisor's object trajectory (hold, lift, carry, lower);
  after placing, the PhaseSupervisor commands the release (the decision
  value seen by the selector is overridden) and u2 retreats.

Ground truth for the metrics: the plant's contact results (PadWrenchSensor:
the force each pad exerts on the box) and the true geometry (the pads'
frames against the box's grab faces).

Layer: diagrams.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_handover.confidence import ConfidenceParams
from drake_handover.hold import rest_height
from drake_handover.reach import add_centralized_ik
from drake_handover.rotation import quaternion_to_rotation
from drake_handover.results import ProgressLine, RunOptions, write_json
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.systems.armed_contact import (
    ArmedProjectedInverseDynamics)
from drake_handover.systems.confidence_estimator import ConfidenceEstimator
from drake_handover.systems.impedance import make_impedance_controller
from drake_handover.systems.pad_wrench_sensor import PadWrenchSensor
from drake_handover.systems.phase_supervisor import (
    PhaseParams, PhaseSupervisor)
from drake_handover.systems.projected_inverse_dynamics import (
    controller_params)
from drake_handover.systems.selector import HybridSelector, make_selector
from drake_handover.systems.virtual_object import make_planner
from drake_handover.world import (World, build_world, make_local_meshcat,
                                  make_arms_plant, start_recording,
                                  write_replay)

CONTROL_PERIOD = 0.001
# The largest distance of an arm's pad from its base (iiwa14 + pad, ~1.0 m):
# encoder noise (rad) times this bounds the pad position noise (m).
ARM_REACH_M = 1.0
# A decision value the distance baselines read as "far" (the release).
FAR = 1.0e3


def relative_noise_std(scenario: Scenario) -> float:
    """sigma~ per axis of pad - grab point (NOTES.md, eqs. 5-6):
    sqrt(sigma_system^2 + sigma_agent^2), with the agent's (mocap grab
    point) sigma from the marker noise and the orientation noise times the
    marker offset, and the system's (pad FK) from the encoder noise times
    the arm's reach.  confidence.noise_std overrides it."""
    if scenario.confidence.noise_std is not None:
        return float(scenario.confidence.noise_std)
    m = scenario.mocap
    agent = math.hypot(m.noise_std, m.orientation_noise_std * m.marker_offset)
    system = m.encoder_noise_std * ARM_REACH_M
    return math.hypot(agent, system)


def confidence_params(scenario: Scenario) -> ConfidenceParams:
    """The d = 6 estimator of eq. (8) for the hand-over."""
    c = scenario.confidence
    return ConfidenceParams(window=int(c.window), dim=6, delta=float(c.delta),
                            model=scenario.rule.model,
                            noise_std=(None if c.estimate_noise else
                                       relative_noise_std(scenario)),
                            outlier_gate=float(c.outlier_gate))


def phase_params(scenario: Scenario, z_rest: float) -> PhaseParams:
    h = scenario.handover
    return PhaseParams(
        standoff=scenario.planner.standoff,
        close_tolerance=h.close_tolerance_m,
        close_max_speed=h.close_max_speed,
        align_tolerance=h.align_tolerance_m,
        align_timeout_s=h.align_timeout_s,
        close_dwell_s=h.close_dwell_s,
        close_duration_s=h.close_duration_s, squeeze=h.squeeze_m,
        lift=h.lift_m, lift_delay_s=h.lift_delay_s,
        lift_duration_s=h.lift_duration_s, carry_delay_s=h.carry_delay_s,
        carry_duration_s=h.carry_duration_s,
        lower_duration_s=h.lower_duration_s, settle_s=h.settle_s,
        place_xy=tuple(scenario.world.place_target_xy),
        place_z=z_rest - h.place_press_m,
        retreat_opening=h.retreat_opening_m, retreat_lift=h.retreat_lift_m,
        retreat_duration_s=h.retreat_duration_s,
        release_value=(0.0 if scenario.rule.selector == "confidence"
                       else FAR),
        period=scenario.ik.period_s)


@dataclass
class HandoverParts:
    """Named parts of the hand-over diagram."""
    world: World
    planner: object
    supervisor: PhaseSupervisor
    ik: object
    impedance: object
    estimator: ConfidenceEstimator
    selector: object
    contact: ArmedProjectedInverseDynamics
    sensor: PadWrenchSensor
    logs: dict
    z_rest: float
    scenario: Scenario
    probability_colour: object = None
    extra: dict = field(default_factory=dict)


def build_handover_diagram(scenario: Scenario, meshcat=None,
                           with_logs: bool = True):
    """The one diagram of the hand-over (module doc).  Returns
    (diagram, HandoverParts).  `with_logs` False leaves out the loggers
    behind the metrics (for drawing docs/diagram.svg).  Raises
    ScenarioError for a scenario that cannot make a hand-over (no
    person)."""
    if not scenario.operator.enabled:
        raise ScenarioError("operator.enabled = false: the hand-over needs "
                            "the person carrying the box; allowed: true")
    builder = DiagramBuilder()
    world = build_world(builder, scenario, meshcat=meshcat)
    arms = world.arms
    n = arms.plant.num_velocities()
    z_rest = rest_height(world, scenario)

    # Free space u2: planner -> supervisor -> IK -> joint impedance.
    planner = builder.AddNamedSystem("virtual_object_planner",
                                     make_planner(arms, scenario))
    builder.Connect(world.ports["mocap_grab_points"],
                    planner.GetInputPort("grab_points"))
    builder.Connect(world.ports["mocap_valid"], planner.GetInputPort("valid"))
    builder.Connect(world.robot_state, planner.GetInputPort("robot_state"))
    supervisor = builder.AddNamedSystem(
        "phase_supervisor", PhaseSupervisor(phase_params(scenario, z_rest)))
    for name in ("positions", "velocities", "normals"):
        builder.Connect(planner.GetOutputPort(f"desired_pad_{name}"),
                        supervisor.GetInputPort(f"planner_pad_{name}"))
    builder.Connect(world.ports["pad_positions"],
                    supervisor.GetInputPort("pad_positions"))
    builder.Connect(world.ports["pad_normals"],
                    supervisor.GetInputPort("pad_normals"))
    builder.Connect(world.ports["mocap_grab_points"],
                    supervisor.GetInputPort("grab_points"))
    builder.Connect(planner.GetOutputPort("object_estimate"),
                    supervisor.GetInputPort("object_estimate"))
    ik = add_centralized_ik(builder, world, scenario)
    for name in ("desired_pad_positions", "desired_pad_velocities",
                 "desired_pad_normals"):
        builder.Connect(supervisor.GetOutputPort(name), ik.GetInputPort(name))
    impedance = builder.AddNamedSystem(
        "joint_impedance",
        make_impedance_controller(arms.plant, scenario.impedance))
    builder.Connect(world.robot_state,
                    impedance.GetInputPort("estimated_state"))
    builder.Connect(ik.GetOutputPort("desired_state"),
                    impedance.GetInputPort("desired_state"))
    builder.Connect(ik.GetOutputPort("desired_acceleration"),
                    impedance.GetInputPort("desired_acceleration"))

    # Contact u1: projected inverse dynamics, on when the selector says so.
    params = controller_params(scenario.grasp, scenario.world,
                               period=CONTROL_PERIOD, start_time=0.0)
    contact = builder.AddNamedSystem(
        "projected_inverse_dynamics",
        ArmedProjectedInverseDynamics(arms.plant, arms.pads, params))
    builder.Connect(world.robot_state, contact.GetInputPort("robot_state"))
    builder.Connect(supervisor.GetOutputPort("desired_object_state"),
                    contact.GetInputPort("desired_object_state"))

    # The criterion (eq. 8, d = 6) and the selector (eq. 9 or a baseline).
    sample = 1.0 / scenario.mocap.rate_hz
    estimator = builder.AddNamedSystem(
        "confidence_estimator",
        ConfidenceEstimator(confidence_params(scenario), sample))
    builder.Connect(world.ports["pad_positions"],
                    estimator.GetInputPort("system_state"))
    builder.Connect(world.ports["mocap_grab_points"],
                    estimator.GetInputPort("agent_state"))
    builder.Connect(world.ports["mocap_all_valid"],
                    estimator.GetInputPort("valid"))
    builder.Connect(estimator.GetOutputPort("mean_relative"),
                    supervisor.GetInputPort("mean_relative"))
    selector = builder.AddNamedSystem("selector", make_selector(
        scenario.rule, n, sample, scenario.confidence.delta))
    decision = ("probability" if scenario.rule.selector == "confidence"
                else "measured_distance")
    builder.Connect(estimator.GetOutputPort(decision),
                    supervisor.GetInputPort("decision"))
    builder.Connect(supervisor.GetOutputPort("decision"),
                    selector.decision_input())
    builder.Connect(impedance.GetOutputPort("actuation"),
                    selector.GetInputPort("u_free"))
    builder.Connect(contact.GetOutputPort("actuation"),
                    selector.GetInputPort("u_contact"))
    builder.Connect(selector.GetOutputPort("mode"),
                    contact.GetInputPort("contact_mode"))
    builder.Connect(supervisor.GetOutputPort("phase"),
                    contact.GetInputPort("armed"))
    builder.Connect(selector.GetOutputPort("mode"),
                    supervisor.GetInputPort("mode"))
    builder.Connect(selector.GetOutputPort("control"), world.robot_actuation)

    # Ground truth and logs.
    sensor = builder.AddNamedSystem("pad_wrench_sensor", PadWrenchSensor(
        world.plant, world.pads, world.pad_geometries(), world.box_body,
        world.box_geometries()))
    builder.Connect(world.plant.get_contact_results_output_port(),
                    sensor.GetInputPort("contact_results"))
    builder.Connect(world.body_poses, sensor.GetInputPort("body_poses"))
    period = scenario.handover.log_period_s
    sources = {
        "robot": world.robot_state,
        "box": world.box_state,
        "true_wrenches": sensor.get_output_port(),
        "probability": estimator.GetOutputPort("probability"),
        "measured_distance": estimator.GetOutputPort("measured_distance"),
        "mode": selector.GetOutputPort("mode"),
        "phase": supervisor.GetOutputPort("phase"),
        "grab_points": world.ports["mocap_grab_points"],
        "pad_positions": world.ports["pad_positions"],
        "object_desired": supervisor.GetOutputPort("desired_object_state"),
        "qp_status": contact.GetOutputPort("qp_status"),
        "released": world.ports["operator_released"],
        "holding_force": world.ports["operator_holding_force"],
    }
    logs = {}
    for name, port in (sources.items() if with_logs else ()):
        logs[name] = LogVectorOutput(port, builder, period)
        logs[name].set_name(f"log_{name}")

    colour = None
    if meshcat is not None:
        from drake_handover.systems.meshcat_controls import ProbabilityColour
        colour = builder.AddNamedSystem("probability_colour", ProbabilityColour(
            meshcat, ["/overlays/grab_left", "/overlays/grab_right"],
            scenario.visualization.publish_period_s))
        builder.Connect(estimator.GetOutputPort("probability"),
                        colour.get_input_port())
    diagram = builder.Build()
    diagram.set_name("handover")
    return diagram, HandoverParts(
        world=world, planner=planner, supervisor=supervisor, ik=ik,
        impedance=impedance, estimator=estimator, selector=selector,
        contact=contact, sensor=sensor, logs=logs, z_rest=z_rest,
        scenario=scenario, probability_colour=colour)


# ---------------------------------------------------------------------------
# Ground truth and metrics.
# ---------------------------------------------------------------------------

def true_geometry(scenario: Scenario, robot: np.ndarray, box: np.ndarray):
    """From logged robot (28, T) and box (13, T) states, the true pads
    (T, 2, 3) and their +z (T, 2, 3), the grab points (T, 2, 3) and outward
    face normals (T, 2, 3), and the box centre in the left pad's frame
    (T, 3), on the arms plant (the same mounts as the world's)."""
    arms = make_arms_plant(scenario)
    plant, ctx = arms.plant, arms.plant.CreateDefaultContext()
    nq = plant.num_positions()
    T = robot.shape[1]
    pads, pad_z = np.zeros((T, 2, 3)), np.zeros((T, 2, 3))
    grabs, grab_z = np.zeros((T, 2, 3)), np.zeros((T, 2, 3))
    box_in_pad = np.zeros((T, 3))
    half = 0.5 * float(scenario.world.box_size[1])
    for k in range(T):
        plant.SetPositions(ctx, robot[:nq, k])
        R_B = quaternion_to_rotation(box[:4, k])
        p_B = box[4:7, k]
        for i, frame in enumerate(arms.pads):
            X = frame.CalcPoseInWorld(ctx)
            pads[k, i] = X.translation()
            pad_z[k, i] = X.rotation().matrix()[:, 2]
            sign = 1.0 if i == 0 else -1.0
            grab_z[k, i] = sign * R_B[:, 1]
            grabs[k, i] = p_B + half * grab_z[k, i]
            if i == 0:
                box_in_pad[k] = X.inverse().multiply(p_B)
    return pads, pad_z, grabs, grab_z, box_in_pad


def compute_metrics(parts: HandoverParts, context, wall_s: float,
                    sim_s: float):
    """metrics (dict) and series (dict of arrays) of a finished run."""
    sc, h = parts.scenario, parts.scenario.handover
    logs = {k: v.FindLog(context) for k, v in parts.logs.items()}
    t = logs["robot"].sample_times()
    data = {k: v.data() for k, v in logs.items()}
    robot, box = data["robot"], data["box"]
    pads, pad_z, grabs, grab_z, box_in_pad = true_geometry(sc, robot, box)
    # The true gap of each pad to its face along the face normal; a pad in
    # contact (contact results) has gap 0.
    gap = np.einsum("tij,tij->ti", pads - grabs, grab_z)
    force = np.linalg.norm(data["true_wrenches"].reshape(2, 6, -1)[:, 3:],
                           axis=1).T                      # (T, 2)
    touching = force > sc.metrics.touch_force_n
    gap = np.where(touching, 0.0, np.maximum(gap, 0.0))
    both = touching.all(axis=1)
    t_touch = float(t[np.argmax(both)]) if both.any() else None

    sel_ctx = parts.selector.GetMyContextFromRoot(context)
    transitions = parts.selector.transitions(sel_ctx)
    entries = [tr for tr in transitions if tr["to"] == 1]
    false = []
    for tr in entries:
        k = max(0, int(np.searchsorted(t, tr["time_s"], side="right")) - 1)
        if np.any(gap[k] > sc.metrics.false_gap_m):
            false.append({"time_s": tr["time_s"],
                          "gap_m": gap[k].tolist()})
    t_switch = entries[0]["time_s"] if entries else None
    delay = (t_switch - t_touch if (t_switch is not None and
                                    t_touch is not None) else None)

    sup_ctx = parts.supervisor.GetMyContextFromRoot(context)
    t_close = parts.supervisor.close_time(sup_ctx)
    t_release_robot = parts.supervisor.release_time(sup_ctx)
    released = data["released"][0] > 0.5
    t_release = float(t[np.argmax(released)]) if released.any() else None
    p = parts.supervisor.params
    t_place_end = (None if t_switch is None else t_switch + p.carry_delay_s
                   + p.carry_duration_s + p.lower_duration_s)
    # Slip: the box centre in the left pad's frame, from just after the
    # person lets go to the end of the lowering.
    slip_m, dropped = None, False
    if t_release is not None and t_place_end is not None:
        t_ref = t_release + sc.metrics.slip_reference_delay_s
        k_ref = min(int(np.searchsorted(t, t_ref)), len(t) - 1)
        window = (t >= t_ref) & (t <= t_place_end)
        drift = np.linalg.norm(box_in_pad - box_in_pad[k_ref], axis=1)
        if window.any():
            slip_m = float(drift[window].max())
            dropped = bool(np.any(drift[window] > sc.metrics.drop_slip_m))
    # The box must end resting on the table (not on the floor, not in a hand).
    final = box[4:7, -1]
    on_table = abs(final[2] - parts.z_rest) < sc.metrics.rest_tolerance_m
    if t_release is not None and not on_table:
        dropped = True
    target = np.asarray(sc.world.place_target_xy, float)
    place_error = float(np.linalg.norm(final[:2] - target))
    qp = data["qp_status"][:, -1]
    success = bool(entries and not dropped and on_table
                   and place_error < sc.metrics.place_tolerance_m and t_release is not None)
    metrics = {
        "success": success,
        "rule": sc.rule.name,
        "transition_count": len(entries),
        "exit_count": sum(1 for tr in transitions if tr["to"] == 0),
        "false_transitions": len(false),
        "detection_delay_s": delay,
        "slip_m": slip_m,
        "place_error_m": place_error,
        "dropped": dropped,
        "qp_failures": int(qp[1]),
        "real_time_factor": sim_s / wall_s if wall_s > 0 else None,
        "switch_time_s": t_switch,
        "true_touch_time_s": t_touch,
        "close_start_time_s": None if math.isnan(t_close) else t_close,
        "person_release_time_s": t_release,
        "robot_release_time_s": (None if math.isnan(t_release_robot)
                                 else t_release_robot),
        "gap_at_switch_m": (None if t_switch is None else gap[max(0, int(
            np.searchsorted(t, t_switch, side="right")) - 1)].tolist()),
        "false_transition_details": false,
        "box_final_xyz": final.tolist(),
        "qp_saturated_steps": int(qp[2]),
        "delta_m": float(sc.confidence.delta),
        "window": int(sc.confidence.window),
        "sim_time_s": float(sim_s),
        "wall_time_s": float(wall_s),
    }
    series = {"t": t, "box_xyz": box[4:7], "pads": pads, "grabs": grabs,
              "mocap_grabs": data["grab_points"], "gap": gap,
              "probability": data["probability"][0], "mode": data["mode"][0],
              "phase": data["phase"][0], "touching": both,
              "measured_distance": data["measured_distance"][0],
              "t_switch": t_switch, "t_touch": t_touch,
              "t_release": t_release}
    return metrics, series


# ---------------------------------------------------------------------------
# The job.
# ---------------------------------------------------------------------------

def _push_generalized_force(parts: HandoverParts, force_xyz) -> np.ndarray:
    """The plant's applied generalized force that pushes the box's centre
    of mass with `force_xyz` (world): the box's free joint's v is
    [w_WB, v_WB] in the world, so its generalized force is [0, f]."""
    plant = parts.world.plant
    tau = np.zeros(plant.num_velocities())
    start = parts.world.box_body.floating_velocities_start_in_v()
    tau[start + 3:start + 6] = force_xyz
    return tau


def simulate(scenario: Scenario, meshcat=None, live: bool = False,
             progress: bool = False, html: Path | None = None,
             controls=None):
    """Build and run the hand-over.  Returns (metrics, series, parts).
    `live`: real time, with the Meshcat buttons "Push box" (the first
    `operator.pushes` force and duration, else 15 N along +x for 0.2 s, on
    the box's centre of mass) and "Stop", and the delta_p slider acting on
    the selector's entry threshold during the run (`controls`: anything
    with MeshcatControls' poll()/close(); None makes MeshcatControls on
    `meshcat`)."""
    diagram, parts = build_handover_diagram(scenario, meshcat=meshcat)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    plant_ctx = parts.world.plant.GetMyContextFromRoot(context)
    push_port = parts.world.plant.get_applied_generalized_force_input_port()
    if not live:
        controls = None
    else:
        from drake_handover.systems.meshcat_controls import MeshcatControls
        simulator.set_target_realtime_rate(
            scenario.visualization.realtime_rate)
        entry = (scenario.rule.entry_threshold
                 if isinstance(parts.selector, HybridSelector) else None)
        if controls is None:
            controls = MeshcatControls(meshcat, entry)
        push_port.FixValue(plant_ctx, np.zeros(push_port.size()))
    if meshcat is not None and html is not None:
        start_recording(meshcat, scenario, live)
    simulator.Initialize()
    sel_ctx = parts.selector.GetMyContextFromRoot(context)
    pushes = scenario.operator.pushes
    push_force = pushes[0].force if pushes else [15.0, 0.0, 0.0]
    push_duration = pushes[0].duration_s if pushes else 0.2
    push_until = -1.0
    # The live controls' log (metrics["controls"]); the box's velocity at
    # the start and end of the last push shows that it was pushed.
    log = {"pushes": 0, "entry_threshold": None, "stopped": False,
           "max_connections": 0, "push_box_dv_mps": None}
    box_v = lambda: parts.world.plant.EvalBodySpatialVelocityInWorld(  # noqa: E731
        plant_ctx, parts.world.box_body).translational().copy()
    line = ProgressLine(scenario.duration_s, "handover", enabled=progress)
    chunk = 0.05 if live else 0.1
    t, wall0 = 0.0, time.perf_counter()
    while t < scenario.duration_s - 1e-9:
        t = min(scenario.duration_s, t + chunk)
        simulator.AdvanceTo(t)
        mode = parts.selector.mode(sel_ctx)
        line.update(t, f"mode={'contact' if mode else 'free'}")
        if controls is not None:
            new_pushes, stop, value = controls.poll()
            if meshcat is not None:
                log["max_connections"] = max(
                    log["max_connections"], meshcat.GetNumActiveConnections())
            if new_pushes > 0:
                log["pushes"] += new_pushes
                v_push = box_v()
                push_until = t + push_duration
                push_port.FixValue(plant_ctx, _push_generalized_force(
                    parts, push_force))
            elif 0 <= push_until <= t:
                push_until = -1.0
                log["push_box_dv_mps"] = float(np.linalg.norm(
                    box_v() - v_push))
                push_port.FixValue(plant_ctx, np.zeros(push_port.size()))
            if value is not None and abs(
                    value - parts.selector.entry_threshold(sel_ctx)) > 1e-9:
                parts.selector.set_thresholds(sel_ctx, entry_threshold=value)
                log["entry_threshold"] = float(value)
            if stop:
                log["stopped"] = True
                if push_until >= 0:  # stopped during a push
                    log["push_box_dv_mps"] = float(np.linalg.norm(
                        box_v() - v_push))
                break
    wall = time.perf_counter() - wall0
    line.done()
    if controls is not None:
        controls.close()
    if meshcat is not None and html is not None:
        write_replay(meshcat, html)
    metrics, series = compute_metrics(parts, context, wall,
                                      context.get_time())
    metrics["status"] = "stopped" if log["stopped"] else "completed"
    if controls is not None:
        metrics["controls"] = log
    parts.extra["simulator"] = simulator
    parts.extra["context"] = context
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
    fig = plot_fig5(series, out / "fig5.png",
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
