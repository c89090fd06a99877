"""The reach job (issue 4): the free-space phase of the hand-over.

The person carries the box in; the mocap sees it; the virtual-object planner
(eqs. 14-16, systems/virtual_object.py) turns it into desired pad motions;
the centralised IK (systems/ik.py) turns those into q_d, qd_d, qdd_d for
both arms at once; the joint impedance controller (eq. 18,
systems/impedance.py) tracks them on the simulated arms.  The pads stop at
`planner.standoff` from the faces: no contact controller here.

Layer: diagram.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_handover import world as world_mod
from drake_handover.world import PAD_FRAMES, make_robot_diagram  # noqa: F401
from drake_handover.plots import plot_reach_distances
from drake_handover.results import ProgressLine, RunOptions
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.systems.ik import CentralizedIk
from drake_handover.systems.impedance import make_impedance_controller
from drake_handover.systems.virtual_object import make_planner

def handover_posture(ik, scenario: Scenario, q0) -> np.ndarray:
    """Both arms' posture with the pads at standoff on a box resting, axis-
    aligned, at the intercept point: found by the IK itself from q0 (so it
    is the posture the reach converges to, mirror-symmetric for mirrored
    mounts).  The IK's joint centering pulls toward it (ik.centering_posture
    = handover), which keeps the arms well conditioned at the hand-over:
    centering toward q0 (pads facing +x) lets them drift into postures where
    the elbow's 75 deg/s limit throttles the last centimetres."""
    cfg = scenario.planner
    x_ic = np.asarray(cfg.intercept_xyz if cfg.intercept_xyz is not None
                      else scenario.operator.handover_xyz, float)
    reach = 0.5 * scenario.world.box_size[1] + cfg.standoff
    y = np.array([0.0, 1.0, 0.0])
    p_d = np.concatenate([x_ic + reach * y, x_ic - reach * y])
    n_d = np.concatenate([-y, y])
    return ik.settle(q0, p_d, n_d, duration_s=2.0)


# ---------------------------------------------------------------------------
# The diagram.
# ---------------------------------------------------------------------------

@dataclass
class Reach:
    """Handles of the reach diagram."""
    diagram: object
    world: object
    planner: object
    ik: object
    impedance: object
    saturation_log: object


def add_centralized_ik(builder: DiagramBuilder, world, scenario: Scenario,
                       name: str = "centralized_ik") -> CentralizedIk:
    """Add the centralised IK of both arms on the world's robot model,
    centred as `scenario.ik.centering_posture` says, its `robot_state`
    connected; the caller connects the pad references."""
    robot, instances = make_robot_diagram(scenario)
    q0 = world.arms.q0
    ik = builder.AddNamedSystem(name, CentralizedIk(
        robot, instances, PAD_FRAMES, q0, scenario.ik))
    if scenario.ik.centering_posture == "handover":
        ik.set_nominal_posture(handover_posture(ik, scenario, q0))
    builder.Connect(world.robot_state, ik.GetInputPort("robot_state"))
    return ik


def build_reach(scenario: Scenario, meshcat=None) -> Reach:
    """World + person + mocap + planner + IK + impedance, wired."""
    builder = DiagramBuilder()
    world = world_mod.build_world(builder, scenario, meshcat=meshcat)
    if world.mocap is None or world.operator is None:
        raise ScenarioError("operator.enabled = false: the reach job needs "
                            "the person carrying the box; allowed: true")
    arms = world.arms
    planner = builder.AddNamedSystem("planner", make_planner(arms, scenario))
    builder.Connect(world.ports["mocap_grab_points"],
                    planner.GetInputPort("grab_points"))
    builder.Connect(world.ports["mocap_valid"], planner.GetInputPort("valid"))
    builder.Connect(world.robot_state, planner.GetInputPort("robot_state"))

    ik = add_centralized_ik(builder, world, scenario, "ik")
    for name in ("desired_pad_positions", "desired_pad_velocities",
                 "desired_pad_normals"):
        builder.Connect(planner.GetOutputPort(name), ik.GetInputPort(name))

    ctrl = builder.AddNamedSystem(
        "impedance", make_impedance_controller(arms.plant, scenario.impedance))
    builder.Connect(world.robot_state, ctrl.GetInputPort("estimated_state"))
    builder.Connect(ik.GetOutputPort("desired_state"),
                    ctrl.GetInputPort("desired_state"))
    builder.Connect(ik.GetOutputPort("desired_acceleration"),
                    ctrl.GetInputPort("desired_acceleration"))
    builder.Connect(ctrl.GetOutputPort("actuation"), world.robot_actuation)
    step = scenario.plant.time_step or 0.001
    sat_log = LogVectorOutput(ctrl.GetOutputPort("saturated"), builder, step)
    sat_log.set_name("saturation_log")
    diagram = builder.Build()
    diagram.set_name("reach")
    return Reach(diagram=diagram, world=world, planner=planner, ik=ik,
                 impedance=ctrl, saturation_log=sat_log)


