"""Per-step cost of the contact controller, and the real-time factor of hold.yaml.

    /work/venv/bin/python benchmarks/bench_contact.py [--duration S] [--n N]

Prints one table:
  * the contact controller (projected inverse dynamics, eqs. 19-27): median
    and p99 microseconds of one whole 1 kHz step (and, on the CPU clock, of
    the steps with and without a solve of the QP of eq. (27), which runs
    every qp_period_s), of the QP solve alone and (CPU) of the grip-load
    observer's step (PadWrenchObserver),
    for the exact second-order cone (Clarabel) and the 8-facet pyramid
    (OSQP); measured on the controller's own context at robot states logged
    from a hold simulation (grasp, release, push);
  * the real-time factor of hold.yaml (headless, first S simulated seconds)
    and of the same plant (SAP, hydroelastic, 1 ms) with the arms held at the
    grasp posture by the world job's gravity hold and the person holding the
    box, in the same run, and their ratio;
  * the same step and real-time factors on the process CPU clock
    (time.process_time), steadier than the wall clock on a loaded machine.

The control budget is 1 ms per step at 1 kHz.  Row functions `rows_*` follow
bench_control.py's structure (f(bench) -> list of (name, median, p99, note))
so that script can import them.  Never asserts anything: it prints.
"""

from __future__ import annotations

import argparse
import copy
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


class ContactBench:
    """The hold scenario and how many controller steps to measure."""

    def __init__(self, n: int):
        self.scenario = load_scenario(REPO / "scenarios" / "hold.yaml")
        self.n = n


def _controller_samples(b: ContactBench, cone: str):
    """(wall s, QP solve wall s, CPU s, observer CPU s) of the last n
    controller steps of a hold run (and of the grip-load observer's steps).
    The CPU time (time.process_time around the whole periodic update) is
    steadier than the wall clock on a loaded, shared machine."""
    from drake_handover.systems.pad_wrench_observer import PadWrenchObserver
    from drake_handover.systems.projected_inverse_dynamics import (
        ProjectedInverseDynamics)
    from pydrake.systems.analysis import Simulator
    from pydrake.common import RandomGenerator
    from drake_handover.jobs import hold

    cpu, steps, solves, observer, with_qp = [], [], [], [], []
    update = ProjectedInverseDynamics._update
    observer_update = PadWrenchObserver._update

    def timed_update(self, context, discrete_state):
        n_solves = len(solves)
        t0, c0 = time.perf_counter(), time.process_time()
        update(self, context, discrete_state)
        cpu.append(time.process_time() - c0)
        steps.append(time.perf_counter() - t0)
        with_qp.append(len(solves) > n_solves)

    def timed_observer(self, context, discrete_state):
        c0 = time.process_time()
        observer_update(self, context, discrete_state)
        observer.append(time.process_time() - c0)

    sc = copy.deepcopy(b.scenario)
    sc.grasp.cone = cone
    # Long enough for n steps after the switch (grasp, lift, release).
    sc.duration_s = sc.hold.switch_time_s + b.n * 1e-3 + 0.01
    # The periodic event binds self._update at construction: patch the
    # class while building only.
    ProjectedInverseDynamics._update = timed_update
    PadWrenchObserver._update = timed_observer
    try:
        hd = hold.build_hold(sc)
    finally:
        ProjectedInverseDynamics._update = update
        PadWrenchObserver._update = observer_update
    qp = hd.controller._qp
    solve = qp.solve

    def timed_solve(*args, **kwargs):
        sol = solve(*args, **kwargs)
        solves.append(sol.solve_time_s)
        return sol

    qp.solve = timed_solve
    sim = Simulator(hd.diagram)
    ctx = sim.get_mutable_context()
    hd.diagram.SetRandomContext(ctx, RandomGenerator(sc.seed))
    sim.Initialize()
    sim.AdvanceTo(sc.duration_s)
    return (steps[-b.n:], solves[-b.n:], cpu[-b.n:], observer[-b.n:],
            with_qp[-b.n:])


