"""Cost of the 1-D example: the Drake diagram per seed vs the vectorised
Monte Carlo (`montecarlo.simulate_1d`) per seed, for one rule.

    python benchmarks/bench_montecarlo_1d.py [--rule posterior_hysteresis]

Prints a table (wall-clock numbers depend on the machine; nothing asserted).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from drake_handover.jobs.paper_1d import simulate_case
from drake_handover.montecarlo import simulate_1d
from drake_handover.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "paper_1d.yaml"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rule", default="posterior_hysteresis")
    parser.add_argument("--drake_seeds", type=int, default=2)
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    rule = next(r for r in scenario.montecarlo_rules if r.name == args.rule)
    sim_s = scenario.duration_s
    rows = []
    start = time.perf_counter()
    for seed in range(args.drake_seeds):
        simulate_case(scenario, rule, scenario.example_1d.noise_std, seed)
    wall = (time.perf_counter() - start) / args.drake_seeds
    rows.append(("Drake diagram", 1, wall, wall))
    for n in (1, 100, 1000):
        start = time.perf_counter()
        simulate_1d(scenario, rule, seeds=range(n))
        wall = time.perf_counter() - start
        rows.append(("vectorised", n, wall, wall / n))
    print(f"rule {rule.name}, {sim_s:g} s simulated per seed, "
          f"{round(sim_s / scenario.example_1d.sample_period_s)} ticks")
    print(f"{'path':<14} {'seeds':>6} {'wall (s)':>10} {'per seed (ms)':>14}"
          f" {'speed-up':>9}")
    base = rows[0][3]
    for name, n, wall, per in rows:
        print(f"{name:<14} {n:>6} {wall:>10.2f} {1000 * per:>14.2f}"
              f" {base / per:>9.0f}x")


if __name__ == "__main__":
    main()
