"""Monte Carlo of the hand-over: full Drake diagrams, one per run
(`montecarlo_handover`), every rule on the same seeds; the per-rule
summary, the failures by reason and the table.

Layer: above the jobs (runs jobs.handover through executors.run_tasks).
"""

from __future__ import annotations

import logging
import math
import sys
import time
from pathlib import Path

import numpy as np

from drake_handover.results import to_jsonable
from drake_handover.scene.outcome import failure_kind
from drake_handover.studies.executors import run_tasks
from drake_handover.studies.montecarlo import (_rules_for, fresh_journal,
                                               write_study)


#: The per-run metrics kept in montecarlo.json's `runs`.
HANDOVER_RUN_KEYS = ("success", "transition_count", "exit_count",
                     "false_entries", "false_exits", "false_transitions",
                     "detection_delay_s", "slip_m", "place_error_m",
                     "dropped", "qp_failures", "switch_time_s",
                     "true_touch_time_s", "real_time_factor", "wall_time_s",
                     "failure_reason", "hand_contacts",
                     "min_hand_clearance_m")


def _handover_job(args):
    """One hand-over run in a worker: (scenario YAML, rule index, seed) ->
    (rule index, seed, metrics).  Each worker builds its own diagram."""
    text, rule_index, seed = args
    # Drake's INFO lines (one per diagram) would break the progress bar.
    logging.getLogger("drake").setLevel(logging.WARNING)
    from drake_handover.jobs import handover
    from drake_handover.scenario import load_scenario
    scenario = load_scenario(scenario_text=text)
    scenario.rule = _rules_for(scenario)[rule_index]
    scenario.seed = int(seed)
    metrics, _, _ = handover.simulate(scenario, meshcat=None)
    return rule_index, seed, {k: metrics.get(k) for k in HANDOVER_RUN_KEYS}


def _finite_values(runs: list, key: str) -> np.ndarray:
    """The finite values of `key` over `runs` (None and NaN left out)."""
    return np.array([r[key] for r in runs if r.get(key) is not None
                     and math.isfinite(r[key])], float)


def summarize_handover(name: str, runs: list[dict]) -> dict:
    """The per-rule statistics of the hand-over over the seeds."""
    def finite(key):
        return _finite_values(runs, key)
    tc = finite("transition_count")
    delay = finite("detection_delay_s")
    slip = finite("slip_m")
    return {
        "rule": name,
        "seeds": len(runs),
        "success_rate": float(np.mean([bool(r["success"]) for r in runs])),
        "mean_transitions": float(tc.mean()) if tc.size else None,
        "max_transitions": int(tc.max()) if tc.size else None,
        "runs_with_false_transition": int(sum(
            1 for r in runs if (r["false_transitions"] or 0) > 0)),
        "runs_without_switch": int(sum(
            1 for r in runs if not r["transition_count"])),
        "median_delay_s": float(np.median(delay)) if delay.size else None,
        "p95_delay_s": (float(np.percentile(delay, 95)) if delay.size
                        else None),
        "median_slip_m": float(np.median(slip)) if slip.size else None,
        "dropped": int(sum(1 for r in runs if r["dropped"])),
        "mean_exits": (float(np.mean([r.get("exit_count") or 0
                                      for r in runs])) if runs else None),
        "runs_with_false_entry": int(sum(
            1 for r in runs if (r.get("false_entries") or 0) > 0)),
        "runs_with_false_exit": int(sum(
            1 for r in runs if (r.get("false_exits") or 0) > 0)),
        "failures": failure_counts(runs),
    }


def failure_counts(runs: list[dict]) -> dict:
    """{failure kind: runs} of the failed runs (outcome.failure_kind)."""
    counts: dict = {}
    for r in runs:
        if not r.get("success"):
            kind = failure_kind(r.get("failure_reason") or "failed")
            counts[kind] = counts.get(kind, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: -kv[1]))


def format_failures(counts: dict) -> str:
    """"3 dropped; 1 the person never let go" ("-" for none)."""
    return "; ".join(f"{n} {kind}" for kind, n in counts.items()) or "-"


