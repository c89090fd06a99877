"""The pure selector rules (`drake_handover.confidence.rules`): each rule's step on
hand-made sequences, and the vectorised step against a scalar loop."""

import math

import numpy as np
import numpy.testing as npt
import pytest

from drake_handover.confidence import rules
from drake_handover.errors import ScenarioError
from drake_handover.confidence.rules import CONTACT, FREE, RuleParams

PERIOD = 0.001


def _run(params, values, n=None):
    """Step through `values` ((ticks,) or (ticks, n)); (modes, state,
    switch ticks)."""
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    state = rules.initial_state(params, values.shape[1])
    modes, switches = [], []
    for k, v in enumerate(values):
        state, switched = rules.step(params, state, k * PERIOD, v)
        modes.append(state.mode.copy())
        switches.append(switched)
    return np.array(modes), state, np.array(switches)


def test_mode_values_are_named():
    assert (FREE, CONTACT) == (0, 1)


def test_hysteresis_gives_exactly_one_switch_on_a_noisy_plateau():
    # P rises to a plateau near 0.99 with noise crossing delta_p = 0.99
    # again and again but never falling to delta_p_exit = 0.5.
    rng = np.random.default_rng(3)
    p = np.concatenate([np.linspace(0.0, 0.99, 50),
                        np.clip(0.99 + 0.02 * rng.standard_normal(400),
                                0.6, 1.0)])
    crossings = np.sum(np.diff((p > 0.99).astype(int)) != 0)
    assert crossings > 50
    modes, state, switched = _run(RuleParams("confidence", 0.99, 0.5), p)
    assert state.count[0] == 1
    k = int(np.argmax(switched[:, 0]))
    assert p[k] > 0.99 and np.all(p[:k] <= 0.99)
    npt.assert_array_equal(modes[:, 0], (np.arange(p.size) >= k).astype(int))
    # Without hysteresis (exit = entry) the same plateau chatters.
    _, chatter, _ = _run(RuleParams("confidence", 0.99), p)
    assert chatter.count[0] == crossings


def test_dwell_holds_a_switch_back_and_counts_keep_running():
    params = RuleParams("threshold", delta=0.02, min_dwell_s=0.003)
    d = [0.01, 0.03, 0.03, 0.03, 0.03, 0.01, 0.01]
    modes, state, _ = _run(params, d)
    # Enter at 0, the exit waits until 3 ms later, the re-entry until 6 ms.
    assert modes[:, 0].tolist() == [1, 1, 1, 0, 0, 0, 1]
    npt.assert_allclose(state.since, [0.006])
    # Debounce memory runs while the dwell holds the mode.
    params = RuleParams("debounce", delta=0.02, samples=2, min_dwell_s=0.004)
    modes, state, _ = _run(params, [0.01, 0.01, 0.03, 0.03, 0.03, 0.03])
    assert modes[:, 0].tolist() == [0, 1, 1, 1, 1, 0]
    assert state.outside[0] == 4


def test_debounce_count_resets_on_an_invalid_sample():
    params = RuleParams("debounce", delta=0.02, samples=3)
    nan = math.nan
    modes, state, _ = _run(params, [0.01, 0.01, nan, 0.01, 0.01, 0.01])
    assert modes[:, 0].tolist() == [0, 0, 0, 0, 0, 1]
    inside, outside = rules.debounce_counts(np.array([5]), np.array([2]),
                                            np.array([nan]), 0.02)
    assert (inside[0], outside[0]) == (0, 0)


def test_moving_average_skips_invalid_samples():
    params = RuleParams("moving_average", delta=0.02, samples=2)
    modes, state, _ = _run(params, [math.nan, 0.01, math.nan, 0.05, 0.01])
    # Means over the last two valid: -, -, -, 0.03, 0.03.
    assert modes[:, 0].tolist() == [0, 0, 0, 0, 0]
    assert state.filled[0] == 2
    modes, _, _ = _run(params, [0.03, 0.015, 0.01])   # 0.0225, 0.0125
    assert modes[:, 0].tolist() == [0, 0, 1]


def test_step_is_pure():
    params = RuleParams("moving_average", delta=0.02, samples=3)
    state = rules.initial_state(params, 2)
    before = {k: v.copy() for k, v in state.__dict__.items()}
    new, _ = rules.step(params, state, 0.0, np.array([0.01, 0.03]))
    for k, v in state.__dict__.items():
        npt.assert_array_equal(v, before[k])
    assert new.filled.tolist() == [1, 1]


