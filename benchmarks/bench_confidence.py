"""Benchmark: the confidence estimator's cost per sample.

Prints a table:
  * the scalar path (`ScalarWindow`, what the Drake system runs) and the
    vectorised path (`WindowBank`, what Monte Carlo runs), in samples/s;
  * the `ConfidenceEstimator`'s overhead per step inside a `Simulator`:
    the same diagram with and without it, per simulated sample;
  * the hand-over's `PadConfidenceEstimator` (scenarios/handover.yaml's
    criterion: per pad, normal gap, gate, staleness law) per mocap sample,
    in CPU us: its periodic update on its own context, on inputs of pads
    closing onto their faces with 20 % wrong samples and 30 % dropouts.

Usage: python benchmarks/bench_confidence.py [--quick]
"""

import argparse
import math
import platform
import time

import numpy as np

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, ZeroOrderHold

from drake_handover.chains.switching import (PAD_RADIUS_M, confidence_params,
                                             mocap_relative_noise_std)
from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.scenario import load_scenario
from drake_handover.systems.pad_confidence_estimator import (
    PadConfidenceEstimator)
from drake_handover.confidence.windows import ScalarWindow, WindowBank
from drake_handover.systems.confidence_estimator import ConfidenceEstimator


def _rate(fn, samples):
    t0 = time.perf_counter()
    fn()
    return samples / (time.perf_counter() - t0)


def bench_numerics(T, d, model, steps, n_bank):
    p = ConfidenceParams(window=T, dim=d, delta=0.02, model=model,
                         noise_std=0.002)
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 0.002, (steps, d))
    w = ScalarWindow(p)

    def scalar():
        for k in range(steps):
            w.update(x[k])

    bank = WindowBank(p, n=n_bank)
    xb = rng.normal(0.0, 0.002, (max(steps // 10, 10), n_bank, d))

    def vector():
        for k in range(len(xb)):
            bank.update(xb[k])

    return _rate(scalar, steps), _rate(vector, xb.shape[0] * n_bank)


def _diagram(with_estimator, T, d, period):
    builder = DiagramBuilder()
    src = builder.AddSystem(ConstantVectorSource(np.full(d, 0.001)))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(d)))
    ok = builder.AddSystem(ConstantVectorSource([1.0]))
    # A periodic system of the same rate, so both diagrams step equally.
    zoh = builder.AddSystem(ZeroOrderHold(period, d))
    builder.Connect(src.get_output_port(), zoh.get_input_port())
    if with_estimator:
        est = builder.AddSystem(ConfidenceEstimator(
            ConfidenceParams(window=T, dim=d, delta=0.02, noise_std=0.002),
            period))
        builder.Connect(zoh.get_output_port(), est.get_input_port(0))
        builder.Connect(zero.get_output_port(), est.get_input_port(1))
        builder.Connect(ok.get_output_port(), est.get_input_port(2))
    return builder.Build()


def bench_system(T, d, period, duration):
    times = []
    for with_estimator in (False, True):
        sim = Simulator(_diagram(with_estimator, T, d, period))
        sim.Initialize()
        t0 = time.perf_counter()
        sim.AdvanceTo(duration)
        times.append(time.perf_counter() - t0)
    steps = duration / period
    return times[0] / steps * 1e6, times[1] / steps * 1e6


def bench_pad_estimator(samples: int) -> float:
    """CPU us per update of the hand-over's per-pad estimator (module
    doc), the best of 3 passes over the same inputs."""
    from pathlib import Path
    sc = load_scenario(str(Path(__file__).resolve().parents[1] / "scenarios"
                           / "handover.yaml"))
    period = 1.0 / sc.mocap.rate_hz
    params = confidence_params(sc, sc.rule, 1, mocap_relative_noise_std(sc),
                               period)
    est = PadConfidenceEstimator(params, period, distance="normal_gap",
                                 pad_radius=PAD_RADIUS_M)
    rng = np.random.default_rng(0)
    grabs = np.array([0.6, 0.2, 0.7, 0.6, -0.2, 0.7])
    normals = np.array([0.0, -1.0, 0.0, 0.0, 1.0, 0.0])
    inputs = []
    for k in range(samples):
        off = max(0.006 * (1.0 - k / (0.5 * samples)), 0.0)
        pads = grabs - off * normals + rng.normal(0.0, 0.001, 6)
        g = grabs + rng.normal(0.0, 0.001, 6)
        wrong = rng.random(2) < 0.2
        g += np.repeat(wrong, 3) * rng.normal(0.0, 0.03, 6)
        valid = (rng.random(2) > 0.3).astype(float)
        inputs.append((pads, g, valid, normals))
    ports = [est.GetInputPort(n) for n in ("system_state", "agent_state",
                                           "valid", "pad_normals")]
    best = math.inf
    for _ in range(3):
        context = est.CreateDefaultContext()
        cpu = 0.0
        for k, values in enumerate(inputs):
            context.SetTime(k * period)
            for port, v in zip(ports, values):
                port.FixValue(context, v)
            c0 = time.process_time()
            context.SetDiscreteState(
                est.EvalUniquePeriodicDiscreteUpdate(context))
            cpu += time.process_time() - c0
        best = min(best, cpu)
    return best / samples * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer samples")
    args = ap.parse_args()
    steps = 5_000 if args.quick else 50_000
    print(f"machine: {platform.machine()} {platform.processor() or ''}, "
          f"python {platform.python_version()}")
    print("\nPer-sample update cost (samples/s)")
    print(f"{'T_k':>4} {'d':>2} {'model':<13} {'scalar':>12} "
          f"{'vectorised(n=1000)':>20} {'ratio':>7}")
    for T, d, model in [(30, 1, "posterior"), (15, 6, "posterior"),
                        (15, 6, "paper_normal"), (15, 6, "paper_chi")]:
        s, v = bench_numerics(T, d, model, steps, 1000)
        print(f"{T:>4} {d:>2} {model:<13} {s:>12,.0f} {v:>20,.0f} "
              f"{v / s:>6.0f}x")
    print("\nConfidenceEstimator inside a Simulator (us per sample)")
    print(f"{'T_k':>4} {'d':>2} {'period':>8} {'without':>9} {'with':>9} "
          f"{'overhead':>9}")
    for T, d, period in [(30, 1, 0.001), (15, 6, 1 / 240)]:
        duration = 2.0 if args.quick else 10.0
        a, b = bench_system(T, d, period, duration)
        print(f"{T:>4} {d:>2} {period:>8.5f} {a:>9.1f} {b:>9.1f} "
              f"{b - a:>9.1f}")
    n = 500 if args.quick else 3000
    print(f"\nPadConfidenceEstimator (scenarios/handover.yaml), CPU us per "
          f"update over {n} samples: {bench_pad_estimator(n):.1f}")


if __name__ == "__main__":
    main()