def rows_contact_controller(b: ContactBench):
    rows = []
    for cone, solver in (("socp", "Clarabel"), ("pyramid", "OSQP")):
        steps, solves, cpu, observer, with_qp = _controller_samples(b, cone)
        rows.append((f"contact controller step ({cone})", *_stats(steps),
                     f"whole eq. (19)-(27) step, {len(steps)} steps in a "
                     "hold run"))
        rows.append((f"  same, CPU time ({cone})", *_stats(cpu),
                     "process CPU time of the periodic update"))
        for qp, label in ((False, "without"), (True, "with")):
            part = [c for c, q in zip(cpu, with_qp) if q == qp]
            if part:
                rows.append((f"  CPU, steps {label} a QP ({cone})",
                             *_stats(part), f"{len(part)} steps"))
        rows.append((f"  QP solve alone ({solver})", *_stats(solves),
                     "6 unknowns, 2 pads"))
        if observer:
            rows.append((f"  grip-load observer, CPU ({cone})",
                         *_stats(observer), "PadWrenchObserver's update, "
                         "the controller's ArmModel shared"))
    return rows


def rows_contact_real_time(b: ContactBench, duration_s: float):
    from pydrake.common import RandomGenerator
    from pydrake.systems.analysis import Simulator
    from drake_handover.jobs import hold
    from drake_handover.chains.numerics import grasp_posture
    from drake_handover.jobs.world import build_world_job

    sc = load_scenario(REPO / "scenarios" / "hold.yaml",
                       scenario_text=f"duration_s: {duration_s}")
    metrics, _, _ = hold.simulate(sc)
    rtf_hold = metrics["real_time_factor"]
    # The same run again, timed on the process CPU clock (simulation only).
    hd = hold.build_hold(sc)
    sim = Simulator(hd.diagram)
    hd.diagram.SetRandomContext(sim.get_mutable_context(),
                                RandomGenerator(sc.seed))
    sim.Initialize()
    c0 = time.process_time()
    sim.AdvanceTo(duration_s)
    cpu_hold = time.process_time() - c0

    # The same plant and contact model, the arms held at the grasp posture
    # by the world job's gravity hold, the person holding the box.
    q = grasp_posture(sc, sc.world.box_xyz, sc.planner.standoff)
    held = copy.deepcopy(sc)
    held.kind = "world"
    held.world.left_arm.q0 = [float(v) for v in q[:7]]
    held.world.right_arm.q0 = [float(v) for v in q[7:]]
    held.operator.handover_xyz = list(sc.world.box_xyz)
    held.operator.handover_half_extent = [0.0, 0.0, 0.0]
    diagram, _ = build_world_job(held)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.SetRandomContext(ctx, RandomGenerator(sc.seed))
    sim.Initialize()
    t0, c0 = time.perf_counter(), time.process_time()
    sim.AdvanceTo(duration_s)
    wall = time.perf_counter() - t0
    cpu_held = time.process_time() - c0
    rtf_held = duration_s / wall
    note = (f"{sc.plant.discrete_contact_approximation}, "
            f"{sc.plant.contact_model}, {sc.plant.time_step * 1e3:g} ms")
    return [
        ("real-time factor hold.yaml", rtf_hold, float("nan"),
         f"first {duration_s:g} s, headless; {note}"),
        ("real-time factor held arms", rtf_held, float("nan"),
         "same plant, gravity hold, person holds the box"),
        ("ratio hold / held arms", rtf_hold / rtf_held, float("nan"),
         "the contact controller's share of the cost"),
        ("RTF cpu hold.yaml", duration_s / cpu_hold, float("nan"),
         "sim s per process CPU s (steadier on a loaded machine)"),
        ("RTF cpu held arms", duration_s / cpu_held, float("nan"),
         "sim s per process CPU s"),
    ]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=4.0,
                        help="simulated seconds for the real-time factors")
    parser.add_argument("--n", type=int, default=1000,
                        help="controller steps measured per cone")
    args = parser.parse_args(argv)
    b = ContactBench(args.n)
    rows = rows_contact_controller(b)
    rows += rows_contact_real_time(b, args.duration)
    print(f"{'row':40s} {'median':>10s} {'p99':>10s}  note")
    for name, med, p99, note in rows:
        p99_s = "" if np.isnan(p99) else f"{p99:10.1f}"
        print(f"{name:40s} {med:10.2f} {p99_s:>10s}  {note}")
    print("(step and solve rows in microseconds, median and 99th percentile;"
          " budget 1000 us at 1 kHz)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
