"""`ArmedProjectedInverseDynamics`: the contact controller u1, idle until armed.

With its `contact_mode` input connected, `ProjectedInverseDynamics`
(eqs. 19-27) runs its whole law and QP every control period, also while the
selector is in free mode, so that its torque is ready on the tick the
selector declares contact.  In the hand-over the free-space approach lasts
seconds, and that idle QP was ~45 % of the run's wall time (cProfile, 5 s of
hand-over).  This subclass adds one input, ``armed`` (> 0.5 when contact
may come soon: the PhaseSupervisor's phase, >= CLOSING); while neither
armed nor in contact it skips the update (zero torque, which the selector
does not pass on in free mode).  Once armed, it is the parent exactly.  If a
selector declares contact before the arming (a baseline deciding at the
standoff), the first contact torque comes one control period (1 ms) late,
the selector passing the idle zero torque in between.

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from drake_handover.systems.projected_inverse_dynamics import (
    ProjectedInverseDynamics)


class ArmedProjectedInverseDynamics(ProjectedInverseDynamics):
    """ProjectedInverseDynamics plus input ``armed`` (1); connect
    ``contact_mode`` too."""

    def __init__(self, plant, pad_frames, params, effort_limits=None):
        super().__init__(plant, pad_frames, params, effort_limits)
        self._armed_in = self.DeclareVectorInputPort("armed", 1)

    def _update(self, context, discrete_state) -> None:
        armed = self._armed_in.Eval(context)[0] > 0.5
        contact = self._mode_in.Eval(context)[0] > 0.5
        status = context.get_discrete_state(self._status_state)
        if not (armed or contact or status.GetAtIndex(3) > 0.5):
            if np.any(context.get_discrete_state(
                    self._tau_state).get_value() != 0.0):
                discrete_state.set_value(self._tau_state, np.zeros(self._n))
            return
        super()._update(context, discrete_state)