# ---------------------------------------------------------------------------
# Measurements on the simulated plant (the truth, not the controllers' view).
# ---------------------------------------------------------------------------

class _Truth:
    """True pad/grab geometry, arm-arm distance and joint-limit violation."""

    def __init__(self, world, scenario: Scenario):
        self.world = world
        plant = world.plant
        self.standoff = scenario.planner.standoff
        inspector = world.scene_graph.model_inspector()
        self._ids = []
        for inst in (world.left_arm, world.right_arm):
            ids = set()
            for body_index in plant.GetBodyIndices(inst):
                body = plant.get_body(body_index)
                for gid in plant.GetCollisionGeometriesForBody(body):
                    ids.add(gid)
            self._ids.append(ids)
        del inspector
        self._joints = [plant.GetJointByName(name, inst)
                        for inst in (world.left_arm, world.right_arm)
                        for name in world_mod.JOINT_NAMES]
        self._lo = np.array([j.position_lower_limits()[0]
                             for j in self._joints])
        self._hi = np.array([j.position_upper_limits()[0]
                             for j in self._joints])

    def pad_errors(self, ctx) -> np.ndarray:
        """|pad_i - (grab_i + standoff n_i)| for both arms (2,)."""
        w = self.world
        errs = []
        for pad, grab in zip(w.pads, w.grabs):
            X_P = pad.CalcPoseInWorld(ctx)
            X_G = grab.CalcPoseInWorld(ctx)
            target = X_G.translation() + self.standoff * \
                X_G.rotation().matrix()[:, 2]
            errs.append(np.linalg.norm(X_P.translation() - target))
        return np.array(errs)

    def arm_arm_distance(self, ctx, max_distance=0.5) -> float:
        query = self.world.plant.get_geometry_query_input_port().Eval(ctx)
        best = max_distance
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(
                max_distance):
            a, b = pair.id_A, pair.id_B
            if (a in self._ids[0] and b in self._ids[1]) or \
                    (a in self._ids[1] and b in self._ids[0]):
                best = min(best, pair.distance)
        return float(best)

    def joint_limit_violation(self, ctx) -> float:
        q = np.array([j.get_angle(ctx) for j in self._joints])
        return float(max(0.0, np.max(self._lo - q), np.max(q - self._hi)))


# Arrival at standoff: within ARRIVAL_TOL of the standoff point ...
ARRIVAL_TOL = 0.01
# ... and staying within STAY_TOL of it from then on (the box still sways;
# an arm whose elbow is at its speed limit may lag up to ~2 cm meanwhile).
STAY_TOL = 0.02


def _first_entry(t, err, tol=ARRIVAL_TOL):
    """The first time err is within tol (NaN if never)."""
    inside = np.nonzero(err <= tol)[0]
    return float(t[inside[0]]) if inside.size else float("nan")


def _arrival_time(t, err, tol=ARRIVAL_TOL, stay=STAY_TOL):
    """Arrival at standoff: the first time err is within tol AFTER WHICH it
    never leaves the band `stay` again (NaN if never).  A pad that sweeps
    through its grab point and falls behind again (a fly-by) has not
    arrived; `_first_entry` reports the first touch of the 1 cm ball."""
    outside = np.nonzero(err > stay)[0]
    start = outside[-1] + 1 if outside.size else 0
    inside = np.nonzero(err[start:] <= tol)[0]
    return float(t[start + inside[0]]) if inside.size else float("nan")


