"""Kind `takeback`: a person takes the box back and the robots
feel it, without a force sensor.

The diagram:
  * the world (chains/world.py) with the mocap and the pads' FK; the
    presenting person (`Operator`, as in the hold job: holds the box where
    it starts, lets go when they feel the robots carry it) and the taking
    person (`Taker`, a seeded `hand_path.TakePath`: reaches in, takes hold,
    maybe hesitates, lifts and pulls away), their forces merged;
  * u1 (chains/contact.py) from t0 = hold.switch_time_s, tracking the
    presentation pose (the start, lifted hold.lift_m after
    hold.lift_delay_s over hold.lift_duration_s: the hold job's start);
  * `SupportEstimator` (support.py): the robots' share of the weight from
    the momentum observer and the mocap, P(share <= f) of support.py
    eq. (2);
  * two `ConfidenceEstimator`s (eq. 8, d = 3): each pad against its grab
    point from the mocap;
  * `TakebackSupervisor` (takeback_phases.py): the release rule, the
    squeeze ramp and the opening, the decision value to
  * a `HybridSelector` (eq. 9 with hysteresis) between
    u_contact = (1 - alpha) u1 + alpha u_o and u_free = u_o
    (`ReleaseController`: the pads open along their normals, then
    retreat, from their latched poses).

Ground truth (takeback_truth.py): the plant's contact results, and the
robots' clearance to both people's hands (systems/person_hands.py,
systems/hand_clearance.py).
Layer: jobs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pydrake.multibody.plant import ExternallyAppliedSpatialForceMultiplexer
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (Demultiplexer, Multiplexer,
                                        TrajectorySource)
from pydrake.trajectories import PiecewisePolynomial

from drake_handover.chains.robot import add_friction_compensation
from drake_handover.chains.contact import CONTROL_PERIOD, add_contact_chain
from drake_handover.chains.ground_truth import add_ground_truth
from drake_handover.chains.numerics import held_at_start
from drake_handover.chains.switching import mocap_relative_noise_std
from drake_handover.chains.station import World, add_world, make_local_meshcat
from drake_handover.confidence.probability import ConfidenceParams, noise_std_for
from drake_handover.control.carried_load import G
from drake_handover.planning.hand_path import TAKE_DRAWS, TakePath
from drake_handover.results import RunOptions, write_json
from drake_handover.runner import measure_series, run_simulation
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.jobs.takeback_metrics import compute_metrics  # noqa: F401 (its API)
from drake_handover.systems.confidence_estimator import ConfidenceEstimator
from drake_handover.systems.operator import add_operator
from drake_handover.systems.person_hands import add_person_hands
from drake_handover.systems.release_controller import ReleaseController
from drake_handover.control.contact_params import assumed_object_mass
from drake_handover.systems.selector import HybridSelector
from drake_handover.systems.support_estimator import (SupportEstimator,
                                                      SupportParams)
from drake_handover.systems.takeback_supervisor import TakebackSupervisor
from drake_handover.systems.taker import Taker
from drake_handover.planning.takeback_phases import TakebackPhaseParams
from drake_handover.planning.trajectories import min_jerk


def take_path(scenario: Scenario, p_grip) -> TakePath:
    """The taking person's path, drawn from the scenario's seed."""
    tb = scenario.takeback
    draws = np.random.default_rng([int(scenario.seed), 13]).uniform(
        size=TAKE_DRAWS)
    return TakePath.from_draws(
        draws, p_grip=p_grip, reach_from=tb.reach_from,
        reach_start_s=tb.reach_start_s,
        reach_start_jitter_s=tb.reach_start_jitter_s,
        reach_duration_s=tb.reach_duration_s,
        speed_variation=tb.speed_variation, grip_delay_s=tb.grip_delay_s,
        lift_m=tb.take_lift_m, pull_m=tb.pull_m,
        pull_yaw_deg=tb.pull_yaw_deg, lift_speed=tb.lift_speed,
        share_ramp_s=tb.share_ramp_s,
        hesitation_probability=tb.hesitation_probability,
        hesitation_duration_s=tb.hesitation_duration_s,
        hesitation_share=tb.hesitation_share)


def presentation_trajectory(scenario: Scenario, start_xyz):
    """[p, v, a] (9) source data: the hold job's start (hold.switch_time_s,
    lift_delay_s, lift_duration_s, lift_m): hold at the start, then a
    min-jerk lift of hold.lift_m, the presentation pose."""
    h = scenario.hold
    t_lift = h.switch_time_s + h.lift_delay_s
    times = np.linspace(t_lift, t_lift + h.lift_duration_s, 11)
    breaks = np.concatenate([[0.0], times, [times[-1] + 1e3]])
    z = [min_jerk((s - t_lift) / h.lift_duration_s)[0] * h.lift_m
         for s in breaks]
    samples = np.tile(np.asarray(start_xyz, float)[:, None], len(breaks))
    samples[2] += z
    return PiecewisePolynomial.CubicShapePreserving(breaks, samples, True)


def support_params(scenario: Scenario, weight: float) -> SupportParams:
    tb, m, r = scenario.takeback, scenario.mocap, scenario.robot
    sigma_m = (tb.use_mocap and scenario.grasp.translational_stiffness
               * m.noise_std / weight) or float("inf")
    return SupportParams(
        weight=weight, observer_gain=tb.observer_gain,
        stiffness_z=scenario.grasp.translational_stiffness,
        sigma_observer=tb.observer_noise_std,
        sigma_mocap=sigma_m if sigma_m > 0 else float("inf"),
        fraction=tb.fraction, window=int(tb.window),
        window_sigma=tb.window_noise_std, period=CONTROL_PERIOD,
        # A robot that is not its model: the observer's bias is learned
        # while the pads wait at their standoff (until u1 closes them).
        bias_learning_until_s=(None if r.is_ideal()
                               else scenario.hold.switch_time_s),
        link_mass_error=r.link_mass_error, link_com_error_m=r.link_com_error_m)


@dataclass
class TakebackParts:
    diagram: object
    world: World
    taker: Taker
    supervisor: TakebackSupervisor
    selector: HybridSelector
    support: SupportEstimator
    logs: dict
    scenario: Scenario
    extra: dict = field(default_factory=dict)


def _pad_estimator(builder, scenario, i, pads, grabs, valid, sigma):
    c = scenario.confidence
    est = builder.AddNamedSystem(f"pad_confidence_{'lr'[i]}",
                                 ConfidenceEstimator(ConfidenceParams(
                                     window=int(c.window), dim=3,
                                     delta=float(c.delta), model="posterior",
                                     noise_std=noise_std_for(c, sigma),
                                     outlier_gate=float(c.outlier_gate)),
                                     1.0 / scenario.mocap.rate_hz))
    builder.Connect(pads.get_output_port(i), est.GetInputPort("system_state"))
    builder.Connect(grabs.get_output_port(i), est.GetInputPort("agent_state"))
    builder.Connect(valid.get_output_port(i), est.GetInputPort("valid"))
    return est


def _add_people(builder, world, sc, box_xyz):
    """The person presenting the box (the hold's start) and the one taking
    it (their forces on the box through one multiplexer) and their hands
    as geometry: the presenter's until they let go, the taker's from the
    reach on.  Returns (presenter, taker)."""
    plant = world.plant
    presenter = add_operator(builder, sc.operator, plant, world.box_body,
                             name="presenter", connect_force=False)
    path = take_path(sc, box_xyz + [0.0, 0.0, sc.hold.lift_m])
    taker = builder.AddNamedSystem("taker", Taker(sc.operator, plant,
                                                  world.box_body, path))
    builder.Connect(plant.get_body_poses_output_port(),
                    taker.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    taker.GetInputPort("body_spatial_velocities"))
    bumps = world.ports.get("arm_push_force")
    forces = builder.AddNamedSystem(
        "person_forces", ExternallyAppliedSpatialForceMultiplexer(
            2 if bumps is None else 3))
    if bumps is not None:
        builder.Connect(bumps, forces.get_input_port(2))
    builder.Connect(presenter.GetOutputPort("applied_force"),
                    forces.get_input_port(0))
    builder.Connect(taker.GetOutputPort("applied_force"),
                    forces.get_input_port(1))
    builder.Connect(forces.get_output_port(),
                    plant.get_applied_spatial_force_input_port())
    # Their hands: the presenter's until they let go, the taker's from
    # the reach on.
    add_person_hands(builder, world, sc,
                     presenter.GetOutputPort("hand_position"),
                     released=presenter.GetOutputPort("released"),
                     name="presenter_hands")
    add_person_hands(builder, world, sc, taker.GetOutputPort("hand_position"),
                     holding=taker.GetOutputPort("engaged"),
                     name="taker_hands")
    return presenter, taker


def _add_pad_probabilities(builder, world, sc):
    """Each pad's confidence of contact (eq. (8), d = 3, against its grab
    point), multiplexed: the supervisor's `pad_probabilities`."""
    demux = {name: builder.AddNamedSystem(f"{name}_split", Demultiplexer(
        sizes)) for name, sizes in (("pads", [3, 3]), ("grabs", [3, 3]),
                                    ("valid", [1, 1]))}
    builder.Connect(world.ports["pad_positions"], demux["pads"].get_input_port())
    builder.Connect(world.ports["mocap_grab_points"],
                    demux["grabs"].get_input_port())
    builder.Connect(world.ports["mocap_valid"], demux["valid"].get_input_port())
    sigma = mocap_relative_noise_std(sc)
    pad_est = [_pad_estimator(builder, sc, i, demux["pads"], demux["grabs"],
                              demux["valid"], sigma) for i in range(2)]
    pad_p = builder.AddNamedSystem("pad_probabilities", Multiplexer([1, 1]))
    for i, est in enumerate(pad_est):
        builder.Connect(est.GetOutputPort("probability"),
                        pad_p.get_input_port(i))
    return pad_p


