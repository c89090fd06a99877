"""The hand-over with a box of unknown weight and friction (issue 20, item
3): per (true mass, true friction) cell, seeds on the controller's priors of
scenarios/handover.yaml (grasp.object_mass 1.5 kg, grasp.friction 1.0).

    python benchmarks/montecarlo_unknown_load.py \\
        --cells "6.0,0.4 0.5,1.0 6.0,1.0 1.5,0.4 3.0,0.7 4.5,1.0 1.5,1.0 0.5,0.4" \\
        --first-seed 3000 --seeds 20 --workers 2 --out runs.jsonl

The true friction is world.pad_friction = world.box_friction (Drake's
2ab/(a+b) is then that value).  Each run appends one JSON line to --out
(so a study can be resumed or extended with more seeds); the table of every
cell in --out is printed at the end: success (box held, placed, the person
let go, no drop), drops, false entries / exits, slip and detection delay,
and the mass the controller measured.  Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import collections
import json
import time
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from drake_handover.jobs import handover
from drake_handover.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "handover.yaml"
KEYS = ("success", "false_entries", "false_exits", "dropped", "slip_m",
        "detection_delay_s", "person_release_time_s", "load_carried_time_s",
        "measured_mass_kg", "place_error_m")


def one(job):
    mass, mu, seed = job
    sc = load_scenario(SCENARIO, scenario_text=(
        f"{{world: {{box_mass: {mass}, pad_friction: {mu}, "
        f"box_friction: {mu}}}}}"))
    sc.seed = seed
    t0 = time.time()
    m, _, _ = handover.simulate(sc)
    return dict(mass=mass, mu=mu, seed=seed, wall_s=time.time() - t0,
                **{k: m.get(k) for k in KEYS})


def table(rows) -> str:
    cells = collections.OrderedDict()
    for r in rows:
        cells.setdefault((r["mass"], r["mu"]), []).append(r)
    out = ["| true mass (kg) | true mu | seeds | success | drops | false "
           "entry / exit | slip median / max (mm) | delay median / p95 (ms) "
           "| measured mass median (kg) |", "|---|---|---|---|---|---|---|"
           "---|---|"]
    for (m, mu), rs in cells.items():
        slip = [r["slip_m"] for r in rs if r["slip_m"] is not None]
        d = [r["detection_delay_s"] for r in rs
             if r["detection_delay_s"] is not None]
        mm = [r["measured_mass_kg"] for r in rs
              if r["measured_mass_kg"] is not None]
        f = lambda a, q: (f"{1e3 * np.percentile(a, q):.1f}"  # noqa: E731
                          if a else "-")
        out.append(
            f"| {m:g} | {mu:g} | {len(rs)} | "
            f"{sum(bool(r['success']) for r in rs)}/{len(rs)} | "
            f"{sum(bool(r['dropped']) for r in rs)} | "
            f"{sum(r['false_entries'] for r in rs)} / "
            f"{sum(r['false_exits'] for r in rs)} | {f(slip, 50)} / "
            f"{f(slip, 100)} | {f(d, 50)} / {f(d, 95)} | "
            f"{np.median(mm) if mm else float('nan'):.2f} |")
    return "\n".join(out)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--cells", required=True,
                   help='"mass,mu mass,mu ..." (kg, Coulomb)')
    p.add_argument("--first-seed", type=int, default=3000)
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--out", required=True)
    a = p.parse_args()
    cells = [tuple(float(v) for v in c.split(",")) for c in a.cells.split()]
    jobs = [(m, mu, s) for m, mu in cells
            for s in range(a.first_seed, a.first_seed + a.seeds)]
    with Pool(a.workers) as pool, open(a.out, "a") as f:
        for r in pool.imap(one, jobs):
            f.write(json.dumps(r) + "\n")
            f.flush()
    print(table([json.loads(line) for line in open(a.out)]))


if __name__ == "__main__":
    main()
