"""The ideal against the realistic robot side by side (issue 23).

    python benchmarks/robot_table.py \\
        --handover IDEAL_DIR REALISTIC_DIR [--takeback IDEAL_DIR REALISTIC_DIR]
        [--hold IDEAL_DIR REALISTIC_DIR]

Each DIR is the --out of a run that already happened:
  handover:  drake-handover montecarlo scenarios/handover.yaml --seeds N \\
                 --scenario_text "montecarlo_rules: []" [+ the overlay]
  takeback:  drake-handover montecarlo scenarios/takeback.yaml --seeds N
  hold:      drake-handover run scenarios/hold.yaml
the realistic one as the scenarios stand, the ideal one with
robots/ideal.yaml on top (docs/robot.md).
Prints one markdown table: success, median and p95 detection delay, median
slip, place error and switch time (hand-over), the hold job's slip and its grip-load
observer's force RMS error, the take-back's false releases and its
support estimate's RMS error.  Reads files only; simulates nothing.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def _runs(folder: Path) -> list:
    data = json.loads((Path(folder) / "montecarlo.json").read_text())
    runs = data["runs"]
    return next(iter(runs.values())) if isinstance(runs, dict) else runs


def _median(values, scale=1.0):
    v = np.array([x for x in values if x is not None], float)
    return f"{np.median(v) * scale:.1f}" if v.size else "-"


def _p95(values, scale=1.0):
    v = np.array([x for x in values if x is not None], float)
    return f"{np.percentile(v, 95) * scale:.1f}" if v.size else "-"


def handover_rows(folder) -> dict:
    runs = _runs(folder)
    ok = sum(bool(r["success"]) for r in runs)
    delays = [r["detection_delay_s"] for r in runs]
    return {
        "hand-over success": f"{ok}/{len(runs)}",
        "hand-over false entries / exits": (
            f"{sum(r['false_entries'] for r in runs)} / "
            f"{sum(r['false_exits'] for r in runs)}"),
        "hand-over median delay (ms)": _median(delays, 1e3),
        "hand-over p95 delay (ms)": _p95(delays, 1e3),
        "hand-over median slip (mm)": _median(
            [r["slip_m"] for r in runs], 1e3),
        "hand-over median place error (mm)": _median(
            [r["place_error_m"] for r in runs], 1e3),
        # How long the person holds the box out: the switch from t = 0.
        "hand-over median switch time (s)": _median(
            [r["switch_time_s"] for r in runs]),
    }


def takeback_rows(folder) -> dict:
    runs = _runs(folder)
    ok = sum(bool(r.get("success")) for r in runs)
    return {
        "take-back success": f"{ok}/{len(runs)}",
        "take-back false releases": str(sum(int(r.get("false_releases")
                                                or 0) for r in runs)),
        "take-back support estimate RMS (N)": _median(
            [r.get("estimator_rms_N") for r in runs]),
    }


def hold_rows(folder) -> dict:
    m = json.loads((Path(folder) / "metrics.json").read_text())
    rms = m.get("observer_force_rms_error_N")
    return {
        "hold slip (mm)": f"{m['slip_m'] * 1e3:.1f}",
        "hold place error (mm)": f"{m['place_error_m'] * 1e3:.1f}",
        "hold grip-load observer force RMS (N)": (
            "-" if rms is None else f"{rms:.2f}"),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for kind in ("handover", "takeback", "hold"):
        parser.add_argument(f"--{kind}", nargs=2, metavar=("IDEAL",
                                                            "REALISTIC"))
    args = parser.parse_args(argv)
    rows = {}
    for kind, reader in (("handover", handover_rows),
                         ("takeback", takeback_rows), ("hold", hold_rows)):
        folders = getattr(args, kind)
        if folders:
            ideal, real = (reader(Path(f)) for f in folders)
            rows.update({k: (ideal[k], real[k]) for k in ideal})
    print("| | ideal robot | realistic robot |")
    print("|---|---|---|")
    for name, (ideal, real) in rows.items():
        print(f"| {name} | {ideal} | {real} |")


if __name__ == "__main__":
    main()
