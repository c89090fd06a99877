"""The hand-over's speed, headless (issue 6, section 6).

    python benchmarks/bench_handover.py [--scenario scenarios/handover.yaml]
        [--duration S] [--no-profile]

Prints, from one run on the same machine:
  * the full hand-over's real-time factor, headless (no Meshcat), wall and
    CPU time (`RTF cpu` divides by the process's CPU time, steadier on a
    loaded machine);
  * the world with the arms held (`world` job: GravityHold, the same person,
    mocap and contact model, SAP at 1 ms hydroelastic) over the same
    simulated time, and the ratio of the two wall times;
  * the per-block share of the step time, from a cProfile run of the
    hand-over: the Python time of each block's module (own time of its
    functions), and the time inside C++ (the plant's step and SAP,
    SceneGraph, the framework, and also the pydrake calls the Python
    systems make, e.g. mass matrices and Jacobians) as "Drake C++"
    (cProfile slows Python down, so the Python shares are upper bounds).
Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time
from collections import defaultdict
from pathlib import Path

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator

from drake_handover.jobs import handover
from drake_handover.scenario import load_scenario
from drake_handover.jobs.world import build_world_job

REPO = Path(__file__).resolve().parents[1]

# Python modules -> block names of the diagram.
BLOCKS = {
    "projected_inverse_dynamics.py": "contact controller u1 (eqs. 19-27)",
    "grasp.py": "contact controller u1 (eqs. 19-27)",
    "clarabel": "contact controller u1 (eqs. 19-27)",
    "virtual_object.py": "virtual object planner (eqs. 14-16)",
    "ik.py": "centralised IK",
    "impedance.py": "joint impedance (eq. 18)",
    "operator.py": "person",
    "hand_path.py": "person",
    "mocap.py": "mocap",
    "pad_kinematics.py": "pad forward kinematics",
    "confidence_estimator.py": "confidence estimator (eq. 8)",
    "confidence.py": "confidence estimator (eq. 8)",
    "selector.py": "selector (eq. 9)",
    "phase_supervisor.py": "phase supervisor",
    "pad_wrench_sensor.py": "ground truth (contact results)",
}


def _cpu() -> float:
    t = os.times()
    return t.user + t.system


def time_handover(scenario):
    t0, c0 = time.perf_counter(), _cpu()
    metrics, _, _ = handover.simulate(scenario, meshcat=None)
    return time.perf_counter() - t0, _cpu() - c0, metrics


def time_world(scenario):
    diagram, _ = build_world_job(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    simulator.Initialize()
    t0, c0 = time.perf_counter(), _cpu()
    simulator.AdvanceTo(scenario.duration_s)
    return time.perf_counter() - t0, _cpu() - c0


def block_shares(scenario):
    profile = cProfile.Profile()
    profile.enable()
    handover.simulate(scenario, meshcat=None)
    profile.disable()
    stats = pstats.Stats(profile)
    shares = defaultdict(float)
    total = 0.0
    for (filename, _, name), (_, _, tottime, _, _) in stats.stats.items():
        total += tottime
        base = os.path.basename(filename)
        block = BLOCKS.get(base)
        if block is None and "clarabel" in filename.lower():
            block = BLOCKS["clarabel"]
        if block is None and "Solve" in name:
            block = "solvers called from Python (QPs)"
        if block is None and (filename == "~" or "pydrake" in filename):
            block = "Drake C++ (plant step/SAP, SceneGraph, framework, and the pydrake calls made by the Python systems)"
        shares[block or "other Python (numpy, glue)"] += tottime
    return {k: v / total for k, v in shares.items()}, total


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" /
                                             "handover.yaml"))
    p.add_argument("--duration", type=float, default=None)
    p.add_argument("--no-profile", action="store_true")
    args = p.parse_args()
    scenario = load_scenario(args.scenario)
    if args.duration is not None:
        scenario.duration_s = args.duration
    sim = scenario.duration_s
    wall_h, cpu_h, m = time_handover(scenario)
    wall_w, cpu_w = time_world(scenario)
    print(f"load average (1 min) at the end: {os.getloadavg()[0]:.2f} "
          f"on {os.cpu_count()} cores")
    print(f"| run ({sim:g} s simulated) | wall (s) | RTF | RTF cpu |")
    print("|---|---|---|---|")
    print(f"| hand-over, headless | {wall_h:.1f} | {sim / wall_h:.2f} "
          f"| {sim / cpu_h:.2f} |")
    print(f"| world, arms held (GravityHold), same person/mocap/contact "
          f"| {wall_w:.1f} | {sim / wall_w:.2f} | {sim / cpu_w:.2f} |")
    print(f"hand-over / world wall-time ratio: {wall_h / wall_w:.2f} "
          f"(cpu {cpu_h / cpu_w:.2f})")
    print(f"hand-over success={m['success']} transitions="
          f"{m['transition_count']} switch at {m['switch_time_s']}")
    if not args.no_profile:
        shares, total = block_shares(scenario)
        print(f"\nper-block share of the step time (cProfile, "
              f"{total:.1f} s profiled):")
        print("| block | share |")
        print("|---|---|")
        for block, share in sorted(shares.items(), key=lambda kv: -kv[1]):
            print(f"| {block} | {100 * share:.1f} % |")


if __name__ == "__main__":
    main()
