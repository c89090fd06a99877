"""The per-pad criterion (issue 10, item 3): each pad its own eq. (8) with
d = 3, window, validity and P_i; the selector decides on min_i P_i."""

import math

import numpy as np
import numpy.testing as npt
import pytest

from drake_handover import rules
from drake_handover.confidence import ConfidenceParams
from drake_handover.systems.pad_confidence_estimator import (
    PadConfidenceEstimator)
from drake_handover.windows import ScalarWindow

PERIOD = 1 / 240


def _params(**kw):
    base = dict(window=5, dim=3, delta=0.0035, noise_std=0.001)
    base.update(kw)
    return ConfidenceParams(**base)


def _step(system, context, pads, grabs, valid=(1.0, 1.0)):
    system.GetInputPort("system_state").FixValue(context, pads)
    system.GetInputPort("agent_state").FixValue(context, grabs)
    system.GetInputPort("valid").FixValue(context, list(valid))
    update = system.EvalUniquePeriodicDiscreteUpdate(context)
    for i in range(update.num_groups()):
        context.SetDiscreteState(i, update.get_vector(i).value())


def test_ports():
    s = PadConfidenceEstimator(_params(), PERIOD)
    sizes = {s.get_output_port(i).get_name(): s.get_output_port(i).size()
             for i in range(s.num_output_ports())}
    assert sizes == {"probability": 1, "probabilities": 2,
                     "estimated_distance": 1, "mean_relative": 6,
                     "measured_distance": 1}
    assert s.GetInputPort("valid").size() == 2
    with pytest.raises(ValueError, match="dim"):
        PadConfidenceEstimator(_params(dim=6), PERIOD)


def test_each_pad_is_its_own_window_and_p_is_the_minimum():
    p = _params()
    s = PadConfidenceEstimator(p, PERIOD)
    c = s.CreateDefaultContext()
    refs = [ScalarWindow(p), ScalarWindow(p)]
    rng = np.random.default_rng(0)
    for k in range(40):
        # Left pad on its grab point; the right one closing from 6 mm.
        gap = max(0.006 - 0.0002 * k, 0.0)
        pads = np.r_[rng.normal(0, 0.001, 3), gap + rng.normal(0, 0.001),
                     rng.normal(0, 0.001, 2)]
        valid = (1.0, float(k % 7 != 3))      # the right marker drops out
        _step(s, c, pads, np.zeros(6), valid)
        for i, w in enumerate(refs):
            w.update(pads[3 * i:3 * i + 3], valid[i] > 0.5)
        probs = s.GetOutputPort("probabilities").Eval(c)
        npt.assert_array_equal(probs, [w.probability for w in refs])
        assert s.GetOutputPort("probability").Eval(c)[0] == min(probs)
        if k == 10:
            # The 6-D norm would be within 5 mm here; per pad, not both.
            assert probs[0] > 0.99 and probs[1] < 0.01
    assert s.GetOutputPort("probability").Eval(c)[0] > 0.99
    npt.assert_allclose(s.GetOutputPort("mean_relative").Eval(c),
                        np.r_[refs[0].mean_vector, refs[1].mean_vector])
    assert s.GetOutputPort("measured_distance").Eval(c)[0] == max(
        refs[0].measured_distance, refs[1].measured_distance)


def test_measured_distance_is_nan_until_both_pads_are_seen():
    s = PadConfidenceEstimator(_params(), PERIOD)
    c = s.CreateDefaultContext()
    _step(s, c, np.zeros(6), np.zeros(6), (1.0, 0.0))
    assert math.isnan(s.GetOutputPort("measured_distance").Eval(c)[0])


def test_enter_on_both_leave_only_on_a_confident_open_pad():
    # The selector's eq. (9) with hysteresis on min P: entry 0.99, exit 0.01.
    params = rules.RuleParams("confidence", entry_threshold=0.99,
                              exit_threshold=0.01)
    state = rules.initial_state(params)
    seq = [(1.0, 0.5), (1.0, 0.995), (0.5, 0.995), (0.02, 1.0), (0.005, 1.0)]
    modes = []
    for k, (pl, pr) in enumerate(seq):
        state, _ = rules.step(params, state, float(k), [min(pl, pr)])
        modes.append(int(state.mode[0]))
    assert modes == [rules.FREE, rules.CONTACT, rules.CONTACT, rules.CONTACT,
                     rules.FREE]
