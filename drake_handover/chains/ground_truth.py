"""The ground-truth probes: PadWrenchSensor on the plant's contact results
(the force each pad truly exerts on the box) and the loggers behind the
metrics.

    truth = add_ground_truth(builder, world, period,
                             {"mode": selector_mode_port, ...})
    logs = {k: v.FindLog(context) for k, v in truth.logs.items()}

Logged always: `robot` (28, the robots' true state), `box` (13, the box's
free-body state) and `true_wrenches` (12, the pads' [left, right]
[torque, force] on the box in the pad frames); then the `sources` given,
in order.  Every logger publishes every `period` and is named
`log_<name>`; when the world has the person's hands, `hand_clearance`
(1, m: systems/hand_clearance.py) is logged too, every hands' period.  The simulation logs the sensor's world-frame wrenches
(`world_wrenches`, also in `logs`); `logs["true_wrenches"]` is a
`PadFrameWrenchLog`, whose `FindLog(context)` turns that log into the pad
frames on the pads' poses of the logged robot positions, on the world plant
itself: the same poses the plant had at each sample.

Layer: chains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput, VectorLog

from drake_handover.systems.hand_clearance import HandClearance
from drake_handover.systems.pad_wrench_sensor import (PadWrenchSensor,
                                                      pad_frame_wrenches)


@dataclass
class GroundTruth:
    """What `add_ground_truth` added."""
    sensor: PadWrenchSensor
    # The pads' true wrenches on the box, world frame, about W_o (12).
    world_wrenches: OutputPort
    # name -> VectorLogSink (robot, box, world_wrenches, then the sources)
    # and the PadFrameWrenchLog `true_wrenches`.
    logs: dict = field(default_factory=dict)


class PadFrameWrenchLog:
    """`true_wrenches` (12, T) of a run, read like a VectorLogSink:
    `FindLog(context)` is a VectorLog of the pad-frame wrenches
    (`pad_frame_wrenches`) of the `world_wrenches` and `robot` logs,
    sample by sample (both log at the same times)."""

    def __init__(self, world, wrench_log, robot_log):
        self._plant = world.plant
        self._wrench_log, self._robot_log = wrench_log, robot_log
        self._q_index = world.arm_position_indices()
        # Per pad: its body and the pad frame in it (X_WP = X_WB X_BP, as
        # the plant's geometry poses are its bodies' poses X_WB).
        self._pads = [(frame.body(), frame.GetFixedPoseInBodyFrame())
                      for frame in world.pads]

    def pad_poses(self, robot: np.ndarray, samples) -> np.ndarray:
        """(T, 2, 3, 4): the pads' [R_WP | p_WP] at the given sample
        indices of a `robot` log (28, T) (zero elsewhere)."""
        plant = self._plant
        ctx = plant.CreateDefaultContext()
        q = plant.GetPositions(ctx)
        X = np.zeros((robot.shape[1], 2, 3, 4))
        for k in samples:
            q[self._q_index] = robot[:len(self._q_index), k]
            plant.SetPositions(ctx, q)
            for i, (body, X_BP) in enumerate(self._pads):
                X[k, i] = (plant.EvalBodyPoseInWorld(ctx, body)
                           @ X_BP).GetAsMatrix34()
        return X

    def FindLog(self, context) -> VectorLog:
        wrenches = self._wrench_log.FindLog(context)
        world = wrenches.data()
        robot = self._robot_log.FindLog(context).data()
        touching = np.flatnonzero(np.any(world != 0.0, axis=0))
        true = pad_frame_wrenches(world, self.pad_poses(robot, touching))
        log = VectorLog(12)
        log.Reserve(true.shape[1])
        for t, sample in zip(wrenches.sample_times(), true.T):
            log.AddData(t, sample)
        return log


def add_ground_truth(builder: DiagramBuilder, world, period: float,
                     sources: dict | None = None,
                     with_logs: bool = True) -> GroundTruth:
    """Add the sensor and (unless `with_logs` is False: a diagram for
    drawing) the loggers of the module doc."""
    sensor = builder.AddNamedSystem("pad_wrench_sensor", PadWrenchSensor(
        world.pad_geometries(), world.box_geometries()))
    builder.Connect(world.plant.get_contact_results_output_port(),
                    sensor.GetInputPort("contact_results"))
    truth = GroundTruth(sensor=sensor, world_wrenches=sensor.get_output_port())
    if not with_logs:
        return truth
    ports = {"robot": world.true_robot_state, "box": world.box_state,
             "world_wrenches": truth.world_wrenches, **(sources or {})}
    for name, port in ports.items():
        truth.logs[name] = LogVectorOutput(port, builder, period)
        truth.logs[name].set_name(f"log_{name}")
    truth.logs["true_wrenches"] = PadFrameWrenchLog(
        world, truth.logs["world_wrenches"], truth.logs["robot"])
    if world.hands:
        clearance = builder.AddNamedSystem("hand_clearance", HandClearance(
            [g for hands in world.hands for g in hands.geometry_ids],
            world.robot_geometries(),
            world.scene_graph.model_inspector()))
        builder.Connect(world.scene_graph.get_query_output_port(),
                        clearance.GetInputPort("geometry_query"))
        truth.logs["hand_clearance"] = LogVectorOutput(
            clearance.get_output_port(), builder, world.hands[0].period)
        truth.logs["hand_clearance"].set_name("log_hand_clearance")
    return truth