def _logged(world, support, pad_p, selector, supervisor, taker, presenter):
    """The ports the take-back logs beside the ground truth, by name."""
    return {
        "pad_support": support.GetOutputPort("pad_support"),
        "share": support.GetOutputPort("share"),
        "share_observer": support.GetOutputPort("share_observer"),
        "share_mocap": support.GetOutputPort("share_mocap"),
        "support_probability": support.GetOutputPort("probability"),
        "pad_probabilities": pad_p.get_output_port(),
        "mode": selector.GetOutputPort("mode"),
        "phase": supervisor.GetOutputPort("phase"),
        "blend": supervisor.GetOutputPort("blend"),
        "hand": taker.GetOutputPort("hand_position"),
        "taker_force": taker.GetOutputPort("holding_force"),
        "engaged": taker.GetOutputPort("engaged"),
        "presenter_released": presenter.GetOutputPort("released"),
        "pad_positions": world.ports["pad_positions"],
    }


def build_takeback(scenario: Scenario, meshcat=None) -> TakebackParts:
    """The take-back diagram (module doc)."""
    tb = scenario.takeback
    if not scenario.operator.enabled:
        raise ScenarioError("operator.enabled = false: the take-back needs "
                            "the person presenting the box; allowed: true")
    box_xyz = np.asarray(scenario.world.box_xyz, float)
    sc, _ = held_at_start(scenario)
    sc.operator.pushes = []

    builder = DiagramBuilder()
    world = add_world(builder, sc, meshcat=meshcat, add_operator=False)
    plant, arms = world.plant, world.arms
    presenter, taker = _add_people(builder, world, sc, box_xyz)

    desired = builder.AddNamedSystem("presentation_pose", TrajectorySource(
        presentation_trajectory(sc, box_xyz), 2))
    contact = add_contact_chain(builder, world, sc, desired.get_output_port(),
                                start_time=sc.hold.switch_time_s)
    release = builder.AddNamedSystem("release_controller", ReleaseController(
        arms.plant, arms.pads))
    builder.Connect(world.robot_state, release.GetInputPort("robot_state"))
    builder.Connect(contact.actuation, release.GetInputPort("u_contact"))

    weight = float(assumed_object_mass(sc.grasp, sc.world)) * G
    support = builder.AddNamedSystem("support_estimator", SupportEstimator(
        arms.plant, arms.pads, support_params(sc, weight), arms=arms))
    selector = builder.AddNamedSystem("selector", HybridSelector(
        arms.plant.num_velocities(), CONTROL_PERIOD,
        entry_threshold=tb.contact_entry_threshold,
        exit_threshold=tb.exit_threshold))
    builder.Connect(world.robot_state, support.GetInputPort("robot_state"))
    builder.Connect(selector.GetOutputPort("control"),
                    support.GetInputPort("actuation"))
    builder.Connect(desired.get_output_port(),
                    support.GetInputPort("desired_object_state"))
    builder.Connect(world.ports["mocap_grab_points"],
                    support.GetInputPort("mocap_grab_points"))
    builder.Connect(world.ports["mocap_all_valid"],
                    support.GetInputPort("mocap_valid"))

    pad_p = _add_pad_probabilities(builder, world, sc)

    supervisor = builder.AddNamedSystem("takeback_supervisor",
                                        TakebackSupervisor(
                                            TakebackPhaseParams.from_scenario(sc)))
    for name, port in (("support_probability",
                        support.GetOutputPort("probability")),
                       ("support_share", support.GetOutputPort("share")),
                       ("engaged", taker.GetOutputPort("engaged")),
                       ("mode", selector.GetOutputPort("mode")),
                       ("pad_probabilities", pad_p.get_output_port())):
        builder.Connect(port, supervisor.GetInputPort(name))
    builder.Connect(supervisor.GetOutputPort("blend"),
                    release.GetInputPort("blend"))
    builder.Connect(supervisor.GetOutputPort("opening"),
                    release.GetInputPort("opening"))
    builder.Connect(release.GetOutputPort("free_actuation"),
                    selector.GetInputPort("u_free"))
    builder.Connect(release.GetOutputPort("contact_actuation"),
                    selector.GetInputPort("u_contact"))
    builder.Connect(supervisor.GetOutputPort("decision"),
                    selector.GetInputPort("probability"))
    builder.Connect(add_friction_compensation(
        builder, sc, world.robot_state, selector.GetOutputPort("control"),
        world.arms), world.robot_actuation)

    truth = add_ground_truth(builder, world, tb.log_period_s, _logged(
        world, support, pad_p, selector, supervisor, taker, presenter))
    diagram = builder.Build()
    diagram.set_name("takeback")
    return TakebackParts(diagram=diagram, world=world, taker=taker,
                         supervisor=supervisor, selector=selector,
                         support=support, logs=truth.logs, scenario=sc)


