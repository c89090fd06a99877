"""The motion-compensated criterion as a model of eq. (8) (issue 10, item
4): `model: trend` in ConfidenceParams, the bank (vector path) and the Drake
ConfidenceEstimator (scalar path) agree."""

import numpy as np
import numpy.testing as npt
import pytest

from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.scenario import load_scenario
from drake_handover.systems.confidence_estimator import ConfidenceEstimator
from drake_handover.systems.pad_confidence_estimator import (
    PadConfidenceEstimator)
from drake_handover.confidence.trend import TrendBank, TrendParams
from drake_handover.confidence.windows import make_bank, make_window


def _params(**kw):
    base = dict(window=5, dim=2, delta=0.02, noise_std=0.005, model="trend",
                trend_window=12)
    base.update(kw)
    return ConfidenceParams(**base)


def _step(system, context, x, xe, valid):
    system.GetInputPort("system_state").FixValue(context, x)
    system.GetInputPort("agent_state").FixValue(context, xe)
    system.GetInputPort("valid").FixValue(context, valid)
    update = system.EvalUniquePeriodicDiscreteUpdate(context)
    for i in range(update.num_groups()):
        context.SetDiscreteState(i, update.get_vector(i).value())


@pytest.mark.parametrize("noise_std", [0.005, None])
def test_estimator_equals_the_bank_on_an_approach(noise_std):
    p = _params(noise_std=noise_std)
    period = 0.01
    est = ConfidenceEstimator(p, period)
    c = est.CreateDefaultContext()
    n = 3
    bank = make_bank(p, n)
    assert isinstance(bank, TrendBank) and bank.params.window == 12
    rng = np.random.default_rng(1)
    for k in range(60):
        t = k * period
        rel = np.array([0.06 - 0.1 * t, 0.01]) + rng.normal(0, 0.005, (n, 2))
        valid = rng.random(n) > 0.1
        c.SetTime(t)
        _step(est, c, rel[0], np.zeros(2), [float(valid[0])])
        bank.update(t, rel, valid)
        assert est.GetOutputPort("probability").Eval(c)[0] == pytest.approx(
            bank.probability[0], abs=1e-12)
        npt.assert_allclose(est.GetOutputPort("mean_relative").Eval(c),
                            bank.mean_vector[0], atol=1e-15)
    assert bank.probability.max() > 0.99      # it did reach contact


def test_the_trend_model_has_no_lag_on_a_ramp():
    # Noiseless approach at 0.12 m/s: the posterior's window mean lags
    # by half a window, the trend's estimate is the distance now.
    T = 30
    post = make_window(ConfidenceParams(window=T, dim=1, delta=0.02,
                                        noise_std=0.0))[0]
    trend = make_window(ConfidenceParams(window=T, dim=1, delta=0.02,
                                         noise_std=0.0, model="trend"))[0]
    for k in range(100):
        t = 1e-3 * k
        post.update([0.03 - 0.12 * t], True, t)
        trend.update([0.03 - 0.12 * t], True, t)
    now = 0.03 - 0.12 * 0.099
    assert trend.estimated_distance == pytest.approx(now, abs=1e-12)
    assert post.estimated_distance == pytest.approx(
        now + 0.12 * 1e-3 * (T - 1) / 2, abs=1e-12)


def test_per_pad_estimator_runs_the_trend_model():
    p = ConfidenceParams(window=15, dim=3, delta=0.0035, noise_std=0.001,
                         model="trend")
    est = PadConfidenceEstimator(p, 1 / 240)
    c = est.CreateDefaultContext()
    for k in range(20):
        c.SetTime(k / 240)
        _step(est, c, np.zeros(6), np.zeros(6), [1.0, 1.0])
    assert est.GetOutputPort("probability").Eval(c)[0] > 0.99


def test_held_p_before_the_window_is_full():
    bank = TrendBank(TrendParams(window=4, dim=1, delta=1.0, noise_std=0.1))
    for k in range(3):
        bank.update(float(k), [[0.0]])
        assert bank.probability[0] == 0.0
    bank.update(3.0, [[0.0]])
    assert bank.probability[0] > 0.99


def test_montecarlo_runs_the_trend_rule_and_wrong_samples():
    from drake_handover.studies.montecarlo import simulate_1d
    sc = load_scenario("scenarios/paper_1d.yaml")
    rule = sc.rule
    rule.model, rule.trend_window = "trend", 120
    res = simulate_1d(sc, rule, seeds=range(40))
    assert (res.switch_count >= 1).all()
    d = res.detection_delay_s
    assert np.median(d) < 0.040
    sc.example_1d.outlier_probability = 0.2
    sc.confidence.outlier_gate = 4.0
    rule.model = "posterior"
    res = simulate_1d(sc, rule, seeds=range(40))
    assert (res.false_contacts == 0).all() and (res.switch_count == 1).all()
    # The trend model takes the gate too (its prediction gate).
    sc.confidence.outlier_gate = 3.0
    sc.example_1d.outlier_magnitude = 0.05
    rule.model, rule.trend_window = "trend", 250
    rule.entry_threshold = 0.9999
    res = simulate_1d(sc, rule, seeds=range(40))
    assert (res.false_contacts == 0).all() and (res.switch_count == 1).all()
