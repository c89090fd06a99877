"""Benchmark: what the simulated person and the mocap cost per simulated second.

Prints a table of wall time per simulated second (and real-time factor) for
a free 1.5 kg box at 1 ms (SAP) in four diagrams: the box alone, + the
Operator carrying it, + the Mocap at 240 Hz, + the pads' forward kinematics
of the world's two iiwa arms (with encoder noise) feeding the mocap's
occlusion test.  The difference between rows is the cost of each system.
The CPU columns divide by the process's CPU time instead of the wall clock
(steadier on a loaded, shared machine); `+CPU us/step` is the row's CPU
cost per 1 ms plant step over the previous row, i.e. the added system's.
Each row takes the best of --repeats runs.

Usage: python benchmarks/bench_opmocap.py [--duration 3.0] [--repeats 3]
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np

from pydrake.common import RandomGenerator
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_handover.scenario import MocapConfig, OperatorConfig, Scenario
from drake_handover.systems.mocap import add_mocap
from drake_handover.systems.operator import add_operator
from drake_handover.systems.pad_kinematics import add_pad_forward_kinematics


def _build(with_operator, with_mocap, with_fk):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=0.001, discrete_contact_approximation="sap"), builder)
    box = plant.AddRigidBody(
        "box", SpatialInertia.SolidBoxWithMass(1.5, 0.3, 0.4, 0.3))
    frames = [plant.AddFrame(FixedOffsetFrame(
        name, box.body_frame(),
        RigidTransform(RollPitchYaw(-sign * np.pi / 2, 0, 0),
                       [0, sign * 0.2, 0])))
        for name, sign in (("grab_left", 1), ("grab_right", -1))]
    if not with_operator:
        plant.mutable_gravity_field().set_gravity_vector([0, 0, 0])
    plant.Finalize()
    plant.SetDefaultFloatingBaseBodyPose(box, RigidTransform([1.6, 0, 1.0]))
    if with_operator:
        add_operator(builder, OperatorConfig(), plant, box)
    if with_mocap:
        mocap = add_mocap(builder, MocapConfig(), plant, box, frames)
        if with_fk:
            from drake_handover.scene.plant import make_arms_plant
            arms = make_arms_plant(Scenario())
            fk = add_pad_forward_kinematics(builder, arms.plant, arms.pads,
                                            encoder_noise_std=1e-4)
            q = np.zeros(arms.plant.num_multibody_states())
            src = builder.AddSystem(ConstantVectorSource(q))
            builder.Connect(src.get_output_port(0),
                            fk.GetInputPort("robot_state"))
            builder.Connect(fk.GetOutputPort("pad_positions"),
                            mocap.GetInputPort("pad_positions"))
    return builder.Build()


def _time(flags, duration):
    diagram = _build(*flags)
    context = diagram.CreateDefaultContext()
    diagram.SetRandomContext(context, RandomGenerator(0))
    sim = Simulator(diagram, context)
    sim.Initialize()
    t0, c0 = time.perf_counter(), time.process_time()
    sim.AdvanceTo(duration)
    return ((time.perf_counter() - t0) / duration,
            (time.process_time() - c0) / duration)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rows = [("box alone", False, False, False),
            ("+ operator", True, False, False),
            ("+ operator + mocap 240 Hz", True, True, False),
            ("+ operator + mocap + pad FK", True, True, True)]
    print(f"{'diagram':32s} {'wall s / sim s':>15s} {'real-time factor':>17s}"
          f" {'RTF cpu':>8s} {'+CPU us/step':>13s}")
    previous = None
    for name, *flags in rows:
        runs = [_time(flags, args.duration) for _ in range(args.repeats)]
        wall = min(r[0] for r in runs)
        cpu = min(r[1] for r in runs)
        # CPU seconds per simulated second = CPU ms per 1 ms step.
        added = "" if previous is None else f"{(cpu - previous) * 1e3:13.1f}"
        previous = cpu
        print(f"{name:32s} {wall:15.3f} {1.0 / wall:17.2f} {1.0 / cpu:8.2f}"
              f" {added:>13s}")


if __name__ == "__main__":
    main()
