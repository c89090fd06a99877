"""The fault sweep of the hand-over Monte Carlo.

    drake-handover montecarlo SCENARIO --seeds N --sweep FILE [--resume]

A sweep file (typed YAML, read by the scenarios' strict loader):

    rules: [posterior_hysteresis]       # optional: a subset of the
                                        # scenario's montecarlo_rules
    axes:
    - name: latency
      values:
      - {label: 0 ms, override: "mocap: {latency_s: 0.0}"}
      - {label: 10 ms, override: "mocap: {latency_s: 0.01}"}
    - name: wrong_samples
      values: ...
    grids:
    - axes: [latency, wrong_samples]
      rules: [threshold_eq2]    # optional: more rules in this grid ...
      seeds: 5                  # ... on at most its first 5 seeds

Each value's `override` is YAML applied on top of the scenario exactly as
--scenario_text is.  The cells: every value of every axis alone (`alone:
false` leaves an axis to its grids), then every grid's cartesian product of
two axes (both overrides, in the grid's order).  Every cell runs the
sweep's rules on the same N seeds (scenario.seed .. + N - 1); a grid may
add rules of its own, run in its cells on at most the first `seeds` of
those seeds (the baselines of a heat map on fewer seeds, say).  Cells whose
scenarios are identical (a grid row at the other axis' nominal value,
say) share their runs.  A task is one (cell, rule, seed) hand-over (`montecarlo_handover._handover_job`)
run by `executors.run_tasks` (processes or Dask); each finished task is
appended to out/montecarlo.runs.jsonl under a key of its scenario's text,
rule and seed, and `resume` skips the tasks whose keys it already holds.
A task's result depends on its scenario text and seed only, so it is the
same whatever the backend and whether it was resumed.

Writes out/montecarlo.json (per cell, per rule summaries and every run),
out/table.md (one row per cell and rule, also printed) and, per grid, a
success-rate heat map (out/heatmap.png for the first grid).

Layer: beside montecarlo.py (above the jobs).
"""

import dataclasses
import hashlib
import itertools
import json
import math
import sys
import time
import typing
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pydrake.common.yaml import yaml_load_typed

from drake_handover.errors import ScenarioError, fail
from drake_handover.studies.executors import run_tasks
from drake_handover.studies.montecarlo import _rules_for
from drake_handover.studies.montecarlo_handover import (
    _handover_job, _progress_bar, format_failures, summarize_handover)
from drake_handover.results import to_jsonable, write_json
from drake_handover.scenario.fields import check_tree, spec
from drake_handover.scenario.loading import (
    apply_scenario_text, check_raw, parse_yaml, read_scenario_file,
    scenario_to_yaml)

_VALUES_WHY = "each value is a cell of runs on every seed and rule"
_NAME = "a short name for tables and figures"
#: The most cells of one sweep: each is (rules x seeds) hand-overs.
MAX_CELLS = 10_000


@dataclass
class SweepValue:
    """One value of a sweep axis."""
    # Its label in tables and figures (non-empty).
    label: str = spec("", nonempty=_NAME)
    # YAML applied on top of the scenario, as --scenario_text ("": none).
    override: str = ""


@dataclass
class SweepAxis:
    """One fault axis: a named list of overrides."""
    # The axis' name (non-empty; unique in the sweep).
    name: str = spec("", nonempty=_NAME)
    # Whether each value is also a cell on its own (one fault at a time).
    alone: bool = True
    # The values, unique labels (at least one; at most 64).
    values: typing.List[SweepValue] = spec(
        [], unique="label", max_length=64, why=_VALUES_WHY)

    def constraints(self, path: str) -> None:
        if not self.values:
            fail(f"{path}.values", [], "at least one value")


@dataclass
class SweepGrid:
    """The cartesian product of two axes."""
    # The two axes' names (rows, then columns of the heat map).
    axes: typing.List[str] = spec(["", ""], length=2)
    # More rules run in this grid's cells (besides the sweep's, on all seeds): names from the scenario's montecarlo_rules (at most 64).
    rules: typing.List[str] = spec([], max_length=64, why=_VALUES_WHY)
    # The grid's own rules run on at most this many of the command's seeds, the first ones (>= 0; 0: all of them).
    seeds: int = spec(0, ge=0)


