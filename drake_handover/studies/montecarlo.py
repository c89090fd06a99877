"""Monte Carlo over seeds.

The 1-D example (`montecarlo_1d`): every seed of every rule of
``scenario.montecarlo_rules`` simulated at once, vectorised over seeds.  The
equations are those of the Drake diagram (`example_1d`), the confidence
window is the same `windows.WindowBank` the `ConfidenceEstimator` uses,
and the sensor -> estimator -> selector pipeline has the same 2-sample
latency (see `systems/selector.py`).  The linear closed loop is integrated
exactly between ticks (a 3x3 matrix exponential per mode).  Noise: seed s
draws its measurement noise from ``numpy.random.default_rng(s)``; every rule
sees the same noise for the same seed (common random numbers).  Wrong
samples (``example_1d.outlier_probability`` p, ``outlier_magnitude`` M):
seed s also draws, from ``default_rng([s, 1])`` (the Gaussian stream is
unchanged), per tick u ~ U(0, 1) and a sign; the sample of x is moved by
+-M where u < p.  Agreement
with the Drake diagram is tested seed for seed by replaying the Drake run's
noise through `simulate_1d(noise=...)`.

Layer: above the diagrams (imports example_1d for its constants).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.linalg import expm

from drake_handover.studies.executors import run_tasks
from drake_handover.confidence.windows import make_bank
from drake_handover.jobs.paper_1d import (A_SYSTEM, U_CONTACT, U_FREE,
                                       confidence_params)
from drake_handover.results import to_jsonable, write_json
from drake_handover.confidence.rules import CONTACT, RuleParams, initial_state, step

#: The keys of each entry of montecarlo.json's `rules`, in table order.
TABLE_KEYS = ("rule", "seeds", "median_switches", "max_switches",
              "frac_one_switch", "frac_false_contact", "frac_no_switch",
              "median_delay_s", "p95_delay_s", "entries_inside")


def _transition_matrices(agent_velocity: float, period: float):
    """Exact one-period maps of z = [x, x^e, 1] under u2 (free) and u1."""
    out = []
    for gain, const in (U_FREE, U_CONTACT):
        a = np.array([[A_SYSTEM + gain[0], gain[1], const],
                      [0.0, 0.0, agent_velocity],
                      [0.0, 0.0, 0.0]])
        out.append(expm(a * period))
    return out


@dataclass
class Sim1dResult:
    """Per-seed outcome of `simulate_1d` for one rule."""
    # Transitions per seed.
    switch_count: np.ndarray
    # Entries into contact while the true distance was > delta, per seed.
    false_contacts: np.ndarray
    # First entry into contact (s), NaN if none.
    first_contact_time_s: np.ndarray
    # First tick with true distance <= delta (s), NaN if none.
    true_contact_time_s: np.ndarray
    # Per seed, the list of (time_s, from, to, decision value); only when
    # keep_transitions.
    transitions: list = field(default_factory=list)
    # (n, N) mode applied over [t_k, t_{k+1}) and (n, N+1) true x; only when
    # keep_traces.
    mode: np.ndarray | None = None
    x: np.ndarray | None = None

    @property
    def detection_delay_s(self) -> np.ndarray:
        return self.first_contact_time_s - self.true_contact_time_s


def simulate_1d(scenario, rule, seeds=None, noise=None, noise_std=None,
                keep_transitions: bool = False,
                keep_traces: bool = False) -> Sim1dResult:
    """Simulate the 1-D closed loop under `rule` for many seeds at once.

    noise: optional (n, N, 2) measurement noise in metres on [x, x^e] for
    the samples at t_k = k * period, k < N (e.g. replayed from a Drake run);
    default: seed s draws ``default_rng(s).standard_normal((N, 2)) *
    noise_std``, plus the wrong samples of the module doc.  noise_std
    defaults to scenario.example_1d.noise_std.
    """
    ex = scenario.example_1d
    period = ex.sample_period_s
    delta = scenario.confidence.delta
    n_ticks = int(round(scenario.duration_s / period))
    if noise_std is None:
        noise_std = ex.noise_std
    # Tick-major draws (N, 2, n): each tick reads two contiguous rows.
    if noise is None:
        seeds = list(seeds)
        draws = np.empty((n_ticks, 2, len(seeds)))
        for i, s in enumerate(seeds):
            draws[:, :, i] = np.random.default_rng(s).standard_normal(
                (n_ticks, 2))
        draws *= noise_std
        if ex.outlier_probability > 0:
            draws[:, 0, :] += _outliers(seeds, n_ticks,
                                        ex.outlier_probability,
                                        ex.outlier_magnitude)
    else:
        noise = np.asarray(noise, dtype=float)
        if noise.ndim != 3 or noise.shape[1] < n_ticks or \
                noise.shape[2] != 2:
            raise ValueError(f"noise has shape {noise.shape}; allowed: "
                             f"(n, >= {n_ticks}, 2)")
        draws = np.ascontiguousarray(noise[:, :n_ticks].transpose(1, 2, 0))
    n = draws.shape[2]
    phi = _transition_matrices(ex.agent_velocity, period)
    params = RuleParams.from_rule(rule, delta)
    use_probability = params.decision == "probability"
    # The distance rules read only measured_distance: P is not computed.
    cparams = confidence_params(scenario, rule, noise_std)
    bank = make_bank(cparams, n, with_probability=use_probability)
    timed = cparams.model == "trend"
    state = initial_state(params, n)

    x = np.full(n, float(ex.x0))
    xe = float(ex.xe0)
    false_contacts = np.zeros(n, dtype=np.int64)
    first_contact = np.full(n, np.nan)
    t_star = np.full(n, np.nan)
    transitions = [[] for _ in range(n)] if keep_transitions else []
    modes = np.zeros((n, n_ticks), dtype=np.int8) if keep_traces else None
    xs = np.zeros((n, n_ticks + 1)) if keep_traces else None
    # The shift register of the pipeline: the sample taken one tick ago
    # (it enters the window at this tick).
    pending = None
    for k in range(n_ticks):
        t = k * period
        distance = np.abs(x - xe)
        t_star = np.where(np.isnan(t_star) & (distance <= delta), t, t_star)
        if keep_traces:
            xs[:, k] = x
        # 1. The selector decides from the estimator's pre-tick outputs
        #    (the window holding samples up to k-2).
        value = bank.probability if use_probability else \
            bank.measured_distance
        before = state.mode
        state, switched = step(params, state, t, value)
        idx = np.nonzero(switched)[0]
        if idx.size:
            entered = idx[state.mode[idx] == CONTACT]
            false_contacts[entered] += distance[entered] > delta
            new_first = entered[np.isnan(first_contact[entered])]
            first_contact[new_first] = t
            if keep_transitions:
                for i in idx:
                    transitions[i].append((t, int(before[i]),
                                           int(state.mode[i]),
                                           float(value[i])))
        # 2. The estimator pushes the sample taken at tick k-1.
        if pending is not None:
            if timed:
                bank.update(t, pending.reshape(n, 1))
            else:
                bank.update(pending.reshape(n, 1))
        # 3. The sensor samples the true states at t_k.
        sample_x = x + draws[k, 0]
        sample_xe = xe + draws[k, 1]
        pending = sample_x - sample_xe
        # 4. Integrate [t_k, t_{k+1}) with the mode just decided.
        m = state.mode
        if keep_traces:
            modes[:, k] = m
        x = np.where(m == CONTACT,
                     phi[1][0, 0] * x + phi[1][0, 1] * xe + phi[1][0, 2],
                     phi[0][0, 0] * x + phi[0][0, 1] * xe + phi[0][0, 2])
        xe = phi[0][1, 1] * xe + phi[0][1, 2]
    if keep_traces:
        xs[:, n_ticks] = x
    return Sim1dResult(switch_count=state.count.copy(),
                       false_contacts=false_contacts,
                       first_contact_time_s=first_contact,
                       true_contact_time_s=t_star,
                       transitions=transitions, mode=modes, x=xs)


def _outliers(seeds, n_ticks: int, probability: float, magnitude: float
              ) -> np.ndarray:
    """(N, n) wrong-sample errors on x: +-magnitude where U(0,1) < p, from
    each seed's own stream default_rng([s, 1])."""
    out = np.empty((n_ticks, len(seeds)))
    for i, s in enumerate(seeds):
        u = np.random.default_rng([int(s), 1]).random((2, n_ticks))
        out[:, i] = np.where(u[0] < probability,
                             np.where(u[1] < 0.5, -magnitude, magnitude),
                             0.0)
    return out