def _scalar_step(params, s, t, v):
    """One tick of one run in plain Python (the rules, written out)."""
    mode, since, count, inside, outside, ring = s
    kind, delta, n = params.kind, params.delta, params.samples
    if kind == "confidence":
        want = int(v > params.entry_threshold) if mode == FREE else \
            int(not v <= params.exit_threshold)
    elif kind == "threshold":
        want = int(v <= delta)
    elif kind == "debounce":
        # NaN compares False both ways: it ends both runs.
        inside = inside + 1 if v <= delta else 0
        outside = outside + 1 if v > delta else 0
        want = (CONTACT if inside >= n else FREE) if mode == FREE else \
            (FREE if outside >= n else CONTACT)
    else:
        if not math.isnan(v):
            ring = (ring + [v])[-n:]
        want = int(len(ring) == n and sum(ring) / n <= delta)
    if want != mode and t - since >= params.min_dwell_s - rules.DWELL_EPS:
        mode, since, count = want, t, count + 1
    return [mode, since, count, inside, outside, ring]


@pytest.mark.parametrize("params", [
    RuleParams("confidence", 0.9, 0.4, min_dwell_s=0.002),
    RuleParams("threshold", delta=0.5),
    RuleParams("debounce", delta=0.5, samples=3, min_dwell_s=0.001),
    RuleParams("moving_average", delta=0.5, samples=4)])
def test_vectorised_step_equals_a_scalar_loop(params):
    rng = np.random.default_rng(11)
    n, ticks = 16, 300
    values = rng.uniform(0.0, 1.0, (ticks, n))
    values[rng.uniform(size=(ticks, n)) < 0.05] = math.nan
    modes, state, _ = _run(params, values)
    for i in range(n):
        s = [FREE, -math.inf, 0, 0, 0, []]
        seq = []
        for k in range(ticks):
            s = _scalar_step(params, s, k * PERIOD, values[k, i])
            seq.append(s[0])
        assert modes[:, i].tolist() == seq
        assert state.count[i] == s[2]


def test_rule_params_from_a_rule_config_and_bad_values():
    from drake_handover.scenario import RuleConfig
    rule = RuleConfig(name="d", selector="debounce", debounce_samples=4,
                      min_dwell_s=0.01)
    params = RuleParams.from_rule(rule, 0.03)
    assert (params.kind, params.samples, params.delta, params.decision) == (
        "debounce", 4, 0.03, "measured_distance")
    assert RuleParams("confidence", 0.9).exit_threshold == 0.9
    for kwargs, name in [(dict(kind="vote"), "selector"),
                         (dict(kind="confidence", entry_threshold=1.0),
                          "entry_threshold"),
                         (dict(kind="confidence", exit_threshold=0.995),
                          "exit_threshold"),
                         (dict(kind="threshold", delta=0.0), "delta"),
                         (dict(kind="debounce", samples=0), "samples"),
                         (dict(kind="threshold", min_dwell_s=-1.0),
                          "min_dwell_s")]:
        with pytest.raises(ScenarioError, match=name):
            RuleParams(**kwargs)


@pytest.mark.parametrize("dwell", [0.0, 0.004])
def test_scalar_confidence_step_equals_step(dwell):
    # The Drake selector's per-tick path (plain floats) against `step`,
    # on a noisy P around both thresholds with NaN samples.
    rng = np.random.default_rng(2)
    params = RuleParams("confidence", entry_threshold=0.99,
                        exit_threshold=0.01, min_dwell_s=dwell)
    values = rng.choice([0.0, 0.005, 0.01, 0.5, 0.99, 0.995, 1.0, np.nan],
                        size=3000)
    state = rules.initial_state(params, 1)
    mode, since, switches = FREE, -math.inf, 0
    for k, v in enumerate(values):
        t = k * PERIOD
        state, switched = rules.step(params, state, t, np.array([v]))
        new = rules.step_confidence_scalar(mode, since, t, float(v), 0.99,
                                           0.01, dwell)
        if new != mode:
            mode, since, switches = new, t, switches + 1
        assert (mode, since, switches) == (
            int(state.mode[0]), float(state.since[0]), int(state.count[0]))
    assert switches > 20
