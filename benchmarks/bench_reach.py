"""The reach job (scenarios/reach.yaml, full: hesitations included) over
several seeds: one row per seed of the issue's metrics.

    /work/venv/bin/python benchmarks/bench_reach.py [--seeds 0-9] [--jobs 1]
        [--scenario_text "planner: {gamma: exp, gamma_gain: 12.0}"]

Columns: first = both pads' first entry within 1 cm of standoff; arrive =
both pads within 1 cm and never more than 2 cm off again (reach.py's
arrival); stop = when the person's box stops; margin = stop - arrive (> 0:
arrived while the box still moves); gap = the two arms' arrival gap;
overshoot = worst pad error from the first entry to the box's stop; after =
worst error after arrival; track = worst error once the box has stopped
(it still sways); arm-arm = smallest arm-arm distance; jl = worst joint
limit violation; sat = control steps with a saturated torque.  The issue's
thresholds: margin > 0, gap < 0.2 s, arm-arm >= ik.safety_distance, jl = 0.
Prints; never asserts.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def _seeds(text: str):
    out = []
    for part in text.split(","):
        if "-" in part:
            lo, hi = part.split("-")
            out += range(int(lo), int(hi) + 1)
        else:
            out.append(int(part))
    return out


def one(seed: int, scenario_text):
    from drake_handover.jobs.reach import run
    from drake_handover.results import RunOptions
    from drake_handover.scenario import load_scenario
    scenario = load_scenario(REPO / "scenarios" / "reach.yaml",
                             scenario_text=scenario_text, seed=seed)
    with tempfile.TemporaryDirectory() as out:
        m = run(scenario, RunOptions(out_dir=out, progress=False))
    return seed, m, scenario.ik.safety_distance


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", default="0-9")
    p.add_argument("--jobs", type=int, default=1,
                   help="worker processes (the machine is shared)")
    p.add_argument("--scenario_text", default=None,
                   help="YAML overrides on top of reach.yaml")
    args = p.parse_args(argv)
    seeds = _seeds(args.seeds)
    head = (f"{'seed':>4s} {'first':>6s} {'arrive':>6s} {'stop':>6s} "
            f"{'margin':>7s} {'gap':>5s} {'overshoot':>9s} {'after':>6s} "
            f"{'track':>6s} {'arm-arm':>7s} {'jl':>5s} {'sat':>4s} "
            f"{'rtf':>5s}  ok")
    print(head)
    print(f"{'':4s} {'s':>6s} {'s':>6s} {'s':>6s} {'s':>7s} {'s':>5s} "
          f"{'mm':>9s} {'mm':>6s} {'mm':>6s} {'m':>7s} {'rad':>5s}")
    print("-" * len(head))
    fails = 0
    with ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(one, s, args.scenario_text) for s in seeds]
        for f in futures:
            seed, m, safety = f.result()
            arrive = max(m["arrival_time_left_s"], m["arrival_time_right_s"])
            first = max(m["first_entry_left_s"], m["first_entry_right_s"])
            stop = m["box_stop_time_s"]
            ok = (m["arrived_before_box_stopped"]
                  and m["arrival_time_gap_s"] < 0.2
                  and m["min_arm_arm_distance_m"] >= safety
                  and m["max_joint_limit_violation_rad"] == 0.0)
            fails += not ok
            print(f"{seed:4d} {first:6.2f} {arrive:6.2f} {stop:6.2f} "
                  f"{stop - arrive:+7.2f} {m['arrival_time_gap_s']:5.2f} "
                  f"{1e3 * m['max_overshoot_m']:9.1f} "
                  f"{1e3 * m['max_error_after_arrival_m']:6.1f} "
                  f"{1e3 * m['max_tracking_error_m']:6.1f} "
                  f"{m['min_arm_arm_distance_m']:7.3f} "
                  f"{m['max_joint_limit_violation_rad']:5.2g} "
                  f"{m['saturated_steps']:4d} "
                  f"{m['real_time_factor']:5.2f}  {'yes' if ok else 'NO'}",
                  flush=True)
    print(f"{len(seeds) - fails}/{len(seeds)} seeds meet the issue's "
          "thresholds")
    return 0


if __name__ == "__main__":
    sys.exit(main())
