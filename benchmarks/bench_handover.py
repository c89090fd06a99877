"""The hand-over's speed, headless (issue 11).

    python benchmarks/bench_handover.py [--scenario scenarios/handover.yaml]
        [--duration S] [--seed N] [--no-profile] [--scenario_text YAML]
        [--save-profile PATH] [--repeat N]

Prints, from one invocation on the same machine:
  * the load average (1 min) before and after, and the core count;
  * the full hand-over's real-time factor, headless (no Meshcat), on the
    wall clock and on the process CPU clock (`RTF cpu`: simulated s per
    CPU s, steadier on a loaded machine), over its simulation loop
    (Initialize to the end of the run, as `real_time_factor` in
    metrics.json: not the build nor the metrics);
  * the world with the arms held (`world` job: GravityHold, the same person,
    mocap and contact model) over the same simulated time, and the
    hand-over / world ratio of the two times (wall and CPU);
  * the hand-over's CPU real-time factor per phase: the approach, the
    contact phase (the selector in contact) and the retreat; the live view
    holds rate 1 only where this exceeds 1;
  * with --repeat N: N such pairs, run alternately, each on its own line,
    then the median and the best (fastest) of the N, since a shared
    virtual machine's speed drifts by +-20 % from one minute to the next;
  * a per-block cost table in microseconds per simulated millisecond, from
    a cProfile run of the hand-over: each block's Python time plus the
    pydrake calls it makes (a C++ function's time is charged to the block
    whose Python called it, through any numerics in between, in proportion
    to the calls), and the time inside C++ that no Python system asked for
    (the plant's step and SAP, SceneGraph, the framework's event dispatch)
    as "Drake C++".  cProfile slows Python down, so the table's total is
    larger than the un-profiled CPU time printed above it; the shares are
    upper bounds for the Python blocks.  The free-space chain (planner +
    supervisor + IK + impedance) is summed on its own line;
  * "our blocks: X ms per simulated ms": the Python blocks' share of the
    profiled loop times the un-profiled CPU per simulated ms (cProfile
    slows Python more than C++, so this is an upper bound); with --floor
    also the hand-over's CPU minus that of the replay of its torques into
    the same world with controllers that cost nothing
    (bench_controller_floor.py's measure, two more runs).
Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import copy
import cProfile
import os
import pstats
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator

from drake_handover.jobs import handover
from drake_handover.jobs.world import build_world_job
from drake_handover.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]

# The diagram's Python systems (drake_handover/systems/<module>.py) -> block.
BLOCKS = {
    "projected_inverse_dynamics.py": "contact controller u1 (eqs. 19-27)",
    "virtual_object.py": "virtual object planner (eqs. 14-16)",
    "phase_supervisor.py": "phase supervisor",
    "ik.py": "centralised IK",
    "impedance.py": "joint impedance (eq. 18)",
    "arm_model.py": "arm model (M, J; shared by u1 and the observer)",
    "support_estimator.py": "support estimator (take-back)",
    "carried_load_estimator.py": "carried-load estimator",
    "pad_wrench_observer.py": "grip-load observer",
    "pad_confidence_estimator.py": "confidence estimator (eq. 8)",
    "pad_history.py": "pad history",
    "operator.py": "person",
    "mocap.py": "mocap",
    "pad_kinematics.py": "pad forward kinematics",
    "confidence_estimator.py": "confidence estimator (eq. 8)",
    "selector.py": "selector (eq. 9)",
    "pad_wrench_sensor.py": "ground truth (contact results)",
    "sensor.py": "sensor",
    "gravity_hold.py": "gravity hold",
    "overlays.py": "Meshcat overlays",
    "meshcat_controls.py": "Meshcat controls",
}
FREE_SPACE = ("virtual object planner (eqs. 14-16)", "phase supervisor",
              "centralised IK", "joint impedance (eq. 18)")
CPP = ("Drake C++ (plant step/SAP, SceneGraph, framework; not asked for "
       "by a Python system)")
OUTSIDE = "outside the simulation loop (build, metrics)"


def _cpu() -> float:
    return time.process_time()


#: The hand-over's phases by the selector's mode at the end of each
#: simulation chunk (runner.CHUNK_S): before the first contact, in contact,
#: after it.
PHASES = ("approach (free space)", "contact", "retreat (free space)")


def time_handover(scenario):
    """(wall s, CPU s) of the run's simulation loop, its metrics, and per
    phase (PHASES) [simulated s, CPU s]."""
    phases = {name: [0.0, 0.0] for name in PHASES}
    last = [0.0, None, 0]            # chunk end time, its CPU time, phase

    def chunk(t, extra):
        # Called after each simulated chunk with the mode text
        # ("mode=contact" / "mode=free"); the chunk is charged to the phase
        # the mode shows at its end.
        now = _cpu()
        contact = "mode=contact" in extra
        phase = 1 if contact else (2 if last[2] >= 1 else 0)
        if last[1] is not None:
            phases[PHASES[phase]][0] += t - last[0]
            phases[PHASES[phase]][1] += now - last[1]
        last[:] = [t, now, phase]

    metrics, _, parts = handover.simulate(scenario, meshcat=None,
                                          progress=chunk)
    record = parts.record
    return record.wall_s, record.cpu_s, metrics, phases


def time_world(scenario):
    diagram, _ = build_world_job(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.seed))
    simulator.Initialize()
    t0, c0 = time.perf_counter(), _cpu()
    simulator.AdvanceTo(scenario.duration_s)
    return time.perf_counter() - t0, _cpu() - c0


def _owner_of_file(filename: str):
    """The block of a function defined in `filename`, or None."""
    parts = Path(filename).parts
    if len(parts) >= 2 and parts[-2] == "systems" and \
            "drake_handover" in parts:
        return BLOCKS.get(parts[-1], f"other system ({parts[-1]})")
    if "drake_handover" in parts and (
            parts[-2] in ("jobs", "chains", "scene") or parts[-1] in (
                "runner.py", "results.py")):
        return OUTSIDE
    return None


def attribute(stats: pstats.Stats) -> dict:
    """block -> seconds: each function's own time charged to the block of
    its callers (recursively, in proportion to the own time per caller)."""
    table = stats.stats
    memo: dict = {}

    def fractions(func, stack=frozenset()):
        if func in memo:
            return memo[func]
        owner = _owner_of_file(func[0])
        if owner is not None:
            out = {owner: 1.0}
        elif func[2] == "<built-in method pydrake.systems.analysis." \
                "AdvanceTo>" or func in stack:
            out = {CPP: 1.0}
        else:
            callers = table[func][4] if func in table else {}
            weights = {c: e[2] + 1e-12 * e[3] for c, e in callers.items()}
            total = sum(weights.values())
            if not callers or total <= 0.0:
                out = {CPP: 1.0}
            else:
                out = defaultdict(float)
                for c, w in weights.items():
                    for block, f in fractions(c, stack | {func}).items():
                        out[block] += f * w / total
                out = dict(out)
        memo[func] = out
        return out

    seconds = defaultdict(float)
    for func, (_, _, tottime, _, _) in table.items():
        for block, f in fractions(func).items():
            seconds[block] += f * tottime
    return dict(seconds)


def block_costs(scenario, save=None):
    profile = cProfile.Profile(time.process_time)
    profile.enable()
    handover.simulate(scenario, meshcat=None)
    profile.disable()
    if save:
        profile.dump_stats(save)
    return attribute(pstats.Stats(profile))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenario", default=str(REPO / "scenarios" /
                                             "handover.yaml"))
    p.add_argument("--scenario_text", default=None,
                   help="YAML overriding the scenario's fields")
    p.add_argument("--duration", type=float, default=None)
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--no-profile", action="store_true")
    p.add_argument("--repeat", type=int, default=1, metavar="N",
                   help="N hand-over/world pairs, alternately (median, best)")
    p.add_argument("--floor", action="store_true",
                   help="also measure our blocks as the hand-over's CPU "
                        "minus the replay's (bench_controller_floor.py)")
    p.add_argument("--save-profile", default=None, metavar="PATH",
                   help="also write the cProfile stats (pstats) to PATH")
    args = p.parse_args()
    scenario = load_scenario(args.scenario, scenario_text=args.scenario_text)
    if args.duration is not None:
        scenario.duration_s = args.duration
    if args.seed is not None:
        scenario.seed = args.seed
    load0 = os.getloadavg()[0]
    pairs, phase_runs = [], []
    for _ in range(max(1, args.repeat)):
        wall_h, cpu_h, m, phases = time_handover(scenario)
        phase_runs.append(phases)
        # The hand-over ends when its retreat is done (duration_s is its
        # time limit): the world runs for the simulated time it took.
        sim = float(m["sim_time_s"])
        world = copy.deepcopy(scenario)
        world.duration_s = sim
        pairs.append((sim, wall_h, cpu_h, *time_world(world)))
    print(f"load average (1 min): {load0:.2f} before, "
          f"{os.getloadavg()[0]:.2f} after, on {os.cpu_count()} cores")
    print(f"| run ({sim:g} s simulated) | wall (s) | CPU (s) | RTF | RTF cpu |")
    print("|---|---|---|---|---|")
    for sim, wall_h, cpu_h, wall_w, cpu_w in pairs:
        print(f"| hand-over, headless | {wall_h:.1f} | {cpu_h:.1f} "
              f"| {sim / wall_h:.2f} | {sim / cpu_h:.2f} |")
        print(f"| world, arms held (GravityHold), same person/mocap/contact "
              f"| {wall_w:.1f} | {cpu_w:.1f} | {sim / wall_w:.2f} "
              f"| {sim / cpu_w:.2f} |")
        print(f"hand-over / world ratio: {wall_h / wall_w:.2f} wall, "
              f"{cpu_h / cpu_w:.2f} CPU")
    if len(pairs) > 1:
        a = np.array(pairs)
        rtf_h, rtf_w = a[:, 0] / a[:, 2], a[:, 0] / a[:, 4]
        ratio = a[:, 2] / a[:, 4]
        print(f"over {len(pairs)} pairs, RTF cpu: hand-over median "
              f"{np.median(rtf_h):.2f} best {rtf_h.max():.2f}; world median "
              f"{np.median(rtf_w):.2f} best {rtf_w.max():.2f}; ratio median "
              f"{np.median(ratio):.2f} (range {ratio.min():.2f}-"
              f"{ratio.max():.2f})")
    print("\nthe hand-over by phase (the selector's mode at each 0.1 s "
          "chunk's end), RTF cpu per run:")
    print("| phase | simulated (s) | RTF cpu | median |")
    print("|---|---|---|---|")
    for name in PHASES:
        rtfs = [r[name][0] / r[name][1] for r in phase_runs
                if r[name][1] > 0.0]
        if rtfs:
            print(f"| {name} | {phase_runs[-1][name][0]:.1f} | "
                  + " ".join(f"{v:.2f}" for v in rtfs)
                  + f" | {np.median(rtfs):.2f} |")
    print(f"hand-over success={m['success']} transitions="
          f"{m['transition_count']} switch at {m['switch_time_s']} "
          f"slip={m['slip_m']} place_error={m['place_error_m']}")
    if args.no_profile:
        return
    seconds = block_costs(scenario, args.save_profile)
    per_ms = 1e6 / (sim * 1e3)         # s of the whole run -> us per sim ms
    loop = {k: v for k, v in seconds.items() if k != OUTSIDE}
    total = sum(loop.values())
    print(f"\nper-block cost, cProfile (the profiled loop: "
          f"{total * per_ms:.0f} us per simulated ms; un-profiled CPU "
          f"above: {np.median([p[2] for p in pairs]) * per_ms:.0f}):")
    print("| block | us per simulated ms | share |")
    print("|---|---|---|")
    for block, s in sorted(loop.items(), key=lambda kv: -kv[1]):
        print(f"| {block} | {s * per_ms:.1f} | {100 * s / total:.1f} % |")
    free = sum(loop.get(b, 0.0) for b in FREE_SPACE)
    print(f"| free-space chain (planner + supervisor + IK + impedance) "
          f"| {free * per_ms:.1f} | {100 * free / total:.1f} % |")
    print(f"(outside the loop: {seconds.get(OUTSIDE, 0.0):.2f} s)")
    ours = sum(v for k, v in loop.items() if k != CPP)
    unprofiled = np.median([p[2] for p in pairs]) / sim    # CPU s per sim s
    print(f"our blocks: {unprofiled * ours / total:.3f} ms per simulated ms "
          f"(the profile's Python share {100 * ours / total:.0f} % of the "
          f"un-profiled {unprofiled:.3f} CPU ms per simulated ms; an upper "
          "bound)")
    if args.floor:
        print(f"our blocks: {floor(scenario):.3f} ms per simulated ms "
              "(the hand-over's CPU minus the replay's, "
              "bench_controller_floor.py)")


def floor(scenario) -> float:
    """Our blocks' CPU ms per simulated ms: the hand-over minus the replay
    of its recorded torques with controllers that cost nothing."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_controller_floor as fl
    times, torques, _, _ = fl.record(scenario)
    t_end = float(times[-1])
    diagram, _ = fl.build_replay(scenario, times, torques)
    replay = sum(fl.timed_phases(diagram, scenario, [t_end])[0])
    hand = sum(fl.timed_handover(scenario, [t_end]))
    return (hand - replay) / t_end


if __name__ == "__main__":
    main()