def summarize(name: str, result: Sim1dResult) -> dict:
    """The per-rule statistics over the seeds."""
    sc = result.switch_count
    # Every run starts in FREE: its entries into contact are ceil(count/2).
    entries = int(np.sum((sc + 1) // 2))
    delay = result.detection_delay_s
    delay = delay[np.isfinite(delay)]
    return {
        "rule": name,
        "seeds": int(sc.size),
        "median_switches": float(np.median(sc)),
        "max_switches": int(sc.max()),
        "frac_one_switch": float(np.mean(sc == 1)),
        "frac_false_contact": float(np.mean(result.false_contacts > 0)),
        "frac_no_switch": float(np.mean(sc == 0)),
        # Rounded far below a tick (times are multiples of the period).
        "median_delay_s": (round(float(np.median(delay)), 9)
                           if delay.size else None),
        "p95_delay_s": (round(float(np.percentile(delay, 95)), 9)
                        if delay.size else None),
        # Calibration: the fraction of all confident entries into contact
        # that were truly within delta.
        "entries_inside": (1.0 - float(np.sum(result.false_contacts))
                           / entries if entries else None),
    }


def format_table(rows: list[dict]) -> str:
    """The Monte-Carlo table as fixed-width text (also valid Markdown)."""
    head = ("| rule | seeds | median switches | max switches | exactly one "
            "| any false contact | no switch | median delay (ms) "
            "| p95 delay (ms) | entries inside delta |")
    lines = [head, "|" + "---|" * 10]

    def ms(v):
        return "-" if v is None else f"{1000 * v:.1f}"

    def inside(v):
        return "-" if v is None else f"{v:.4f}"
    for r in rows:
        lines.append(
            f"| {r['rule']} | {r['seeds']} | {r['median_switches']:g} "
            f"| {r['max_switches']} | {r['frac_one_switch']:.3f} "
            f"| {r['frac_false_contact']:.3f} | {r['frac_no_switch']:.3f} "
            f"| {ms(r['median_delay_s'])} | {ms(r['p95_delay_s'])} "
            f"| {inside(r['entries_inside'])} |")
    return "\n".join(lines)


def _rules_for(scenario):
    return list(scenario.montecarlo_rules) or [scenario.rule]


# ---------------------------------------------------------------------------
# Which rules a Monte Carlo runs (--rules), and what it writes.
# ---------------------------------------------------------------------------

#: --rules value that runs every rule the scenario names.
ALL_RULES = "all"


def rule_names(scenario) -> list:
    """The rules a Monte Carlo of `scenario` can run: its own first (`rule:`,
    or takeback.release_rule), then those of montecarlo_rules (or
    takeback.montecarlo_release_rules) in their order."""
    if scenario.kind == "takeback":
        own = scenario.takeback.release_rule
        names = list(scenario.takeback.montecarlo_release_rules)
    else:
        own = scenario.rule.name
        names = [r.name for r in scenario.montecarlo_rules]
    return [own] + [n for n in names if n != own]


def select_rules(scenario, spec=None) -> list:
    """Set the rules the Monte Carlo of `scenario` runs (in place; returns
    their names): `spec` None runs the scenario's own rule only, "all"
    every one of `rule_names`, else the comma-separated names given.
    Raises ScenarioError naming the unknown rule, the closest name and
    those allowed."""
    from drake_handover.errors import ScenarioError, did_you_mean
    names = rule_names(scenario)
    if spec is None:
        chosen = names[:1]
    elif spec.strip() == ALL_RULES:
        chosen = names
    else:
        chosen = []
        for name in (n.strip() for n in spec.split(",")):
            if name not in names:
                raise ScenarioError(
                    f"--rules: {name!r} is not a rule of this scenario"
                    f"{did_you_mean(name, names)}; allowed: "
                    f"{', '.join(names)} or {ALL_RULES!r}")
            if name not in chosen:
                chosen.append(name)
    if scenario.kind == "takeback":
        scenario.takeback.montecarlo_release_rules = list(chosen)
    else:
        by_name = {r.name: r for r in scenario.montecarlo_rules}
        by_name[scenario.rule.name] = scenario.rule
        scenario.montecarlo_rules = [by_name[n] for n in chosen]
    return chosen


def write_study(out_dir, result: dict, table: str, per_rule: dict, *,
                success: str, delay: str, title: str, done: str,
                stream) -> list:
    """The one writer of every study's results: out_dir/montecarlo.json
    (`result`), out_dir/table.md (`table`) and out_dir/montecarlo.png
    (`figures.plot_montecarlo` of per_rule: rule -> (success rate, delays
    in s)); then prints the table and "`done` -> out_dir (the files)" to
    `stream`.  Returns the paths."""
    from drake_handover.studies.figures import plot_montecarlo
    out_dir = Path(out_dir)
    write_json(out_dir / "montecarlo.json", result)
    table_md = out_dir / "table.md"
    table_md.write_text(table + "\n")
    png = plot_montecarlo(per_rule, out_dir / "montecarlo.png",
                          success_label=success, delay_label=delay,
                          title=title)
    print(table, file=stream)
    print(f"{done} -> {out_dir} (montecarlo.json, table.md, montecarlo.png)",
          file=stream)
    stream.flush()
    return [out_dir / "montecarlo.json", table_md, png]


def _chunk_job(args):
    scenario, rule_index, seeds = args
    if isinstance(scenario, str):
        # From a worker process: the scenario travels as YAML (it holds
        # bound C++ structs that do not pickle).
        from drake_handover.scenario import load_scenario
        scenario = load_scenario(scenario_text=scenario)
    rule = _rules_for(scenario)[rule_index]
    return rule_index, simulate_1d(scenario, rule, seeds=seeds)


def fresh_journal(out_dir: Path) -> Path:
    """out_dir/montecarlo.runs.jsonl, emptied: one JSON line per finished
    task, written as each arrives (`executors.run_tasks`)."""
    journal = out_dir / "montecarlo.runs.jsonl"
    journal.write_text("")
    return journal


def _merge(parts: list[Sim1dResult]) -> Sim1dResult:
    cat = lambda name: np.concatenate([getattr(p, name) for p in parts])  # noqa: E731
    return Sim1dResult(switch_count=cat("switch_count"),
                       false_contacts=cat("false_contacts"),
                       first_contact_time_s=cat("first_contact_time_s"),
                       true_contact_time_s=cat("true_contact_time_s"))


def montecarlo_1d(scenario, seeds: int, workers: int, out_dir,
                  progress: bool = True, stream=None,
                  chunk_seeds: int = 2000, scheduler: str | None = None
                  ) -> dict:
    """N seeds (scenario.seed .. scenario.seed + N - 1) of every rule of
    scenario.montecarlo_rules; writes out_dir/montecarlo.json, prints the
    table.  Returns {"rules": [...], "seeds": N, "wall_time_s": ...}.
    The chunks run on `executors.run_tasks` (K processes, or a Dask
    `scheduler`); each finished chunk's per-seed numbers are appended to
    out_dir/montecarlo.runs.jsonl as it arrives."""
    stream = sys.stdout if stream is None else stream
    out_dir = Path(out_dir)
    rules = _rules_for(scenario)
    seed_list = [scenario.seed + i for i in range(seeds)]
    # Chunks keep memory bounded ((chunk, N, 2) noise) and feed the workers;
    # results do not depend on the chunking (each seed has its own stream).
    chunk = max(1, int(chunk_seeds))
    chunks = [seed_list[i:i + chunk] for i in range(0, seeds, chunk)]
    jobs = [(scenario, r, c) for r in range(len(rules)) for c in chunks]
    start = time.perf_counter()
    done_parts: dict[int, tuple] = {}

    def report(done, last=None):
        if progress:
            what = "" if last is None else \
                f", last: rule {rules[jobs[last][1]].name}"
            sys.stderr.write(f"\rmontecarlo: {done}/{len(jobs)} chunks "
                             f"({seeds} seeds x {len(rules)} rules{what}), "
                             f"{time.perf_counter() - start:.0f} s   ")
            sys.stderr.flush()

    def record(i, result):
        r, res = result
        return to_jsonable({"rule": rules[r].name, "seeds": jobs[i][2],
                            **{k: getattr(res, k) for k in (
                                "switch_count", "false_contacts",
                                "first_contact_time_s",
                                "true_contact_time_s")}})
    report(0)
    if workers > 1 or scheduler is not None:
        # Worker processes get the scenario as YAML (it holds bound C++
        # structs that do not pickle).
        from drake_handover.scenario import scenario_to_yaml
        text = scenario_to_yaml(scenario)
        jobs = [(text, r, c) for _, r, c in jobs]
    journal = fresh_journal(out_dir)
    for done, (i, result) in enumerate(run_tasks(
            _chunk_job, jobs, workers=workers, scheduler=scheduler,
            journal=journal, record=record), 1):
        done_parts[i] = result
        report(done, i)
    parts: dict[int, list] = {r: [] for r in range(len(rules))}
    for i in sorted(done_parts):
        r, res = done_parts[i]
        parts[r].append(res)
    if progress:
        sys.stderr.write("\n")
    wall = time.perf_counter() - start
    rows = [summarize(rule.name, _merge(parts[r]))
            for r, rule in enumerate(rules)]
    result = {"seeds": seeds, "first_seed": scenario.seed,
              "noise_std": scenario.example_1d.noise_std,
              "wall_time_s": wall, "rules": rows}
    merged = {rule.name: _merge(parts[r]) for r, rule in enumerate(rules)}
    write_study(out_dir, result, format_table(rows), {
        name: (float(np.mean(res.switch_count == 1)),
               res.detection_delay_s[np.isfinite(res.detection_delay_s)])
        for name, res in merged.items()},
        success="exactly one switch", delay="detection delay",
        title=f"1-D example, {seeds} seeds",
        done=f"{seeds} seeds x {len(rules)} rules in {wall:.1f} s",
        stream=stream)
    return result
