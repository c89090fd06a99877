"""What the contact evidence of issue 24 costs per call, on its own.

    python benchmarks/bench_contact_evidence.py [--calls N]

Builds the hand-over with the fused rule, sets the diagram's context at
t = 0, and times (process CPU) N calls of each block's periodic update on
its own context: the `ContactObserver` (every 4 ms; its ArmModel not
shared, i.e. as in free space), the fused rule's short-window
`PadConfidenceEstimator` and `FusedConfidence` (every 1/240 s); then
prints µs per call and per simulated ms.  Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import drake_handover as dh

REPO = Path(__file__).resolve().parents[1]
FUSED = ("rule: {name: fused, selector: confidence, evidence: fused, "
         "entry_threshold: 0.99, exit_threshold: 0.01}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=2000)
    a = ap.parse_args()
    sc = dh.load_scenario(str(REPO / "scenarios/handover.yaml"),
                          scenario_text=FUSED)
    station = dh.build(sc)
    sim = dh.make_simulator(station)
    dh.simulate(station, sim, duration_s=0.5)
    root = sim.get_context()
    print("| block | period (ms) | µs per call | µs per simulated ms |")
    print("|---|---|---|---|")
    for name, period_ms in (("contact_observer", 4.0),
                            ("fusion_window", 1000.0 / 240),
                            ("fused_confidence", 1000.0 / 240)):
        system = station.diagram.GetSubsystemByName(name)
        ctx = system.GetMyContextFromRoot(root)
        model = getattr(system, "_model", None)
        values = system.AllocateDiscreteVariables()
        t0 = time.process_time()
        for k in range(a.calls):
            if model is not None:
                model._key = None       # no sharing: free space's cost
                model._ct_key = None
            system._update(ctx, values)   # the event's callback itself
        us = (time.process_time() - t0) / a.calls * 1e6
        print(f"| {name} | {period_ms:.2f} | {us:.1f} | {us / period_ms:.1f} |")


if __name__ == "__main__":
    main()
