"""Microseconds per call of the controllers' compiled pieces against what
they replace (issue 25), warm, in a loop, on the controllers' real arms:

    python benchmarks/bench_kernels.py [--calls N] [--repeat R]

  * the arm model's terms at a new state (M, C v, gravity, the pads'
    Jacobians, bias accelerations and poses): ArmModel on Drake's plant
    (backend="drake") and on Pinocchio (the default);
  * the second mass matrix of C(q, v)^T v (coriolis_transpose);
  * the fused contact law: control/contact_law.py (numpy, LAPACK) and
    kernels/contact_law_kernel.py (C++), with their largest difference.
Prints the best of R repeats of N calls, in CPU time (the machine is
shared: CPU time does not count the time the process waits for a core,
and the best repeat is the least disturbed).  Nothing asserts these numbers.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from drake_handover.control import contact_law as numpy_law
from drake_handover.kernels import contact_law_kernel
from drake_handover.scenario import load_scenario
from drake_handover.scene.plant import make_arms_plant
from drake_handover.systems.arm_model import ArmModel


def best_us(f, calls, repeat):
    out = []
    for _ in range(repeat):
        t0 = time.process_time()
        for _ in range(calls):
            f()
        out.append((time.process_time() - t0) / calls * 1e6)
    return min(out)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--calls", type=int, default=2000)
    p.add_argument("--repeat", type=int, default=5)
    a = p.parse_args()
    arms = make_arms_plant(load_scenario("scenarios/hold.yaml"))
    rng = np.random.default_rng(0)
    xs = [np.concatenate([arms.q0 + 0.1 * rng.normal(size=14),
                          rng.normal(size=14)]) for _ in range(64)]
    print("| call | us |")
    print("|---|---|")
    for backend in ("drake", "pinocchio"):
        model = ArmModel(arms.plant, arms.pads, backend=backend)
        k = [0]

        def terms():
            k[0] += 1
            model.terms(xs[k[0] % 64])

        def ct():
            k[0] += 1
            model.coriolis_transpose(xs[k[0] % 64])
        print(f"| ArmModel.terms, {backend} | "
              f"{best_us(terms, a.calls, a.repeat):.1f} |")
        print(f"| ArmModel.terms + coriolis_transpose, {backend} | "
              f"{best_us(ct, a.calls, a.repeat):.1f} |")
    t = model.terms(xs[0])
    args = (t.M, t.H, t.J_blk, t.Jdot_v, 0.5 * (t.p_pads[0] - t.p_pads[1]),
            np.diag([0.03, 0.02, 0.03]), 1.5, xs[0][14:],
            rng.normal(size=14), np.zeros(3), np.zeros(3),
            0.01 * rng.normal(size=6), np.diag([40.0] * 3 + [1500.0] * 3),
            np.diag([2.0] * 3 + [150.0] * 3),
            np.array(([0.5] * 3 + [400.0] * 3) * 2))
    for name, law in (("numpy + LAPACK (control/contact_law.py)",
                       numpy_law.contact_law),
                      ("C++ kernel (kernels/contact_law_kernel.py)",
                       contact_law_kernel.contact_law)):
        print(f"| contact law, {name} | "
              f"{best_us(lambda: law(*args), a.calls, a.repeat):.1f} |")
    x, y = numpy_law.contact_law(*args), contact_law_kernel.contact_law(*args)
    print(f"largest |u1u difference| / |u1u|: "
          f"{np.abs(x.u1u - y.u1u).max() / np.abs(x.u1u).max():.1e}")


if __name__ == "__main__":
    main()
