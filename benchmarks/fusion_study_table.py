"""The table and the heat map of sweeps/fusion.yaml from whatever runs
its journal holds (issue 24; a study stopped part way, or run cell by
cell, on a shared machine).

    python benchmarks/fusion_study_table.py JOURNAL [--seeds N]
        [--png docs/fusion_axes.png]

JOURNAL: a montecarlo.runs.jsonl of `drake-handover montecarlo
scenarios/handover.yaml --sweep sweeps/fusion.yaml` (any subset of its
cells and rules, e.g. run with smaller sweep files of the same
overrides).  Prints one Markdown row per (cell, rule) that has runs, with
its number of seeds, and draws success and median delay per cell and rule
(`plots.plot_axis_cells`, as the sweep's axes.png).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from drake_handover.plots import plot_axis_cells
from drake_handover.scenario import load_scenario
from drake_handover.studies.sweep import (format_sweep_table, load_sweep,
                                          plan_sweep, read_journal,
                                          summarize_sweep_cell)

REPO = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("journal")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--png", default=None)
    a = ap.parse_args()
    scenario = load_scenario(str(REPO / "scenarios/handover.yaml"))
    plan = plan_sweep(scenario, load_sweep(REPO / "sweeps/fusion.yaml"),
                      a.seeds)
    done = read_journal(Path(a.journal))
    cells, names = [], []
    rates, delays = {}, {}
    for cell in plan.cells:
        rows = []
        for rule in cell.rules:
            runs = [done[(cell.key, rule, s)] for s in cell.seeds[rule]
                    if (cell.key, rule, s) in done]
            value = [np.nan]
            delay = [np.nan]
            if runs:
                row = summarize_sweep_cell(rule, runs)
                rows.append(row)
                value = [row["success_rate"]]
                delay = [np.nan if row["median_delay_s"] is None
                         else row["median_delay_s"]]
            rates.setdefault(rule, []).append(value)
            delays.setdefault(rule, []).append(delay)
        cells.append({"name": cell.name, "rows": rows})
        names.append(cell.name)
    print(format_sweep_table([c for c in cells if c["rows"]]))
    if a.png:
        plot_axis_cells(names, rates, delays, a.png)
        print(f"wrote {a.png}")


if __name__ == "__main__":
    main()
