"""`ConfidenceEstimator`: the windowed criterion of eq. (8) as a LeafSystem.

A thin wrapper around `drake_handover.confidence.windows.ScalarWindow` (or, for
``model: trend``, `trend.ScalarTrendWindow`, the motion-compensated eq. (8)):
the window (ring buffer and running sums) lives in the system's discrete
state, one group whose named slices are `windows.state_layout` (or
`trend.trend_layout`: buf, sum_x, ..., probability, estimate).  One periodic discrete update at the sensor period
pushes the latest measured relative vector x_k - x^e_k into it (skipped when
`valid` <= 0.5 or NaN).  Every output is a slice of that state, so each one
depends on the discrete state only.
"""

from __future__ import annotations

from pydrake.systems.framework import BasicVector, LeafSystem

from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.confidence.windows import make_window
from drake_handover.errors import fail


def declare_update_and_outputs(system: LeafSystem, groups, period: float,
                               offset: float, update, ports) -> None:
    """What both estimators declare: the periodic discrete update at the
    sensor period and the vector output ports (name, size, calc), each
    depending on the window state groups only."""
    system.DeclarePeriodicDiscreteUpdateEvent(period, offset, update)
    state_only = {system.discrete_state_ticket(g) for g in groups}
    for name, size, calc in ports:
        system.DeclareVectorOutputPort(name, size, calc,
                                       prerequisites_of_calc=state_only)


def step_window(window, context, discrete_state, group: int, written: dict,
                x, valid: bool, t: float) -> None:
    """One update of the scratch `window` kept in discrete state `group`:
    load the context's state (skipped when the window itself wrote exactly
    these bytes last: one context simulated), push the sample, write the
    new state.  `written` maps group -> the bytes last written."""
    state = context.get_discrete_state(group).value()
    if state.tobytes() != written.get(group):
        window.set_state(state)
    window.update(x, valid, t)
    new = window.get_state()
    written[group] = new.tobytes()
    discrete_state.get_mutable_vector(group).SetFromVector(new)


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
            fail("period", period, "> 0")
        self._params = params
        # Scratch; the state is in the context.
        self._window, self._layout = make_window(params)
        d = params.dim
        self._system_state = self.DeclareVectorInputPort("system_state", d)
        self._agent_state = self.DeclareVectorInputPort("agent_state", d)
        self._valid = self.DeclareVectorInputPort("valid", 1)
        self._window_state = self.DeclareDiscreteState(
            self._window.get_state())
        self._written = {}
        declare_update_and_outputs(
            self, [self._window_state], period, offset, self._update,
            (("probability", 1, self._calc_probability),
             ("estimated_distance", 1, self._calc_estimate),
             ("mean_relative", d, self._calc_mean),
             ("measured_distance", 1, self._calc_measured)))

    @property
    def params(self) -> ConfidenceParams:
        return self._params

    def _update(self, context, discrete_state):
        x = self._system_state.Eval(context)
        xe = self._agent_state.Eval(context)
        valid = self._valid.Eval(context)[0] > 0.5
        step_window(self._window, context, discrete_state,
                    self._window_state, self._written, x - xe, valid,
                    context.get_time())

    def _slice(self, context, name):
        return context.get_discrete_state(self._window_state).value()[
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
