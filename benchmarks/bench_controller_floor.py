"""What the hand-over would cost if its controllers cost nothing (issue 11).

    python benchmarks/bench_controller_floor.py [--seed N] [--repeat N]
        [--scenario scenarios/handover.yaml] [--scenario_text YAML]

Records the joint torques the hand-over's controllers command at every
plant step of one run, then replays them open loop through a Drake C++
`TrajectorySource` (zero-order hold at the plant's steps) into the same
world (plant, person, mocap, pad forward kinematics, contact model): the
same physics, the same contacts, the same person letting go, but no
controller, estimator, selector, ground truth or logger.  The replay is
checked against the recorded run (the box's and the arms' state at the
end).  Prints, per phase of the recorded run (approach, contact, retreat,
by the selector's mode) and over the whole run, the CPU real-time factor
of the hand-over, of the replay and of the world with the arms held
(`kind: world`, as in bench_handover.py), and what the controllers and the
rest of the hand-over's own blocks cost in CPU ms per simulated ms (the
hand-over's CPU minus the replay's).  The replay's factor bounds what any
controller, however fast, could reach on this machine, and the world /
replay ratio bounds issue 11's world / hand-over ratio from below.
Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import copy
import os
import time
from pathlib import Path

import numpy as np

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_handover.chains.station import add_world
from drake_handover.jobs.handover import build_handover_diagram
from drake_handover.jobs.world import build_world_job
from drake_handover.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]
PHASES = ("approach (free space)", "contact", "retreat (free space)",
          "whole run")


def record(scenario):
    """Step the hand-over one plant step at a time.  Returns (times (K,),
    torques (K, 28 -> the world's robot_actuation), mode (K,) 1 in
    contact, final plant state)."""
    diagram, parts = build_handover_diagram(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    simulator.Initialize()
    actuation = diagram.GetSubsystemByName("robot_actuation")
    act_context = actuation.GetMyContextFromRoot(context)
    selector = parts.selector
    sel_context = selector.GetMyContextFromRoot(context)
    supervisor = parts.supervisor
    sup_context = supervisor.GetMyContextFromRoot(context)
    h = scenario.handover
    dt = float(scenario.plant.time_step)
    times, torques, modes = [], [], []
    k = 0
    while True:
        t = k * dt
        if k > 0:
            simulator.AdvanceTo(t)
        # The events at t are still pending: this is the torque the plant's
        # step at t will use.
        times.append(t)
        torques.append(np.array(actuation.get_output_port().Eval(
            act_context)))
        modes.append(1.0 if selector.mode(sel_context) else 0.0)
        t_release = supervisor.release_time(sup_context)
        if (t >= t_release + h.retreat_duration_s + h.end_after_retreat_s
                - 1e-9 or t >= scenario.duration_s - 1e-12):
            break
        k += 1
    plant = parts.world.plant
    x_end = plant.GetPositionsAndVelocities(
        plant.GetMyContextFromRoot(context)).copy()
    return np.array(times), np.array(torques), np.array(modes), x_end


def build_replay(scenario, times, torques):
    """The world with the recorded torques as a zero-order hold."""
    builder = DiagramBuilder()
    world = add_world(builder, scenario)
    # A sample per plant step; the hold keeps the last one to the end.
    u = PiecewisePolynomial.ZeroOrderHold(
        np.append(times, times[-1] + 1.0), np.vstack(
            [torques, torques[-1:]]).T)
    source = builder.AddNamedSystem("recorded_torques", TrajectorySource(u))
    builder.Connect(source.get_output_port(), world.robot_actuation)
    diagram = builder.Build()
    return diagram, world


def timed_phases(diagram, scenario, edges, plant=None):
    """CPU s per phase: simulate to each edge (end of approach, contact,
    retreat).  Returns (list of CPU s, final plant state or None)."""
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    simulator.Initialize()
    cpu = []
    for t in edges:
        c0 = time.process_time()
        simulator.AdvanceTo(t)
        cpu.append(time.process_time() - c0)
    x = (None if plant is None else plant.GetPositionsAndVelocities(
        plant.GetMyContextFromRoot(context)).copy())
    return cpu, x


def timed_handover(scenario, edges):
    diagram, parts = build_handover_diagram(scenario)
    return timed_phases(diagram, scenario, edges)[0]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" /
                                             "handover.yaml"))
    p.add_argument("--scenario_text", default=None)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--repeat", type=int, default=1, metavar="N",
                   help="N rounds of the three runs, alternately (median)")
    args = p.parse_args()
    scenario = load_scenario(args.scenario, scenario_text=args.scenario_text)
    if args.seed is not None:
        scenario.seed = args.seed
    load0 = os.getloadavg()[0]
    times, torques, modes, x_end = record(scenario)
    dt = float(scenario.plant.time_step)
    on = np.flatnonzero(modes > 0.5)
    if on.size == 0:
        raise SystemExit("the recorded hand-over never switched to contact")
    t_end = float(times[-1])
    # The phases' edges: the first tick in contact, the first tick free
    # after the last contact tick, the end.
    edges = [float(times[on[0]]), float(times[on[-1]] + dt), t_end]
    spans = np.diff([0.0] + edges)
    diagram, world = build_replay(scenario, times, torques)
    rows = {"hand-over": [], "replay (controllers free)": [],
            "world, arms held": []}
    held = copy.deepcopy(scenario)
    held.duration_s = t_end
    for _ in range(max(1, args.repeat)):
        rows["hand-over"].append(timed_handover(scenario, edges))
        cpu, x_replay = timed_phases(diagram, scenario, edges, world.plant)
        rows["replay (controllers free)"].append(cpu)
        world_diagram, _ = build_world_job(held)
        rows["world, arms held"].append(
            timed_phases(world_diagram, held, edges)[0])
    err = float(np.max(np.abs(x_replay - x_end)))
    print(f"load average (1 min): {load0:.2f} before, "
          f"{os.getloadavg()[0]:.2f} after, on {os.cpu_count()} cores; "
          f"seed {scenario.seed}, {t_end:g} s simulated")
    print(f"replay vs recorded run: max |x_end difference| = {err:.3g} "
          "(plant positions and velocities at the end)")
    print(f"phases: approach 0-{edges[0]:.3f} s, contact -{edges[1]:.3f} s, "
          f"retreat -{edges[2]:.3f} s")
    median = {k: np.median(np.array(v), axis=0) for k, v in rows.items()}
    print("\nCPU real-time factor (simulated s per CPU s; median of "
          f"{max(1, args.repeat)}):")
    print("| run | " + " | ".join(PHASES) + " |")
    print("|---|" + "---|" * len(PHASES))
    for name, cpu in median.items():
        cells = [s / c for s, c in zip(spans, cpu)] + [t_end / cpu.sum()]
        print(f"| {name} | " + " | ".join(f"{v:.2f}" for v in cells) + " |")
    own = median["hand-over"] - median["replay (controllers free)"]
    cells = [1e3 * c / (1e3 * s) for s, c in zip(spans, own)] + [
        own.sum() / t_end]
    print("| the hand-over's own blocks (controllers, switching, ground "
          "truth, logs), CPU ms per simulated ms | "
          + " | ".join(f"{v:.3f}" for v in cells) + " |")
    ratio = median["replay (controllers free)"].sum() / \
        median["world, arms held"].sum()
    ratio_h = median["hand-over"].sum() / median["world, arms held"].sum()
    print(f"\nworld / hand-over CPU ratio: {ratio_h:.2f}; with controllers "
          f"that cost nothing (world / replay): {ratio:.2f}")


if __name__ == "__main__":
    main()
