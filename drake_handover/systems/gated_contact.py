"""`GatedProjectedInverseDynamics`: the contact controller u1, switched on by the selector.

`ProjectedInverseDynamics` (eqs. 19-27) activates at a fixed `start_time`
(the hold job forces its switch).  In the hand-over the switch time is not
known in advance: the confidence criterion (eq. 9) decides it.  This
subclass adds one input, ``enable`` (the selector's ``mode``): while it is
<= 0.5 the controller is idle (no QP, zero torque, which the selector does
not pass on in free mode); at the first control period with enable > 0.5
it activates exactly as the parent does at `start_time` (it latches the
object-orientation offset and the posture reference of eqs. 25-26 at the
pads' pose of that instant); when enable drops back (a commanded release,
or a baseline's exit) it goes idle again and re-latches on the next entry.
The QP failure and saturation counters accumulate over all activations.

The selector's mode is state, read here one control period after the
selector changed it: the first contact torque is applied at most one
control period (1 ms) after the switch; in that period the selector passes
this system's idle (zero) torque.  We accept the 1 ms of zero torque (the
arms' velocity changes by at most g * 1 ms = 1 cm/s) rather than run the QP
before the switch.

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from drake_handover.systems.projected_inverse_dynamics import (
    ProjectedInverseDynamics)


class GatedProjectedInverseDynamics(ProjectedInverseDynamics):
    """ProjectedInverseDynamics with an ``enable`` input (1): active while > 0.5.

    Ports: those of `ProjectedInverseDynamics` plus input ``enable`` (1).
    `params.start_time` should be 0 (the gate decides).
    """

    def __init__(self, plant, pad_frames, params, effort_limits=None):
        super().__init__(plant, pad_frames, params, effort_limits)
        self._enable = self.DeclareVectorInputPort("enable", 1)

    def _update(self, context, discrete_state) -> None:
        status = context.get_discrete_state(self._status_state).CopyToVector()
        if not self._enable.Eval(context)[0] > 0.5:
            if status[3] > 0.5:
                status[3] = 0.0
                discrete_state.set_value(self._status_state, status)
                discrete_state.set_value(self._tau_state,
                                         np.zeros(self._n))
            return
        was_idle = status[3] < 0.5
        super()._update(context, discrete_state)
        if was_idle:
            # The parent resets its counters at activation: keep them.
            new = discrete_state.get_value(self._status_state).copy()
            new[1] += status[1]
            new[2] += status[2]
            discrete_state.set_value(self._status_state, new)

    def is_active(self, context) -> bool:
        """True while the controller is switched on in `context`."""
        return bool(context.get_discrete_state(
            self._status_state).GetAtIndex(3) > 0.5)
