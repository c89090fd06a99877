"""Evaluate one block on its own context with FixValue: the
ConfidenceEstimator of eq. (8).

    python examples/one_block.py

Fixes the estimator's inputs (pad and grab point 0.5 mm apart, then 5 mm
apart, the mocap valid), runs its periodic update as the simulator would,
and reads P(distance <= delta) from its output port.  No plant, no
diagram: the way each block is tested (tests/test_*.py).
"""

import numpy as np

from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.systems.confidence_estimator import ConfidenceEstimator


def probability_after(estimator, offset_m, samples, noise_std, rng):
    context = estimator.CreateDefaultContext()
    estimator.GetInputPort("valid").FixValue(context, [1.0])
    estimator.GetInputPort("agent_state").FixValue(context, [0.0, 0.0, 0.0])
    for _ in range(samples):
        pad = [offset_m, 0.0, 0.0] + rng.normal(0.0, noise_std, 3)
        estimator.GetInputPort("system_state").FixValue(context, pad)
        # The periodic update, as the simulator runs it at each tick.
        update = estimator.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(update)
    return estimator.GetOutputPort("probability").Eval(context)[0]


def main():
    noise_std, delta = 0.001, 0.0014
    params = ConfidenceParams(window=15, dim=3, delta=delta,
                              model="posterior", noise_std=noise_std)
    estimator = ConfidenceEstimator(params, period=1.0 / 240.0)
    rng = np.random.default_rng(0)
    for offset in (0.0005, 0.005):
        p = probability_after(estimator, offset, 30, noise_std, rng)
        print(f"pad {1000 * offset:.1f} mm from the grab point: P = {p:.4f}")


if __name__ == "__main__":
    main()
