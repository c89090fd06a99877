"""The take-back Monte Carlo: N seeds of every release rule of
takeback.montecarlo_release_rules (the confidence rule and the baselines),
each a full take-back diagram (jobs/takeback.py); the seed varies the
taking person's path (delay, speed, direction, hesitation) and the mocap.

    drake-handover montecarlo scenarios/takeback.yaml --seeds 50

Writes out_dir/montecarlo.json (per-rule rows and every run) and prints
the table (`format_takeback_table`).  Layer: on top of the jobs (like
montecarlo.py).
"""

from __future__ import annotations

import logging
import math
import sys
import time
from pathlib import Path

import numpy as np

from drake_handover.studies.executors import run_tasks
from drake_handover.studies.montecarlo import fresh_journal, write_study
from drake_handover.results import to_jsonable

#: The per-run metrics kept in montecarlo.json's `runs`.
RUN_KEYS = ("success", "failure_reason", "hand_contacts", "release_delay_s",
            "false_releases", "dropped", "exit_delay_s", "exit_before_open", "tug_peak_force_n",
            "tug_pull_down_s", "hesitating", "release_time_s",
            "person_share_at_release", "wall_time_s")


def _job(args):
    """(scenario YAML, release rule, seed) -> (rule, seed, metrics)."""
    text, rule, seed = args
    logging.getLogger("drake").setLevel(logging.WARNING)
    from drake_handover.jobs import takeback
    from drake_handover.scenario import load_scenario
    scenario = load_scenario(scenario_text=text)
    scenario.takeback.release_rule = rule
    scenario.seed = int(seed)
    metrics, _, _ = takeback.simulate(scenario, meshcat=None)
    m = {k: metrics.get(k) for k in RUN_KEYS}
    m["estimator_rms_N"] = (metrics.get("estimator_error_N") or {}).get("rms")
    m["share_rms"] = (metrics.get("share_error") or {}).get("rms")
    return rule, seed, m


def _finite(runs, key):
    return np.array([r[key] for r in runs if r.get(key) is not None
                     and math.isfinite(r[key])], float)


def summarize(rule: str, runs: list[dict]) -> dict:
    """One rule's row over its seeds."""
    delay, exit_ = _finite(runs, "release_delay_s"), _finite(runs,
                                                             "exit_delay_s")
    tug, pull = _finite(runs, "tug_peak_force_n"), _finite(runs,
                                                           "tug_pull_down_s")
    est = _finite(runs, "estimator_rms_N")
    return {
        "rule": rule, "seeds": len(runs),
        "hesitating_seeds": sum(1 for r in runs if r["hesitating"]),
        "success_rate": float(np.mean([bool(r["success"]) for r in runs])),
        "dropped": sum(1 for r in runs if r["dropped"]),
        "false_releases": sum(int(r["false_releases"] or 0) for r in runs),
        "false_releases_hesitating": sum(int(r["false_releases"] or 0)
                                         for r in runs if r["hesitating"]),
        "no_release": sum(1 for r in runs if r["release_time_s"] is None),
        "median_release_delay_s": (float(np.median(delay)) if delay.size
                                   else None),
        "p95_release_delay_s": (float(np.percentile(delay, 95))
                                if delay.size else None),
        "exits_before_open": sum(1 for r in runs if r["exit_before_open"]),
        "median_exit_delay_s": float(np.median(exit_)) if exit_.size else None,
        "median_tug_peak_force_n": (float(np.median(tug)) if tug.size
                                    else None),
        "max_tug_peak_force_n": float(tug.max()) if tug.size else None,
        "median_tug_pull_down_s": (float(np.median(pull)) if pull.size
                                   else None),
        "median_estimator_rms_N": float(np.median(est)) if est.size else None,
    }


def format_takeback_table(rows: list[dict]) -> str:
    """The take-back Monte-Carlo table (valid Markdown)."""
    def ms(v):
        return "-" if v is None else f"{1000.0 * v:.0f}"

    def num(v, fmt="{:.1f}"):
        return "-" if v is None else fmt.format(v)
    head = ("| release rule | seeds (hesitating) | success | dropped "
            "| false releases (hesitating) | no release "
            "| median / p95 release delay (ms) | exits before open "
            "| median exit delay (ms) | median / max tug peak pad force (N) "
            "| median pull-down (ms) | median estimator RMS (N) |")
    lines = [head, "|" + "---|" * 12]
    for r in rows:
        lines.append(
            f"| {r['rule']} | {r['seeds']} ({r['hesitating_seeds']}) "
            f"| {r['success_rate']:.2f} | {r['dropped']} "
            f"| {r['false_releases']} ({r['false_releases_hesitating']}) "
            f"| {r['no_release']} | {ms(r['median_release_delay_s'])} / "
            f"{ms(r['p95_release_delay_s'])} | {r['exits_before_open']} "
            f"| {ms(r['median_exit_delay_s'])} "
            f"| {num(r['median_tug_peak_force_n'])} / "
            f"{num(r['max_tug_peak_force_n'])} "
            f"| {ms(r['median_tug_pull_down_s'])} "
            f"| {num(r['median_estimator_rms_N'], '{:.2f}')} |")
    return "\n".join(lines)


def montecarlo_takeback(scenario, seeds: int, workers: int, out_dir,
                        progress: bool = True, stream=None,
                        scheduler: str | None = None) -> dict:
    """N seeds (scenario.seed .. + N - 1) of each release rule (module
    doc), on `executors.run_tasks` (K processes, or a Dask `scheduler`);
    each finished run is appended to out_dir/montecarlo.runs.jsonl as it
    arrives.  Returns montecarlo.json's content."""
    from drake_handover.scenario import scenario_to_yaml
    stream = sys.stdout if stream is None else stream
    out_dir = Path(out_dir)
    rules = list(scenario.takeback.montecarlo_release_rules) or [
        scenario.takeback.release_rule]
    text = scenario_to_yaml(scenario)
    jobs = [(text, rule, scenario.seed + i) for rule in rules
            for i in range(seeds)]
    runs = {rule: [] for rule in rules}
    start = time.perf_counter()
    journal = fresh_journal(out_dir)

    def record(i, result):
        rule, seed, m = result
        return to_jsonable({"rule": rule, "seed": seed, **m})

    for k, (_, (rule, seed, m)) in enumerate(run_tasks(
            _job, jobs, workers=workers, scheduler=scheduler,
            journal=journal, record=record), 1):
        runs[rule].append(dict(seed=seed, **m))
        if progress:
            sys.stderr.write(f"montecarlo takeback: {k}/{len(jobs)} runs, "
                             f"{time.perf_counter() - start:.0f} s (last "
                             f"done: rule {rule}, seed {seed})\n")
    for rule in runs:
        runs[rule].sort(key=lambda m: m["seed"])
    rows = [summarize(rule, runs[rule]) for rule in rules]
    wall = time.perf_counter() - start
    result = {"seeds": seeds, "first_seed": scenario.seed,
              "workers": workers, "wall_time_s": wall, "rules": rows,
              "runs": runs}
    write_study(out_dir, result, format_takeback_table(rows), {
        rule: (row["success_rate"], _finite(runs[rule], "release_delay_s"))
        for rule, row in zip(rules, rows)},
        success="success", delay="release delay",
        title=f"take-back, {seeds} seeds",
        done=f"{seeds} seeds x {len(rules)} release rules in {wall:.1f} s "
             f"on {workers} workers", stream=stream)
    return result
