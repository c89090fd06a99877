"""Kind `hold`: the contact controller holds, resists a push, carries, places.

The box starts between the two pads, each pad `planner.standoff` from its
grab face, held by the person (`operator.*`; for this job the person's hand
stays where the box starts).  Before `hold.switch_time_s` (t0) the
free-space joint impedance of eq. (18) holds the arms at the grasp posture
(solved by inverse kinematics from the box's start pose).  At t0 the switch
to the contact controller u1 (eqs. 19-27, `ProjectedInverseDynamics`) is
FORCED: a `HybridSelector` fed a probability that steps from 0 to 1 at t0
(detection by the confidence criterion is the end-to-end job's).  The
controller squeezes the box with the least torque its QP allows and takes
its weight; the person lets go by their own rule (the felt support falls
below a fraction of the weight).  A push (`operator.pushes`) arrives after
the release.  At `hold.carry_start_s` the desired object trajectory carries
the box over the place target on the table and lowers it onto the table.

Ground truth: the plant's contact results (hydroelastic contact surfaces)
give the pads' true wrenches (`PadWrenchSensor`), logged beside the QP's
predictions.

Metrics (metrics.json): slip_m (the box relative to the pads, maximum over
the hold from just after the release to the end of the lowering), dropped,
held_after_push, place_error_m, max_predicted_vs_true_normal_force_error_N
(while the box hangs in the grasp, from just after the release until it
touches the table; the touch-down transient, which the controller's model
does not contain, is max_normal_force_error_at_touchdown_N), qp_failures,
saturated_steps, and more.
Layer: jobs (composes chains and systems; runs with runner.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_handover.chains.robot import add_friction_compensation
from drake_handover.chains.contact import (CONTROL_PERIOD, ContactChain,
                                           add_contact_chain)
from drake_handover.chains.ground_truth import add_ground_truth
from drake_handover.chains.numerics import held_at_start, rest_height
from drake_handover.chains.station import World, add_world, make_local_meshcat
from drake_handover.results import RunOptions, write_json
from drake_handover.runner import measure_series, run_simulation
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.jobs.hold_metrics import compute_metrics  # noqa: F401 (its API)
from drake_handover.systems.impedance import make_impedance_controller
from drake_handover.systems.selector import HybridSelector
from drake_handover.planning.trajectories import ObjectTimeline


def desired_object_trajectory(scenario: Scenario, start_xyz,
                              z_rest: float) -> PiecewisePolynomial:
    """The desired object position: hold at the start; hold.lift_delay_s
    after the switch, lift by hold.lift_m (taking the box from the person);
    at hold.carry_start_s carry it (cubic, rest to rest) over the place
    target at the lifted height, lower it to z_rest - place_press_m, stay."""
    h = scenario.hold
    timeline = ObjectTimeline(
        start=np.asarray(start_xyz, float), lift=h.lift_m,
        place_xy=tuple(scenario.world.place_target_xy),
        place_z=z_rest - h.place_press_m,
        lift_start_s=h.switch_time_s + h.lift_delay_s,
        lift_duration_s=h.lift_duration_s, carry_start_s=h.carry_start_s,
        carry_duration_s=h.carry_duration_s,
        lower_duration_s=h.lower_duration_s)
    breaks, samples = timeline.knots(
        max(scenario.duration_s, timeline.end_s) + 1.0)
    return PiecewisePolynomial.CubicHermite(breaks, samples,
                                            np.zeros_like(samples))


@dataclass
class HoldDiagram:
    """The built hold diagram and the handles `run` needs."""
    diagram: object
    world: World
    controller: object
    selector: HybridSelector
    logs: dict
    q_grasp: np.ndarray
    z_rest: float
    scenario: Scenario
    contact: ContactChain = None


def build_hold(scenario: Scenario, meshcat=None) -> HoldDiagram:
    """The hold diagram (see the module doc)."""
    h = scenario.hold
    if scenario.duration_s < h.switch_time_s:
        raise ScenarioError(
            f"duration_s = {scenario.duration_s!r} ends before "
            f"hold.switch_time_s = {h.switch_time_s!r}; allowed: duration_s "
            f">= hold.switch_time_s")
    box_xyz = np.asarray(scenario.world.box_xyz, float)
    # The person holds the box where it starts (no approach).
    sc, q_grasp = held_at_start(scenario)

    builder = DiagramBuilder()
    world = add_world(builder, sc, meshcat=meshcat, add_mocap=False)
    arms = world.arms
    n = arms.plant.num_velocities()

    # Free space (before t0): eq. (18) holding the grasp posture.
    integral = any(k > 0 for k in sc.impedance.integral_gain)
    free = builder.AddNamedSystem(
        "free_space_impedance",
        make_impedance_controller(arms.plant, sc.impedance,
                                  integral_hold=integral))
    x_grasp = np.concatenate([q_grasp, np.zeros(n)])
    builder.Connect(world.robot_state, free.GetInputPort("estimated_state"))
    builder.Connect(
        builder.AddNamedSystem("grasp_posture",
                               ConstantVectorSource(x_grasp)).get_output_port(),
        free.GetInputPort("desired_state"))
    builder.Connect(
        builder.AddNamedSystem("zero_acceleration",
                               ConstantVectorSource(np.zeros(n))
                               ).get_output_port(),
        free.GetInputPort("desired_acceleration"))

    # Contact (from t0): projected inverse dynamics on the desired object
    # trajectory.
    z_rest = rest_height(world, sc)
    traj = desired_object_trajectory(sc, box_xyz, z_rest)
    desired = builder.AddNamedSystem(
        "desired_object_trajectory", TrajectorySource(traj, 2))
    contact = add_contact_chain(
        builder, world, sc, desired.get_output_port(),
        start_time=h.switch_time_s,
        bias_torque=(free.GetOutputPort("integral_torque") if integral
                     else None))

    # The forced switch at t0 through the eq. (9) selector.
    step = PiecewisePolynomial.ZeroOrderHold(
        [0.0, h.switch_time_s, h.switch_time_s + 1.0],
        np.array([[0.0, 1.0, 1.0]]))
    forced = builder.AddNamedSystem("forced_switch", TrajectorySource(step))
    selector = builder.AddNamedSystem(
        "selector", HybridSelector.forced(n, CONTROL_PERIOD))
    builder.Connect(free.GetOutputPort("actuation"),
                    selector.GetInputPort("u_free"))
    builder.Connect(contact.actuation, selector.GetInputPort("u_contact"))
    builder.Connect(forced.get_output_port(),
                    selector.GetInputPort("probability"))
    builder.Connect(add_friction_compensation(
        builder, sc, world.robot_state, selector.GetOutputPort("control"),
        world.arms), world.robot_actuation)
    if integral:
        builder.Connect(selector.GetOutputPort("mode"),
                        free.GetInputPort("integral_hold"))

    # Ground truth and logs.
    sources = {"predicted": contact.predicted_wrenches,
               "status": contact.qp_status,
               "desired": desired.get_output_port(),
               "mode": selector.GetOutputPort("mode")}
    if contact.observer is not None:
        sources["observed"] = contact.observer.GetOutputPort("pad_wrenches")
    if world.operator is not None:
        sources["released"] = world.operator.GetOutputPort("released")
        sources["holding_force"] = world.operator.GetOutputPort(
            "holding_force")
    truth = add_ground_truth(builder, world, h.log_period_s, sources)
    diagram = builder.Build()
    diagram.set_name("hold")
    return HoldDiagram(diagram=diagram, world=world,
                       controller=contact.controller, selector=selector,
                       logs=truth.logs, q_grasp=q_grasp, z_rest=z_rest,
                       scenario=sc, contact=contact)


# ---------------------------------------------------------------------------
# Metrics (the vocabulary of scene/truth.py).
# ---------------------------------------------------------------------------


# ---------------------------------------------------------------------------
# Plots (drake_handover/plots.py).
# ---------------------------------------------------------------------------

def plot_hold(series: dict, out_dir: Path, scenario: Scenario) -> list:
    """contact_forces.png (predicted vs true normal and tangential force per
    pad), box_height.png, internal_force.png.  Returns the paths."""
    from drake_handover import plots

    h = scenario.hold
    t_rel = series["t_release"]
    events = {"switch": h.switch_time_s, "release": t_rel,
              "carry": h.carry_start_s,
              "pushes": ([] if t_rel is None else
                         [(t_rel + p.time_s, t_rel + p.time_s + p.duration_s)
                          for p in scenario.operator.pushes])}
    out_dir = Path(out_dir)
    t = series["t"]
    return [
        plots.plot_hold_contact_forces(t, series["pred"], series["true"],
                                       events, out_dir / "contact_forces.png"),
        plots.plot_hold_box_height(t, series["box_z"],
                                   series["desired_xyz"][2], events,
                                   out_dir / "box_height.png"),
        plots.plot_hold_internal_force(t, series["fz_pred"],
                                       series["fz_true"], events,
                                       out_dir / "internal_force.png"),
    ]


# ---------------------------------------------------------------------------
# The job.
# ---------------------------------------------------------------------------

def simulate(scenario: Scenario, meshcat=None, progress: bool = False,
             html: Path | None = None, live: bool = False):
    """Build and run the hold diagram; returns (metrics, series, hd)."""
    hd = build_hold(scenario, meshcat=meshcat)
    record = run_simulation(hd.diagram, scenario, meshcat=meshcat, live=live,
                            progress=progress, html=html, label="hold")
    metrics, series = measure_series(record, lambda: compute_metrics(
        hd, record.context, record.wall_s, record.sim_s))
    return metrics, series, hd


def run(scenario: Scenario, options: RunOptions) -> dict:
    """Kind `hold`: see the module doc.  Writes the plots and series.json
    into options.out_dir and returns the metrics."""
    meshcat = options.meshcat
    if meshcat is None and options.html is not None:
        meshcat = make_local_meshcat()
    metrics, series, _ = simulate(scenario, meshcat=meshcat,
                                  progress=options.progress,
                                  html=options.html,
                                  live=options.meshcat is not None)
    out = Path(options.out_dir)
    if series:
        plots = plot_hold(series, out, scenario)
        write_json(out / "series.json", {
            "t": series["t"], "fz_pred": series["fz_pred"],
            "fz_true": series["fz_true"], "box_z": series["box_z"],
            "slip": series["slip"]})
        metrics["plots"] = [str(p) for p in plots]
    if options.html is not None:
        metrics["html"] = str(options.html)
    return metrics
