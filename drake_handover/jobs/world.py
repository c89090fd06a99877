"""Kind `world`: the arms hold their posture (GravityHold: gravity
compensation + joint PD, world.hold_*) while the person (if enabled)
carries the box in.

Metrics: arm_posture_drift_max_rad, arm_start_error_rad, box_final_xyz,
box_final_speed_mps, box_min_z_m, and with the mocap its valid fraction and
median grab-point error; with the person, the hand's final position.

Layer: jobs (composes chains and systems; runs with runner.py).
"""

from __future__ import annotations

import numpy as np

from pydrake.systems.framework import DiagramBuilder

from drake_handover.chains.station import add_world, make_local_meshcat
from drake_handover.results import RunOptions
from drake_handover.runner import measure, run_simulation
from drake_handover.scenario import Scenario
from drake_handover.systems.gravity_hold import GravityHold

#: The period at which the run is measured, s.
SAMPLE_S = 0.05


def build_world_job(scenario: Scenario, meshcat=None):
    """The `world` job's diagram: the world with both arms held at their q0
    by `GravityHold`.  Returns (diagram, world)."""
    builder = DiagramBuilder()
    world = add_world(builder, scenario, meshcat=meshcat)
    hold = builder.AddNamedSystem("gravity_hold", GravityHold(
        world.arms.plant, world.arms.q0,
        kp=scenario.world.hold_stiffness, kd=scenario.world.hold_damping))
    builder.Connect(world.robot_state, hold.get_input_port())
    builder.Connect(hold.get_output_port(), world.robot_actuation)
    diagram = builder.Build()
    diagram.set_name("world")
    return diagram, world


class _Probe:
    """Posture drift, the box's lowest point and the mocap's error, sampled
    after every chunk."""

    def __init__(self, world):
        self.world = world
        self.drift, self.box_min_z = 0.0, None
        self.checks, self.valid, self.errors = 0, 0, []
        self.q_start = None

    def start(self, context):
        w = self.world
        plant_context = w.plant.GetMyContextFromRoot(context)
        self.q_start = w.arm_positions(plant_context)
        self.box_min_z = w.box_pose(plant_context).translation()[2]

    def __call__(self, t, context):
        w = self.world
        plant_context = w.plant.GetMyContextFromRoot(context)
        q = w.arm_positions(plant_context)
        self.drift = max(self.drift, float(np.max(np.abs(q - w.arms.q0))))
        self.box_min_z = min(self.box_min_z, float(
            w.box_pose(plant_context).translation()[2]))
        if w.mocap is not None:
            # The latest mocap sample against the true grab points now.
            mocap_context = w.mocap.GetMyContextFromRoot(context)
            grab = np.asarray(w.mocap.GetOutputPort("grab_points").Eval(
                mocap_context)).reshape(2, 3)
            valid = np.asarray(w.mocap.GetOutputPort("valid").Eval(
                mocap_context))
            for i, frame in enumerate(w.grabs):
                self.checks += 1
                if valid[i] > 0.5:
                    self.valid += 1
                    true = frame.CalcPoseInWorld(plant_context).translation()
                    self.errors.append(float(np.linalg.norm(grab[i] - true)))


def _metrics(scenario, world, probe: _Probe, record) -> dict:
    context = record.context
    plant_context = world.plant.GetMyContextFromRoot(context)
    X_WB = world.box_pose(plant_context)
    v_box = world.plant.EvalBodySpatialVelocityInWorld(
        plant_context, world.box_body)
    wall, sim = record.wall_s, record.sim_s
    metrics = {
        "sim_time_s": sim,
        "wall_time_s": wall,
        "real_time_factor": sim / wall if wall > 0 else None,
        "time_step_s": float(scenario.plant.time_step),
        "contact_model": scenario.plant.contact_model,
        "arm_posture_drift_max_rad": probe.drift,
        "arm_start_error_rad": float(np.max(np.abs(probe.q_start
                                                   - world.arms.q0))),
        "box_final_xyz": X_WB.translation().tolist(),
        "box_final_speed_mps": float(np.linalg.norm(v_box.translational())),
        "box_min_z_m": probe.box_min_z,
    }
    if world.mocap is not None and probe.checks:
        # Checked every 0.05 s: the valid fraction and the grab-point error
        # (noise plus up to one sample period of motion, 1/rate_hz).
        metrics["mocap_valid_fraction"] = probe.valid / probe.checks
        metrics["mocap_grab_error_median_mm"] = (
            1e3 * float(np.median(probe.errors)) if probe.errors else None)
    if world.operator is not None:
        op_context = world.operator.GetMyContextFromRoot(context)
        hand = world.operator.GetOutputPort("hand_position").Eval(op_context)
        metrics["hand_final_xyz"] = np.asarray(hand).tolist()
        metrics["box_to_hand_m"] = float(
            np.linalg.norm(X_WB.translation() - hand))
        metrics["operator_released"] = bool(
            world.operator.GetOutputPort("released").Eval(op_context)[0] > 0.5)
    return metrics


def simulate(scenario: Scenario, meshcat=None, live: bool = False,
             progress: bool = False, html=None):
    """Build and run the world job; returns (metrics, world)."""
    diagram, world = build_world_job(scenario, meshcat)
    probe = _Probe(world)

    record = run_simulation(
        diagram, scenario, meshcat=meshcat, live=live, progress=progress,
        html=html, on_start=probe.start, on_chunk=probe, chunk_s=SAMPLE_S,
        label="world")
    return measure(record, lambda: _metrics(scenario, world, probe,
                                            record)), world


def run(scenario: Scenario, options: RunOptions) -> dict:
    """Kind `world` (module doc).  Headless and as fast as possible unless a
    live Meshcat is given (then at visualization.realtime_rate).  With
    options.html, records and writes Meshcat's self-contained replay."""
    meshcat = options.meshcat
    if meshcat is None and options.html is not None:
        meshcat = make_local_meshcat()
    metrics, _ = simulate(scenario, meshcat=meshcat,
                          live=options.meshcat is not None,
                          progress=options.progress, html=options.html)
    if options.html is not None:
        metrics["html"] = str(options.html)
    return metrics
