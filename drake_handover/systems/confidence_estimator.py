"""`ConfidenceEstimator`: the windowed criterion of eq. (8) as a LeafSystem.

A thin wrapper around `drake_handover.confidence.ScalarWindow`: the window
(ring buffer and running sums) lives in the system's discrete state, and one
periodic discrete update at the sensor period pushes the latest measured
relative vector x_k - x^e_k into it (skipped when `valid` <= 0.5 or NaN).
"""

from __future__ import annotations


from pydrake.systems.framework import BasicVector, LeafSystem

from drake_handover.confidence import ConfidenceParams, ScalarWindow


class ConfidenceEstimator(LeafSystem):
    """P(||x^ - x^e|| <= delta) over the last T_k valid samples, eq. (8).

    Input ports:
      system_state (d): the measured state x of the system (e.g. pad positions).
      agent_state (d): the measured state x^e of the agent (e.g. grab points).
      valid (1): > 0.5 when this sample may be used (e.g. mocap tracked).
    Output ports:
      probability (1): P of eq. (8); 0 until the window holds T_k samples.
      estimated_distance (1): the model's distance estimate (posterior:
        ||window-mean relative vector||; paper models: mean of the norms);
        NaN before the first valid sample.
      mean_relative (d): the window-mean relative vector.
      measured_distance (1): ||x - x^e|| of the latest valid sample (NaN
        before any), the input of the eq. (2) baselines.
    """

    def __init__(self, params: ConfidenceParams, period: float,
                 offset: float = 0.0):
        super().__init__()
        if not period > 0:
            raise ValueError(f"period = {period!r} is out of range; "
                             "allowed: > 0")
        self._params = params
        self._window = ScalarWindow(params)   # scratch; state is in context
        d = params.dim
        self._layout = self._window._bank._layout
        self.DeclareVectorInputPort("system_state", d)
        self.DeclareVectorInputPort("agent_state", d)
        self.DeclareVectorInputPort("valid", 1)
        initial = self._window.get_state()
        self._state_index = self.DeclareDiscreteState(initial)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)
        self.DeclareVectorOutputPort(
            "probability", 1, self._calc_probability,
            prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort(
            "estimated_distance", 1, self._calc_estimate,
            prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort(
            "mean_relative", d, self._calc_mean,
            prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort(
            "measured_distance", 1, self._calc_measured,
            prerequisites_of_calc={self.xd_ticket()})

    @property
    def params(self) -> ConfidenceParams:
        return self._params

    def _update(self, context, discrete_state):
        x = self.get_input_port(0).Eval(context)
        xe = self.get_input_port(1).Eval(context)
        valid = self.get_input_port(2).Eval(context)[0] > 0.5
        w = self._window
        w.set_state(context.get_discrete_state(self._state_index).value())
        w.update(x - xe, valid)
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(
            w.get_state())

    def _slice(self, context, name):
        return context.get_discrete_state(self._state_index).value()[
            self._layout[name]]

    def _calc_probability(self, context, output: BasicVector):
        output.SetFromVector(self._slice(context, "probability"))

    def _calc_estimate(self, context, output: BasicVector):
        output.SetFromVector(self._slice(context, "estimate"))

    def _calc_mean(self, context, output: BasicVector):
        count = self._slice(context, "count")[0]
        output.SetFromVector(self._slice(context, "sum_x") / max(count, 1.0))

    def _calc_measured(self, context, output: BasicVector):
        output.SetFromVector(self._slice(context, "last_distance"))
