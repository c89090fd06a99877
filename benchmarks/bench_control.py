"""Per-step cost of the controllers, and the real-time factor of reach.yaml.

    /work/venv/bin/python benchmarks/bench_control.py [--duration S] [--n N]

Prints one table: median and p99 (microseconds) of one step of
  * the virtual-object planner (one 1 ms discrete update),
  * the centralised IK (one QP solve + integration, every ik.period_s),
  * the joint impedance controller (eq. 18, one torque evaluation),
  * the whole free-space control step at 1 kHz, amortised (planner +
    impedance every step, IK every ik.period_s / 1 ms steps),
measured on the controllers' own contexts taken from a reach simulation
in progress (the arms mid-reach); then the real-time factor of reach.yaml
(headless) and of the world with the arms held (world job: gravity hold,
same plant and contact model) in the same run, and their ratio.

The control budget is 1 ms per step at 1 kHz.

Structure: `ROWS` is a list of row-producing functions `f(bench) -> list
of rows`; another engineer adds the contact controller's rows as more
functions (see `rows_*` below).  Never asserts anything: it prints.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drake_handover.scenario import load_scenario  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def _stats(samples_s):
    us = np.asarray(samples_s) * 1e6
    return float(np.median(us)), float(np.percentile(us, 99))


def _time(fn, n):
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


class Bench:
    """Shared set-up: a reach diagram advanced to mid-reach."""

    def __init__(self, n: int, warm_s: float = 2.0):
        from pydrake.common import RandomGenerator
        from pydrake.systems.analysis import Simulator
        from drake_handover.jobs.reach import build_reach

        self.n = n
        self.scenario = load_scenario(REPO / "scenarios" / "reach.yaml")
        self.reach = build_reach(self.scenario)
        sim = Simulator(self.reach.diagram)
        ctx = sim.get_mutable_context()
        self.reach.diagram.SetRandomContext(
            ctx, RandomGenerator(self.scenario.seed))
        sim.Initialize()
        sim.AdvanceTo(warm_s)
        self.root = ctx
        self.results = {}

    def sub_context(self, system):
        """A standalone copy of `system`'s context with its inputs fixed to
        their values in the running diagram."""
        sub = system.GetMyContextFromRoot(self.root)
        ctx = system.CreateDefaultContext()
        ctx.SetTimeStateAndParametersFrom(sub)
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            if port.HasValue(sub):
                value = port.Eval(sub)
                port.FixValue(ctx, value)
        return ctx


def rows_planner(b: Bench):
    planner = b.reach.planner
    ctx = b.sub_context(planner)
    x0 = ctx.get_discrete_state().Clone()

    def step():
        ctx.SetDiscreteState(x0)
        planner.EvalUniquePeriodicDiscreteUpdate(ctx)

    med, p99 = _stats(_time(step, b.n))
    b.results["planner"] = med
    return [("planner (virtual object, 1 kHz)", med, p99, "per 1 ms step")]


def rows_ik(b: Bench):
    ik = b.reach.ik
    ctx = b.sub_context(ik)
    x0 = np.array(ctx.get_discrete_state_vector().value())

    def step():
        ctx.SetDiscreteState(x0)
        ik.EvalUniquePeriodicDiscreteUpdate(ctx)

    med, p99 = _stats(_time(step, max(50, b.n // 4)))
    h = b.scenario.ik.period_s
    b.results["ik"] = med
    b.results["ik_period"] = h
    return [(f"centralised IK (QP, every {h * 1e3:g} ms)", med, p99,
             f"= {med * 1e-3 / h:.0f} us per ms amortised")]


def rows_impedance(b: Bench):
    ctrl = b.reach.impedance
    ctx = b.sub_context(ctrl)
    port = ctrl.GetInputPort("estimated_state")
    x = np.array(port.Eval(ctx))
    out = ctrl.GetOutputPort("actuation")
    fixed = port.FixValue(ctx, x)

    def step():
        fixed.GetMutableData()          # invalidates the torque cache
        out.Eval(ctx)

    med, p99 = _stats(_time(step, b.n))
    b.results["impedance"] = med
    return [("joint impedance, eq. (18) (1 kHz)", med, p99, "per 1 ms step")]


def rows_control_step(b: Bench):
    r = b.results
    if not {"planner", "ik", "impedance"} <= set(r):
        return []
    per_ms = r["planner"] + r["impedance"] + r["ik"] * 1e-3 / r["ik_period"]
    verdict = "within" if per_ms < 1000.0 else "OVER"
    return [("free-space control step, amortised", per_ms, float("nan"),
             f"{verdict} the 1 ms budget ({per_ms / 10:.0f} % of it)")]


def rows_real_time(b: Bench, duration_s: float):
    from pydrake.common import RandomGenerator
    from pydrake.systems.analysis import Simulator
    from drake_handover.jobs import world as world_mod
    from drake_handover.jobs.reach import build_reach

    def rtf(diagram, seed):
        sim = Simulator(diagram)
        ctx = sim.get_mutable_context()
        diagram.SetRandomContext(ctx, RandomGenerator(seed))
        sim.Initialize()
        t0 = time.perf_counter()
        sim.AdvanceTo(duration_s)
        return duration_s / (time.perf_counter() - t0)

    s = b.scenario
    reach_rtf = rtf(build_reach(s).diagram, s.seed)
    held = load_scenario(REPO / "scenarios" / "reach.yaml")
    held.kind = "world"
    diagram, _ = world_mod.build_world_job(held)
    held_rtf = rtf(diagram, s.seed)
    return [
        (f"reach.yaml real-time factor ({duration_s:g} s)", reach_rtf,
         float("nan"), "x real time (higher is faster)"),
        ("world, arms held (same plant)", held_rtf, float("nan"),
         "x real time"),
        ("ratio reach / held", reach_rtf / held_rtf, float("nan"),
         "cost of the free-space controllers"),
    ]


ROWS = [rows_planner, rows_ik, rows_impedance, rows_control_step]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--n", type=int, default=2000, help="timed steps")
    p.add_argument("--duration", type=float, default=3.0,
                   help="simulated seconds for the real-time factors")
    args = p.parse_args(argv)
    b = Bench(args.n)
    rows = []
    for f in ROWS:
        rows += f(b)
    rows += rows_real_time(b, args.duration)
    print(f"{'component':48s} {'median':>10s} {'p99':>10s}  note")
    print("-" * 100)
    for name, med, p99, note in rows:
        p99s = "" if np.isnan(p99) else f"{p99:10.1f}"
        unit = "" if "factor" in name or "ratio" in name or "held" in name \
            else " us"
        print(f"{name:48s} {med:10.2f} {p99s:>10s}  {unit.strip()} {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