def format_handover_table(rows: list[dict]) -> str:
    """The hand-over Monte-Carlo table (fixed width, valid Markdown)."""
    head = ("| rule | seeds | success | mean transitions | max transitions "
            "| runs with a false transition | no switch | median delay (ms) "
            "| p95 delay (ms) | median slip (mm) | mean exits "
            "| runs with a false entry | runs with a false exit "
            "| dropped |")
    lines = [head, "|" + "---|" * 14]

    def ms(v, scale=1000.0):
        return "-" if v is None else f"{scale * v:.1f}"
    for r in rows:
        mean_t = "-" if r["mean_transitions"] is None else \
            f"{r['mean_transitions']:.2f}"
        mean_e = "-" if r.get("mean_exits") is None else \
            f"{r['mean_exits']:.2f}"
        lines.append(
            f"| {r['rule']} | {r['seeds']} | {r['success_rate']:.2f} "
            f"| {mean_t} | {r['max_transitions']} "
            f"| {r['runs_with_false_transition']} "
            f"| {r['runs_without_switch']} | {ms(r['median_delay_s'])} "
            f"| {ms(r['p95_delay_s'])} | {ms(r['median_slip_m'])} "
            f"| {mean_e} "
            f"| {r.get('runs_with_false_entry', '-')} "
            f"| {r.get('runs_with_false_exit', '-')} "
            f"| {r['dropped']} |")
    return "\n".join(lines)


def _progress_bar(done: int, total: int, start: float, width: int = 30,
                  last: str = "") -> str:
    elapsed = time.perf_counter() - start
    frac = done / total if total else 1.0
    eta = elapsed / done * (total - done) if done else float("nan")
    bar = "#" * int(round(width * frac)) + "." * (width - int(round(
        width * frac)))
    eta_s = "?" if not math.isfinite(eta) else f"{eta:.0f} s"
    return (f"montecarlo [{bar}] {done}/{total} runs, {elapsed:.0f} s, "
            f"ETA {eta_s}" + (f" (last done: {last})" if last else ""))


def montecarlo_handover(scenario, seeds: int, workers: int, out_dir,
                        progress: bool = True, stream=None,
                        scheduler: str | None = None) -> dict:
    """N seeds (scenario.seed .. + N - 1) of every rule of
    scenario.montecarlo_rules (or just `rule`), each a full hand-over
    diagram; the seed varies the person's path, the mocap noise, occlusion
    and outliers, and every rule sees the same seeds.  The runs go through
    `executors.run_tasks`: K worker processes or a Dask `scheduler` (the
    scenario travels as YAML, a diagram does not pickle).  Each finished
    run is appended to out_dir/montecarlo.runs.jsonl as it arrives; writes
    out_dir/montecarlo.json (per-rule rows and every run) and prints the
    table.  Returns the JSON's content."""
    from drake_handover.scenario import scenario_to_yaml
    stream = sys.stdout if stream is None else stream
    out_dir = Path(out_dir)
    rules = _rules_for(scenario)
    text = scenario_to_yaml(scenario)
    jobs = [(text, r, scenario.seed + i) for i in range(seeds)
            for r in range(len(rules))]
    runs: dict[int, list] = {r: [] for r in range(len(rules))}
    start = time.perf_counter()
    tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
    last = [-math.inf]

    def report(done, what=""):
        if not progress:
            return
        now = time.perf_counter()
        if not tty and done not in (0, len(jobs)) and now - last[0] < 5.0:
            return
        last[0] = now
        sys.stderr.write(("\r" if tty else "")
                         + _progress_bar(done, len(jobs), start, last=what)
                         + ("   " if tty else "\n"))
        sys.stderr.flush()

    def record(i, result):
        # What is done so far (a long run stopped early keeps its seeds).
        r, seed, m = result
        return to_jsonable({"rule": rules[r].name, "seed": seed, **m})

    report(0)
    journal = fresh_journal(out_dir)
    for done, (_, (r, seed, m)) in enumerate(run_tasks(
            _handover_job, jobs, workers=workers, scheduler=scheduler,
            journal=journal, record=record), 1):
        runs[r].append(dict(seed=seed, **m))
        report(done, f"rule {rules[r].name}, seed {seed}")
    if progress and tty:
        sys.stderr.write("\n")
    wall = time.perf_counter() - start
    for r in runs:
        runs[r].sort(key=lambda m: m["seed"])
    rows = [summarize_handover(rule.name, runs[r])
            for r, rule in enumerate(rules)]
    result = {"seeds": seeds, "first_seed": scenario.seed,
              "workers": workers, "wall_time_s": wall, "rules": rows,
              "runs": {rule.name: runs[r] for r, rule in enumerate(rules)}}
    write_study(out_dir, result, format_handover_table(rows), {
        rule.name: (row["success_rate"], _finite_values(
            runs[r], "detection_delay_s"))
        for r, (rule, row) in enumerate(zip(rules, rows))},
        success="success", delay="detection delay",
        title=f"hand-over, {seeds} seeds",
        done=f"{seeds} seeds x {len(rules)} rules in {wall:.1f} s on "
             f"{workers} workers", stream=stream)
    return result