@dataclass
class Sweep:
    """A fault sweep: axes of scenario overrides and grids of two axes."""
    # The rules run in every cell: names from the scenario's
    # montecarlo_rules (empty: all of them; at most 64).
    rules: typing.List[str] = spec([], max_length=64, why=_VALUES_WHY)
    # The axes (unique names; at least one; at most 64).
    axes: typing.List[SweepAxis] = spec(
        [], unique="name", max_length=64, why=_VALUES_WHY)
    # The grids (at most 16).
    grids: typing.List[SweepGrid] = spec(
        [], max_length=16, why="each is up to 64 x 64 cells")

    def constraints(self, path: str) -> None:
        if not self.axes:
            fail(f"{path}.axes", [], "at least one axis")
        names = [a.name for a in self.axes]
        for i, grid in enumerate(self.grids):
            for j, name in enumerate(grid.axes):
                if name not in names:
                    fail(f"{path}.grids[{i}].axes[{j}]", name,
                         ", ".join(repr(n) for n in names))
            if grid.axes[0] == grid.axes[1]:
                fail(f"{path}.grids[{i}].axes", grid.axes,
                     "two different axes")
        for where, rules in [(f"{path}.rules", self.rules)] + [
                (f"{path}.grids[{i}].rules", g.rules)
                for i, g in enumerate(self.grids)]:
            if len(set(rules)) != len(rules):
                raise ScenarioError(f"{where} has duplicates: {rules}")


def parse_sweep(text: str, where: str = "sweep") -> Sweep:
    """A Sweep from YAML text; ScenarioError (one line naming the field,
    `sweep.axes[0].values[1].label`, say) on bad input."""
    raw = parse_yaml(text, where)
    if raw is None:
        raise ScenarioError(f"{where} is empty; allowed: a mapping of sweep "
                            "fields (rules, axes, grids)")
    check_raw(raw, Sweep, "sweep")
    try:
        sweep = yaml_load_typed(schema=Sweep, data=text)
    except (RuntimeError, ValueError, TypeError) as e:
        raise ScenarioError(f"{where}: {' '.join(str(e).split())}") from None
    check_tree(sweep, "sweep")
    return sweep


def load_sweep(path) -> Sweep:
    """parse_sweep of a file (the scenario files' size and UTF-8 checks)."""
    return parse_sweep(read_scenario_file(path, "sweep file"), str(path))


# ---------------------------------------------------------------------------
# Cells and tasks.
# ---------------------------------------------------------------------------

@dataclass
class Cell:
    """One point of the sweep: its name, axis -> label, the overrides'
    fields (for the message of a bad one) and the resulting scenario."""
    name: str
    labels: dict
    overrides: list
    text: str                   # the cell's scenario as YAML
    key: str                    # a hash of `text`: the journal's cell key
    rules: list = dataclasses.field(default_factory=list)  # rule names
    seeds: dict = dataclasses.field(default_factory=dict)  # rule -> seeds


@dataclass
class Plan:
    """What a sweep runs: cells x rules x seeds, and the unique tasks."""
    sweep: Sweep
    rules: list                 # every rule name run, in table order
    seeds: list                 # every seed run
    cells: list
    # (cell key, rule name, seed) -> the task (text, rule index, seed).
    tasks: dict = dataclasses.field(default_factory=dict)


def _cell_points(sweep: Sweep):
    """([(axis index, value index), ...], grid or None) for every cell, in
    order."""
    index = {a.name: i for i, a in enumerate(sweep.axes)}
    for i, axis in enumerate(sweep.axes):
        if axis.alone:
            for j in range(len(axis.values)):
                yield [(i, j)], None
    for grid in sweep.grids:
        a, b = (index[n] for n in grid.axes)
        for j, k in itertools.product(range(len(sweep.axes[a].values)),
                                      range(len(sweep.axes[b].values))):
            yield [(a, j), (b, k)], grid


