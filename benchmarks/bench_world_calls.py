"""How often the hand-over calls into the Python of the world's blocks.

    python benchmarks/bench_world_calls.py [--seed N] [--duration S]

Runs one headless hand-over with every calc and event handler of the
person, the ground-truth sensor, the pads' FK, the mocap, the per-pad
estimator, the selector and the pad history counted, and prints the
calls per run (a count per method, then the total).  Each call is one
C++ -> Python dispatch of the simulation loop, so the counts say which
outputs are recomputed how often, and by whom (the readers are in the
diagram: docs/diagram.svg).  Counts are exact and repeatable (no timing).
"""

from __future__ import annotations

import argparse
import collections
from pathlib import Path

from drake_handover.jobs import handover
from drake_handover.scenario import load_scenario
from drake_handover.systems import (mocap, operator, pad_confidence_estimator,
                                    pad_history, pad_kinematics,
                                    pad_wrench_sensor, selector)

REPO = Path(__file__).resolve().parents[1]
CLASSES = (operator.Operator, pad_wrench_sensor.PadWrenchSensor,
           pad_kinematics.PadForwardKinematics, mocap.Mocap,
           pad_confidence_estimator.PadConfidenceEstimator,
           selector._SelectorBase, pad_history.PadHistory)
# Event handlers (the calcs are every method named _calc*).
EVENTS = ("_update", "_check_release", "_sample_event", "_shift", "_fill",
          "_initialize")
# Methods that return a calc (one per output port slice).
FACTORIES = ("_slice_calc", "_output_slice")


def _counted(count, key, f):
    def g(self, *args):
        count[key] += 1
        return f(self, *args)
    return g


def _counted_factory(count, key, factory):
    def g(self, *args):
        calc = factory(self, *args)

        def counted(context, output):
            count[key] += 1
            return calc(context, output)
        return counted
    return g


def instrument(count) -> None:
    """Wrap the classes' calcs and handlers to count into `count`."""
    for cls in CLASSES:
        for name, f in list(vars(cls).items()):
            if not callable(f):
                continue
            key = f"{cls.__name__}.{name}"
            if name in FACTORIES:
                setattr(cls, name, _counted_factory(count, key, f))
            elif name.startswith("_calc") or name in EVENTS:
                setattr(cls, name, _counted(count, key, f))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration", type=float, default=None)
    args = p.parse_args()
    scenario = load_scenario(str(REPO / "scenarios" / "handover.yaml"))
    scenario.seed = args.seed
    if args.duration is not None:
        scenario.duration_s = args.duration
    count = collections.Counter()
    instrument(count)
    metrics, _, _ = handover.simulate(scenario, meshcat=None)
    print(f"Python calls of the world's blocks, one hand-over (seed "
          f"{args.seed}, {metrics['sim_time_s']:g} s simulated):")
    for key, n in sorted(count.items()):
        print(f"{n:8d}  {key}")
    print(f"{sum(count.values()):8d}  total")


if __name__ == "__main__":
    main()
