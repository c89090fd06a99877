"""Swap the switching rule for your own LeafSystem.

    python examples/own_selector.py [--duration_s 9.5]

`PersistenceSelector` is a rule of our own: contact once P of eq. (8) has
stayed above `enter` for `samples` consecutive mocap samples, free again
when P drops below `leave`.  It has what the hand-over needs of a selector
(drake_handover/chains/switching.py): inputs u_free, u_contact and
probability, outputs control and mode.  `dh.build(..., selector=...)` puts
it where the scenario's rule would be; the metrics are computed as usual.
"""

import argparse

import numpy as np

from pydrake.systems.framework import LeafSystem

import drake_handover as dh


class PersistenceSelector(LeafSystem):
    """Contact after `samples` samples of P > enter; free when P < leave."""

    def __init__(self, size, period, enter=0.95, leave=0.05, samples=24):
        super().__init__()
        self._enter, self._leave, self._samples = enter, leave, samples
        self.DeclareVectorInputPort("u_free", size)
        self.DeclareVectorInputPort("u_contact", size)
        self.DeclareVectorInputPort("probability", 1)
        # State: [mode, samples above `enter` in a row].
        self._state = self.DeclareDiscreteState(2)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "mode", 1, self._calc_mode,
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})
        self.DeclareVectorOutputPort("control", size, self._calc_control)

    def _update(self, context, discrete_state):
        mode, run = context.get_discrete_state(self._state).value()
        p = self.get_input_port(2).Eval(context)[0]
        run = run + 1 if p > self._enter else 0
        if mode < 0.5 and run >= self._samples:
            mode = 1.0
        elif mode > 0.5 and p < self._leave:
            mode = 0.0
        discrete_state.set_value(self._state, [mode, run])

    def _calc_mode(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).value()
                             [:1])

    def _calc_control(self, context, output):
        contact = context.get_discrete_state(self._state).value()[0] > 0.5
        output.SetFromVector(self.get_input_port(1 if contact else 0)
                             .Eval(context))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration_s", type=float, default=None)
    args = parser.parse_args()
    scenario = dh.load_scenario("handover")
    period = 1.0 / scenario.mocap.rate_hz
    station = dh.build(scenario, selector=PersistenceSelector(14, period))
    metrics = dh.simulate(station, duration_s=args.duration_s)
    print(f"own rule: success {metrics['success']}, switch at "
          f"{metrics['switch_time_s']} s, delay "
          f"{metrics['detection_delay_s']} s, transitions "
          f"{metrics['transition_count']}")
    assert np.isfinite(metrics["sim_time_s"])


if __name__ == "__main__":
    main()