def run(scenario: Scenario, options: RunOptions) -> dict:
    """Kind `reach`: the arms reach for the box the person carries in, and
    wait at standoff.  Metrics: arrival_time_gap_s, max_tracking_error_m,
    min_arm_arm_distance_m, max_joint_limit_violation_rad, saturated_steps,
    and more; writes reach_distances.png (and the Meshcat replay with
    options.html)."""
    from pydrake.common import RandomGenerator

    meshcat = options.meshcat
    if meshcat is None and options.html is not None:
        meshcat = world_mod.make_local_meshcat()
    reach = build_reach(scenario, meshcat)
    world = reach.world
    simulator = Simulator(reach.diagram)
    context = simulator.get_mutable_context()
    reach.diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    if options.meshcat is not None:
        simulator.set_target_realtime_rate(
            scenario.visualization.realtime_rate)
    if meshcat is not None and options.html is not None:
        meshcat.StartRecording(
            frames_per_second=1.0 / scenario.visualization.publish_period_s,
            set_visualizations_while_recording=options.meshcat is not None)
    simulator.Initialize()
    plant_ctx = world.plant.GetMyContextFromRoot(context)
    op_ctx = world.operator.GetMyContextFromRoot(context)
    box_stop = float(world.operator.path(op_ctx).arrival_time())
    truth = _Truth(world, scenario)

    progress = ProgressLine(scenario.duration_s, "reach",
                            enabled=options.progress)
    sample = 0.01
    steps = max(1, int(math.ceil(scenario.duration_s / sample)))
    ts, errs, dists, viol, gammas = [], [], [], [], []
    wall0 = time.perf_counter()
    for k in range(1, steps + 1):
        t = min(scenario.duration_s, k * sample)
        simulator.AdvanceTo(t)
        ts.append(t)
        errs.append(truth.pad_errors(plant_ctx))
        dists.append(truth.arm_arm_distance(plant_ctx))
        viol.append(truth.joint_limit_violation(plant_ctx))
        gammas.append(reach.planner.GetOutputPort("gamma").Eval(
            reach.planner.GetMyContextFromRoot(context))[0])
        progress.update(t)
    wall = time.perf_counter() - wall0
    progress.done()
    if meshcat is not None and options.html is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
        Path(options.html).write_text(meshcat.StaticHtml())

    t = np.array(ts)
    errs = np.array(errs)
    dists = np.array(dists)
    arrival = [_arrival_time(t, errs[:, i]) for i in range(2)]
    first = [_first_entry(t, errs[:, i]) for i in range(2)]
    both = max(arrival) if not np.isnan(arrival).any() else float("nan")
    # Tracking: after both pads have arrived AND the approach is over (the
    # box only sways in the person's hand).
    after = (t >= max(both, box_stop)) if not math.isnan(both) else \
        np.zeros_like(t, bool)
    # After arrival: from both pads' arrival to the end of the run.
    settled = (t >= both) if not math.isnan(both) else np.zeros_like(t, bool)
    # Overshoot: the worst error from the FIRST entry into the 1 cm ball to
    # the end of the approach (a fly-by shows here).
    first_both = max(first) if not np.isnan(first).any() else float("nan")
    settle = (t >= first_both) & (t <= box_stop) \
        if not math.isnan(first_both) else np.zeros_like(t, bool)
    sat = reach.saturation_log.FindLog(context).data()[0]
    metrics = {
        "arrival_time_gap_s": abs(arrival[0] - arrival[1]),
        "max_tracking_error_m": float(errs[after].max()) if after.any()
        else float("nan"),
        "min_arm_arm_distance_m": float(dists.min()),
        "max_joint_limit_violation_rad": float(max(viol)),
        "saturated_steps": int(np.count_nonzero(sat > 0)),
        "max_error_after_arrival_m": float(errs[settled].max())
        if settled.any() else float("nan"),
        "max_overshoot_m": float(errs[settle].max())
        if settle.any() else float("nan"),
        "arrival_time_left_s": arrival[0],
        "arrival_time_right_s": arrival[1],
        "first_entry_left_s": first[0],
        "first_entry_right_s": first[1],
        "arrival_tolerance_m": ARRIVAL_TOL,
        "stay_tolerance_m": STAY_TOL,
        "box_stop_time_s": box_stop,
        "arrived_before_box_stopped": bool(both < box_stop),
        "final_pad_error_m": errs[-1].tolist(),
        "safety_distance_m": float(scenario.ik.safety_distance),
        "final_gamma": float(gammas[-1]),
        "sim_time_s": float(scenario.duration_s),
        "wall_time_s": wall,
        "real_time_factor": scenario.duration_s / wall if wall > 0 else None,
    }
    png = plot_reach_distances(
        t, errs, dists, np.array(gammas), Path(options.out_dir) /
        "reach_distances.png", standoff_tol=0.01,
        safety=scenario.ik.safety_distance, arrival=arrival,
        box_stop=box_stop)
    metrics["plot"] = str(png)
    if options.html is not None:
        metrics["html"] = str(options.html)
    return metrics