def plan_sweep(scenario, sweep: Sweep, seeds: int) -> Plan:
    """Expand the sweep over `scenario`: one Cell per point, the same
    seeds everywhere, each override checked (ScenarioError names its
    field and the scenario field it broke)."""
    names = [r.name for r in _rules_for(scenario)]
    allowed = ("the scenario's montecarlo_rules: "
               + ", ".join(repr(n) for n in names))
    for i, name in enumerate(sweep.rules):
        if name not in names:
            fail(f"sweep.rules[{i}]", name, allowed)
    rules = list(sweep.rules) or names
    seed_list = [scenario.seed + i for i in range(seeds)]
    grid_rules, grid_seeds = {}, {}
    for g, grid in enumerate(sweep.grids):
        for i, name in enumerate(grid.rules):
            if name not in names:
                fail(f"sweep.grids[{g}].rules[{i}]", name, allowed)
        grid_rules[id(grid)] = [r for r in grid.rules if r not in rules]
        grid_seeds[id(grid)] = seed_list[:grid.seeds or seeds]
    ran = set(rules).union(*grid_rules.values())
    every_rule = [n for n in names if n in ran]
    points = list(_cell_points(sweep))
    if len(points) > MAX_CELLS:
        raise ScenarioError(f"sweep has {len(points)} cells; allowed: at "
                            f"most {MAX_CELLS} ({_VALUES_WHY})")
    plan = Plan(sweep=sweep, rules=every_rule, seeds=seed_list, cells=[])
    for point, grid in points:
        # rule -> its seeds in this cell: the sweep's rules on every seed,
        # a grid's own on its first `seeds`.
        cell_seeds = {r: seed_list for r in rules}
        if grid is not None:
            cell_seeds.update({r: grid_seeds[id(grid)]
                               for r in grid_rules[id(grid)]})
        cell_rules_run = list(cell_seeds)
        cell_scenario, labels, fields = scenario, {}, []
        for a, v in point:
            axis = sweep.axes[a]
            value = axis.values[v]
            where = f"sweep.axes[{a}].values[{v}].override"
            labels[axis.name] = value.label
            fields.append(where)
            if value.override.strip():
                try:
                    cell_scenario = apply_scenario_text(
                        cell_scenario, value.override, where)
                except ScenarioError as e:
                    raise ScenarioError(f"{where}: {e}") from None
        for field in ("kind", "seed"):
            if getattr(cell_scenario, field) != getattr(scenario, field):
                fail(fields[-1], field, "overrides of any field but kind "
                     "and seed (every cell runs the same job and seeds)")
        cell_rules = [r.name for r in _rules_for(cell_scenario)]
        for name in cell_rules_run:
            if name not in cell_rules:
                fail(fields[-1], f"montecarlo_rules without {name!r}",
                     "overrides that keep the sweep's rules")
        text = scenario_to_yaml(cell_scenario)
        key = hashlib.sha256(text.encode()).hexdigest()[:16]
        name = ", ".join(f"{k}={v}" for k, v in labels.items())
        plan.cells.append(Cell(name, labels, fields, text, key,
                               rules=[r for r in every_rule
                                      if r in cell_rules_run],
                               seeds=cell_seeds))
        for rule in plan.cells[-1].rules:
            for seed in cell_seeds[rule]:
                plan.tasks.setdefault((key, rule, seed),
                                      (text, cell_rules.index(rule), seed))
    # Seed-major: every cell's first seed, then every cell's second, ...,
    # so the runs of a sweep stopped part way (and resumed later, or
    # summarised with fewer --seeds) cover every cell alike.
    order = {s: i for i, s in enumerate(seed_list)}
    plan.tasks = dict(sorted(plan.tasks.items(),
                             key=lambda kv: order[kv[0][2]]))
    return plan


# ---------------------------------------------------------------------------
# Running.
# ---------------------------------------------------------------------------

JOURNAL = "montecarlo.runs.jsonl"


def read_journal(path: Path) -> dict:
    """(cell key, rule, seed) -> run metrics of every complete line of a
    journal (a line cut off by a kill is skipped)."""
    done = {}
    if not path.exists():
        return done
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            rec = json.loads(line)
            key = (rec.pop("cell"), rec.pop("rule"), int(rec["seed"]))
        except (ValueError, KeyError, TypeError, AttributeError):
            continue
        done[key] = rec
    return done


