"""Cost of the 1-D example: the Drake diagram per seed vs the vectorised
Monte Carlo (`montecarlo.simulate_1d`) per seed, for one rule; then the
whole `montecarlo_1d` (every rule of paper_1d.yaml) on K workers.

    python benchmarks/bench_montecarlo_1d.py [--rule posterior_hysteresis]
        [--seeds 10000] [--workers 2]

Prints tables with the load average (wall-clock numbers depend on the
machine and on what else runs; nothing asserted).
"""

from __future__ import annotations

import argparse
import io
import os
import tempfile
import time
from pathlib import Path

from drake_handover.jobs.paper_1d import simulate_case
from drake_handover.studies.montecarlo import montecarlo_1d, simulate_1d
from drake_handover.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "paper_1d.yaml"


def _load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def per_seed(scenario, rule, drake_seeds: int) -> None:
    sim_s = scenario.duration_s
    rows = []
    start = time.perf_counter()
    for seed in range(drake_seeds):
        simulate_case(scenario, rule, scenario.example_1d.noise_std, seed)
    wall = (time.perf_counter() - start) / drake_seeds
    rows.append(("Drake diagram", 1, wall, wall))
    for n in (1, 100, 1000, 2000):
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


def whole(scenario, seeds: int, workers: int) -> None:
    n_rules = len(scenario.montecarlo_rules)
    load_before = _load()
    with tempfile.TemporaryDirectory() as out:
        result = montecarlo_1d(scenario, seeds, workers, Path(out),
                               progress=False, stream=io.StringIO())
    print(f"\nmontecarlo_1d: {seeds} seeds x {n_rules} rules, "
          f"{workers} worker(s)")
    print(f"{'wall (s)':>9} {'per seed-rule (ms)':>19}  load before -> after")
    print(f"{result['wall_time_s']:>9.1f} "
          f"{1000 * result['wall_time_s'] / (seeds * n_rules):>19.3f}"
          f"  {load_before} -> {_load()}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rule", default="posterior_hysteresis")
    parser.add_argument("--drake_seeds", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=10000)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    scenario = load_scenario(SCENARIO)
    rule = next(r for r in scenario.montecarlo_rules if r.name == args.rule)
    per_seed(scenario, rule, args.drake_seeds)
    whole(scenario, args.seeds, args.workers)


if __name__ == "__main__":
    main()
