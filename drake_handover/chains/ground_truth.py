"""The ground-truth probes: PadWrenchSensor on the plant's contact results
(the force each pad truly exerts on the box) and the loggers behind the
metrics.

    truth = add_ground_truth(builder, world, period,
                             {"mode": selector_mode_port, ...})
    logs = {k: v.FindLog(context) for k, v in truth.logs.items()}

Logged always: `robot` (28, the robots' state), `box` (13, the box's
free-body state) and `true_wrenches` (12, the sensor's [left, right]
[torque, force] on the box); then the `sources` given, in order.  Every
logger publishes every `period` and is named `log_<name>`.

Layer: chains.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import LogVectorOutput

from drake_handover.systems.pad_wrench_sensor import PadWrenchSensor


@dataclass
class GroundTruth:
    """What `add_ground_truth` added."""
    sensor: PadWrenchSensor
    # The pads' true wrenches on the box (12).
    true_wrenches: OutputPort
    # name -> VectorLogSink (robot, box, true_wrenches, then the sources).
    logs: dict = field(default_factory=dict)


def add_ground_truth(builder: DiagramBuilder, world, period: float,
                     sources: dict | None = None,
                     with_logs: bool = True) -> GroundTruth:
    """Add the sensor and (unless `with_logs` is False: a diagram for
    drawing) the loggers of the module doc."""
    sensor = builder.AddNamedSystem("pad_wrench_sensor", PadWrenchSensor(
        world.plant, world.pads, world.pad_geometries(), world.box_body,
        world.box_geometries()))
    builder.Connect(world.plant.get_contact_results_output_port(),
                    sensor.GetInputPort("contact_results"))
    builder.Connect(world.plant.get_geometry_pose_output_port(),
                    sensor.GetInputPort("geometry_poses"))
    truth = GroundTruth(sensor=sensor, true_wrenches=sensor.get_output_port())
    if not with_logs:
        return truth
    ports = {"robot": world.robot_state, "box": world.box_state,
             "true_wrenches": truth.true_wrenches, **(sources or {})}
    for name, port in ports.items():
        truth.logs[name] = LogVectorOutput(port, builder, period)
        truth.logs[name].set_name(f"log_{name}")
    return truth