def run_sweep(plan: Plan, workers: int, out_dir, *, scheduler=None,
              resume: bool = False, progress: bool = True, stream=None,
              figure: bool = True) -> dict:
    """Run the plan's tasks not yet in the journal (all of them unless
    `resume`), then write montecarlo.json, table.md and the heat maps.
    Returns montecarlo.json's content."""
    stream = sys.stdout if stream is None else stream
    out_dir = Path(out_dir)
    journal = out_dir / JOURNAL
    if not resume:
        journal.write_text("")
    done = {k: v for k, v in read_journal(journal).items()
            if k in plan.tasks}
    resumed = len(done)
    keys = [k for k in plan.tasks if k not in done]
    # Cells sharing their runs share a key: the first one's name.
    cell_names = {}
    for cell in plan.cells:
        cell_names.setdefault(cell.key, cell.name or "nominal")
    start = time.perf_counter()

    def record(i, result):
        _, seed, metrics = result
        cell, rule, _ = keys[i]
        return to_jsonable({"cell": cell, "rule": rule, "seed": seed,
                            **metrics})

    last = [-math.inf]
    if progress:
        sys.stderr.write(_progress_bar(0, len(keys), start)
                         + f" ({resumed} resumed)\n")
    for n, (i, result) in enumerate(run_tasks(
            _handover_job, [plan.tasks[k] for k in keys], workers=workers,
            scheduler=scheduler, journal=journal, record=record), 1):
        rec = record(i, result)
        del rec["cell"], rec["rule"]
        done[keys[i]] = rec
        now = time.perf_counter()
        if progress and (now - last[0] >= 5.0 or n == len(keys)):
            last[0] = now
            cell, rule, seed = keys[i]
            sys.stderr.write(_progress_bar(
                n, len(keys), start, last=f"cell {cell_names[cell]}, rule "
                f"{rule}, seed {seed}") + "\n")
            sys.stderr.flush()
    wall = time.perf_counter() - start
    cells = []
    for cell in plan.cells:
        runs = {rule: [done[(cell.key, rule, s)] for s in cell.seeds[rule]]
                for rule in cell.rules}
        cells.append({"name": cell.name, "labels": cell.labels,
                      "key": cell.key,
                      "rows": [summarize_sweep_cell(rule, runs[rule])
                               for rule in cell.rules],
                      "runs": runs})
    result = {"seeds": len(plan.seeds), "first_seed": plan.seeds[0],
              "rules": plan.rules, "workers": workers,
              "tasks": len(plan.tasks), "tasks_run": len(keys),
              "tasks_resumed": resumed, "wall_time_s": wall,
              "s_per_run": wall * max(1, workers) / len(keys) if keys
              else None,
              "grids": [g.axes for g in plan.sweep.grids],
              "axes": {a.name: [v.label for v in a.values]
                       for a in plan.sweep.axes},
              "cells": cells}
    write_json(out_dir / "montecarlo.json", result)
    table = format_sweep_table(cells)
    (out_dir / "table.md").write_text(table + "\n")
    if figure:
        for path in write_heatmaps(result, out_dir):
            print(f"heat map -> {path}", file=stream)
    print(table, file=stream)
    print(f"{len(plan.cells)} cells, {len(plan.rules)} rules, up to "
          f"{len(plan.seeds)} seeds: {len(keys)} runs in {wall:.1f} s on "
          f"{workers} workers ({resumed} resumed) -> "
          f"{out_dir / 'montecarlo.json'}", file=stream)
    stream.flush()
    return result


def summarize_sweep_cell(rule: str, runs: list) -> dict:
    """summarize_handover plus the fault metrics: false entries / exits
    (None where the runs do not report them) and the place error."""
    row = summarize_handover(rule, runs)

    def total(key):
        vals = [r.get(key) for r in runs if r.get(key) is not None]
        return int(sum(vals)) if vals else None
    errors = [r["place_error_m"] for r in runs
              if r.get("place_error_m") is not None]
    row.update(false_entries=total("false_entries"),
               false_exits=total("false_exits"),
               false_transitions=total("false_transitions"),
               median_place_error_m=(float(np.median(errors)) if errors
                                     else None))
    return row