def simulate(scenario: Scenario, meshcat=None, progress: bool = False,
             html: Path | None = None, live: bool = False):
    """Build and run the take-back; returns (metrics, series, parts)."""
    parts = build_takeback(scenario, meshcat=meshcat)
    record = run_simulation(parts.diagram, scenario, meshcat=meshcat,
                            live=live, progress=progress, html=html,
                            label="takeback")
    metrics, series = measure_series(record, lambda: compute_metrics(
        parts, record.context, record.wall_s, record.sim_s))
    return metrics, series, parts


def run(scenario: Scenario, options: RunOptions) -> dict:
    """Kind `takeback`: see the module doc.  Writes fig5_takeback.png,
    series.json and replay.html (options.html, default
    out_dir/replay.html) into options.out_dir and returns the metrics."""
    from drake_handover.plots import plot_takeback

    out = Path(options.out_dir)
    html = Path(options.html) if options.html is not None else \
        out / "replay.html"
    live = options.meshcat is not None
    metrics, series, _ = simulate(
        scenario, progress=options.progress, html=html, live=live,
        meshcat=options.meshcat if live else make_local_meshcat())
    if series:
        fig = plot_takeback(series, out / "fig5_takeback.png",
                            title=f"take-back, rule "
                                  f"{scenario.takeback.release_rule}, seed "
                                  f"{scenario.seed}")
        write_json(out / "series.json", {
            k: series[k] for k in ("t", "share", "robot_share_true",
                                   "support_probability", "mode", "phase")})
        metrics["fig5"] = str(fig)
    metrics["replay_html"] = str(html)
    return metrics
