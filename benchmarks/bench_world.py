"""Real-time factor of the world with the arms held (headless).

    python benchmarks/bench_world.py [--duration 3] [--repeats 1]

Prints a table: SAP at 1 ms with point contact and with hydroelastic
contact (`hydroelastic_with_fallback`: the compliant pads/box/table surfaces
are hydroelastic, arm links fall back to point contact), for
  * `resting`: the box resting on the table, no person (contact throughout);
  * `carried`: the person carrying the box in (scenarios/world.yaml), with
    the mocap running.
  * `plant_only`: the resting box with no Python system at all: the arms
    held by Drake's C++ `InverseDynamicsController` (same M(q)-scaled PD
    plus gravity), no person, no mocap, so the row measures MultibodyPlant
    and SceneGraph alone.
The arms hold their posture with `GravityHold` in the other cases.  These
rows are the physical limit every later controller is measured against.  Wall-clock
numbers depend on the machine (2 shared cores here); `RTF cpu` divides by
the process's CPU time instead, which is steadier on a loaded machine.
Nothing asserts them.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator

from drake_handover.scenario import load_scenario
from drake_handover.chains.station import add_world
from drake_handover.jobs.world import build_world_job

REPO = Path(__file__).resolve().parents[1]

RESTING = "operator: {enabled: false}\nworld: {box_xyz: [0.6, 0.0, 0.551]}\n"
CASES = {"resting": RESTING, "carried": "", "plant_only": RESTING}


def _plant_only_diagram(scenario):
    from pydrake.systems.controllers import InverseDynamicsController
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource
    builder = DiagramBuilder()
    world = add_world(builder, scenario, add_operator=False,
                        add_mocap=False)
    n = 14
    kp = np.full(n, scenario.world.hold_stiffness)
    kd = np.full(n, scenario.world.hold_damping)
    idc = builder.AddSystem(InverseDynamicsController(
        world.arms.plant, kp, np.zeros(n), kd, False))
    desired = builder.AddSystem(ConstantVectorSource(
        np.concatenate([world.arms.q0, np.zeros(n)])))
    builder.Connect(world.robot_state, idc.get_input_port_estimated_state())
    builder.Connect(desired.get_output_port(),
                    idc.get_input_port_desired_state())
    builder.Connect(idc.get_output_port_control(), world.robot_actuation)
    return builder.Build(), world


def measure(contact_model: str, case: str, duration: float) -> dict:
    text = (f"plant: {{time_step: 0.001, discrete_contact_approximation: sap, "
            f"contact_model: {contact_model}}}\n" + CASES[case])
    scenario = load_scenario(REPO / "scenarios" / "world.yaml",
                             scenario_text=text)
    t0 = time.perf_counter()
    if case == "plant_only":
        diagram, world = _plant_only_diagram(scenario)
    else:
        diagram, world = build_world_job(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    simulator.Initialize()
    build = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    plant_context = world.plant.GetMyContextFromRoot(context)
    drift = float(np.max(np.abs(world.arm_positions(plant_context)
                                - world.arms.q0)))
    return {"rtf": duration / wall, "rtf_cpu": duration / cpu, "wall": wall,
            "build": build,
            "drift": drift,
            "box_z": float(world.box_pose(plant_context).translation()[2])}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=3.0,
                        help="simulated seconds per run (default 3)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="runs per cell; the best is reported")
    args = parser.parse_args()
    print(f"world, arms held, SAP, time step 1 ms, {args.duration:g} s "
          f"simulated, best of {args.repeats}")
    header = (f"{'contact model':<28}{'case':<12}{'RTF':>7}{'RTF cpu':>9}"
              f"{'wall s':>8}"
              f"{'build s':>9}{'drift rad':>11}{'box z m':>9}")
    print(header)
    print("-" * len(header))
    for model in ("point", "hydroelastic_with_fallback"):
        for case in CASES:
            runs = [measure(model, case, args.duration)
                    for _ in range(args.repeats)]
            r = max(runs, key=lambda r: r["rtf"])
            print(f"{model:<28}{case:<12}{r['rtf']:>7.2f}{r['rtf_cpu']:>9.2f}"
                  f"{r['wall']:>8.2f}"
                  f"{r['build']:>9.2f}{r['drift']:>11.1e}{r['box_z']:>9.3f}")


if __name__ == "__main__":
    main()