#: The columns of table.md.
TABLE_COLUMNS = ("cell", "rule", "seeds", "success", "drops", "false entries",
                 "false exits", "no switch", "median delay (ms)",
                 "p95 delay (ms)", "median slip (mm)",
                 "median place error (mm)", "failures")


def format_sweep_table(cells: list) -> str:
    """One Markdown row per (cell, rule)."""
    lines = ["| " + " | ".join(TABLE_COLUMNS) + " |",
             "|" + "---|" * len(TABLE_COLUMNS)]

    def mm(v):
        return "-" if v is None else f"{1000 * v:.1f}"

    def count(v):
        return "-" if v is None else str(v)
    for cell in cells:
        for r in cell["rows"]:
            lines.append(
                f"| {cell['name']} | {r['rule']} | {r['seeds']} "
                f"| {r['success_rate']:.2f} | {r['dropped']} "
                f"| {count(r['false_entries'])} | {count(r['false_exits'])} "
                f"| {r['runs_without_switch']} | {mm(r['median_delay_s'])} "
                f"| {mm(r['p95_delay_s'])} | {mm(r['median_slip_m'])} "
                f"| {mm(r['median_place_error_m'])} "
                f"| {format_failures(r.get('failures') or {})} |")
    return "\n".join(lines)


def grid_success(result: dict, grid, key: str = "success_rate") -> tuple:
    """(row labels, column labels, {rule: success rates [row][column]},
    {rule: seeds per cell}) of a grid [axis a, axis b] of a montecarlo.json
    `result` (NaN where a cell did not run a rule, or its `key` is None);
    `key` another row field ("median_delay_s") maps that instead."""
    a, b = grid
    rows, cols = result["axes"][a], result["axes"][b]
    cells = {(c["labels"].get(a), c["labels"].get(b)):
             {row["rule"]: row for row in c["rows"]}
             for c in result["cells"] if set(c["labels"]) == {a, b}}
    rates, seeds = {}, {}
    for rule in result["rules"]:
        ran = [cell[rule] for cell in cells.values() if rule in cell]
        if not ran:
            continue
        seeds[rule] = max(row["seeds"] for row in ran)
        rates[rule] = [[_value(cells.get((r, c), {}).get(rule), key)
                        for c in cols] for r in rows]
    return rows, cols, rates, seeds


def _value(row, key: str) -> float:
    if row is None or row.get(key) is None:
        return float("nan")
    return float(row[key])


def axis_cells(result: dict, key: str = "success_rate") -> tuple:
    """(cell names, {rule: [[value]] per cell}) of the cells that vary one
    axis alone, in the sweep's order: a one-column heat map of them."""
    alone = [c for c in result["cells"] if len(c["labels"]) == 1]
    values = {}
    for rule in result["rules"]:
        rows = [{r["rule"]: r for r in c["rows"]}.get(rule) for c in alone]
        if any(r is not None for r in rows):
            values[rule] = [[_value(r, key)] for r in rows]
    return [c["name"] for c in alone], values


def write_heatmaps(result: dict, out_dir) -> list:
    """One heat map per grid, success rate and median detection delay per
    rule: heatmap.png for the first, heatmap_<a>_x_<b>.png for the
    others; and axes.png, the same two for every cell of one axis alone."""
    from drake_handover.plots import plot_axis_cells, plot_success_heatmap
    paths = []
    names, rates = axis_cells(result)
    if names:
        paths.append(plot_axis_cells(
            names, rates, axis_cells(result, "median_delay_s")[1],
            Path(out_dir) / "axes.png", seeds=result["seeds"]))
    for i, grid in enumerate(result["grids"]):
        rows, cols, rates, seeds = grid_success(result, grid)
        delays = grid_success(result, grid, "median_delay_s")[2]
        name = "heatmap.png" if i == 0 else \
            f"heatmap_{grid[0]}_x_{grid[1]}.png"
        paths.append(plot_success_heatmap(
            rows, cols, rates, Path(out_dir) / name, row_name=grid[0],
            col_name=grid[1], seeds=seeds, delays=delays))
    return paths
