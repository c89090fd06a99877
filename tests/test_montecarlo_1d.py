"""The vectorised 1-D Monte Carlo: seed-for-seed agreement with the Drake
diagram, agreement with an independent plain-Python re-implementation, and
the issue's reproduction numbers over 200 seeds."""

import dataclasses
import json
import math
from collections import deque
from io import StringIO

import numpy as np
import numpy.testing as npt
import pytest
from scipy import linalg, stats

from drake_handover.jobs.paper_1d import simulate_case
from drake_handover.studies.montecarlo import (TABLE_KEYS, montecarlo_1d, simulate_1d,
                                       summarize)
from drake_handover.scenario import load_scenario


@pytest.fixture(scope="module")
def scenario():
    from conftest import SCENARIOS
    return load_scenario(SCENARIOS / "paper_1d.yaml")


def _rule(scenario, name):
    return next(r for r in scenario.montecarlo_rules if r.name == name)


def _ticks(transitions, period=0.001):
    return [(round(t / period), a, b) for t, a, b, *_ in transitions]


# ---------------------------------------------------------------------------
# Seed for seed against the Drake diagram: replay the Drake run's noise.
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("rule_name, seed", [
    ("threshold", 1), ("moving_average", 2), ("posterior", 3),
    ("posterior_hysteresis", 4)])
def test_vectorised_run_matches_the_drake_diagram_seed_for_seed(
        scenario, rule_name, seed):
    short = dataclasses.replace(scenario, duration_s=1.0)
    rule = _rule(short, rule_name)
    drake = simulate_case(short, rule, 0.007, seed)
    n = 1000
    # The Drake run's measurement noise: sample k minus the truth at t_k.
    noise = np.stack([drake.x_measured - drake.x,
                      drake.xe_measured - drake.xe], axis=1)[:n]
    assert np.all(np.isfinite(noise))
    vec = simulate_1d(short, rule, noise=noise[None], noise_std=0.007,
                      keep_transitions=True, keep_traces=True)
    drake_tr = [(tr["time_s"], tr["from"], tr["to"])
                for tr in drake.transitions]
    assert vec.switch_count[0] == drake.metrics["switch_count"]
    assert _ticks(vec.transitions[0]) == _ticks(drake_tr)
    assert vec.false_contacts[0] == drake.metrics["false_contacts"]
    # The same trajectory, to the integrator's accuracy.
    npt.assert_allclose(vec.x[0], drake.x, atol=1e-8)
    npt.assert_array_equal(vec.mode[0], drake.mode[:n])


# ---------------------------------------------------------------------------
# An independent re-implementation: plain Python loop, scipy.stats
# distributions, deques, its own matrix exponentials.
# ---------------------------------------------------------------------------

def _reference_probability(model, window, T, delta, sigma):
    if len(window) < T:
        return 0.0
    w = np.array(window)
    if model == "posterior":
        m = w.mean()
        if sigma == 0:
            return float(abs(m) <= delta)
        s2 = sigma ** 2 / T
        return float(stats.ncx2.cdf(delta ** 2 / s2, 1, m ** 2 / s2))
    r = np.abs(w)
    mu, sd = r.mean(), r.std(ddof=1)
    if model == "paper_normal":
        return float(stats.norm.cdf(delta, mu, sd))
    m1 = math.sqrt(2 / math.pi)                      # E chi_1
    scale = sd / math.sqrt(1 - m1 ** 2)
    return float(stats.chi.cdf(delta, 1, loc=mu - scale * m1, scale=scale))


def _reference_run(scenario, rule, noise):
    ex, conf = scenario.example_1d, scenario.confidence
    h, T, delta = ex.sample_period_s, conf.window, conf.delta
    sigma = math.sqrt(2) * ex.noise_std
    n_ticks = round(scenario.duration_s / h)
    # z = [x, x^e, 1]; u2 = -2x + x^e, u1 = -10x + 9x^e + 0.1, x' = x + u.
    free = linalg.expm(h * np.array([[-1.0, 1.0, 0.0], [0, 0, 0.1], [0, 0, 0]]))
    contact = linalg.expm(h * np.array([[-9.0, 9.0, 0.1], [0, 0, 0.1],
                                        [0, 0, 0]]))
    z = np.array([ex.x0, ex.xe0, 1.0])
    window = deque(maxlen=T)
    distances = deque(maxlen=rule.moving_average_samples)
    p, last_d = 0.0, math.nan
    inside = outside = 0
    mode, last_switch = 0, -math.inf
    pending = None
    transitions, false_contacts = [], 0
    for k in range(n_ticks):
        t = k * h
        true_distance = abs(z[0] - z[1])
        # The selector sees the estimator's outputs from the previous tick.
        if rule.selector == "confidence":
            want = int(p > rule.entry_threshold) if mode == 0 else \
                int(not p <= rule.exit_threshold)
        elif rule.selector == "threshold":
            want = int(last_d <= delta)
        elif rule.selector == "debounce":
            if math.isnan(last_d):
                inside = outside = 0
            elif last_d <= delta:
                inside, outside = inside + 1, 0
            else:
                inside, outside = 0, outside + 1
            n = rule.debounce_samples
            want = int(inside >= n) if mode == 0 else int(not outside >= n)
        else:
            if not math.isnan(last_d):
                distances.append(last_d)
            want = int(len(distances) == distances.maxlen
                       and sum(distances) / len(distances) <= delta)
        if want != mode and t - last_switch >= rule.min_dwell_s - 1e-9:
            transitions.append((t, mode, want))
            if want == 1 and true_distance > delta:
                false_contacts += 1
            mode, last_switch = want, t
        # The estimator takes the sample of the previous tick.
        if pending is not None:
            window.append(pending)
            last_d = abs(pending)
            p = _reference_probability(rule.model, window, T, delta, sigma)
        pending = (z[0] + noise[k, 0]) - (z[1] + noise[k, 1])
        z = (contact if mode == 1 else free) @ z
    return transitions, false_contacts


@pytest.mark.parametrize("rule_name", [
    "threshold", "debounce", "moving_average", "paper_normal", "paper_chi",
    "posterior", "posterior_hysteresis"])
def test_vectorised_run_matches_an_independent_reimplementation(
        scenario, rule_name):
    short = dataclasses.replace(scenario, duration_s=1.2)
    rule = _rule(short, rule_name)
    seeds = [5, 6]
    vec = simulate_1d(short, rule, seeds=seeds, keep_transitions=True)
    for i, seed in enumerate(seeds):
        noise = np.random.default_rng(seed).standard_normal((1200, 2)) * 0.007
        ref, ref_false = _reference_run(short, rule, noise)
        assert _ticks(vec.transitions[i]) == _ticks(ref), (rule_name, seed)
        assert vec.false_contacts[i] == ref_false


# ---------------------------------------------------------------------------
# The reproduction numbers (vectorised path, 200 seeds).
# ---------------------------------------------------------------------------

def test_noisy_reproduction_over_200_seeds(scenario):
    seeds = range(200)
    eq2 = simulate_1d(scenario, _rule(scenario, "threshold"), seeds=seeds)
    eq9 = simulate_1d(scenario, _rule(scenario, "posterior_hysteresis"),
                      seeds=seeds)
    # Eq. (2) chatters: more than 50 switches in every run.
    assert eq2.switch_count.min() > 50
    # Eq. (9) with hysteresis: exactly one switch in >= 99% of the seeds,
    # a false contact in <= 1%.
    assert np.mean(eq9.switch_count == 1) >= 0.99
    assert np.mean(eq9.false_contacts > 0) <= 0.01


def test_the_winner_meets_a_small_sample_version_of_the_goal(scenario):
    # Issue 10's 1-D goal on 10^4 seeds (docs/paper_reading.md): exactly
    # one switch in >= 99.9 %, a false contact in <= 0.1 %, median delay
    # <= 40 ms.  On 300 seeds: one switch in all, no false contact, and the
    # median within 45 ms.
    r = simulate_1d(scenario, _rule(scenario, "trend_250_p9999"),
                    seeds=range(300))
    assert (r.switch_count == 1).all()
    assert (r.false_contacts == 0).all()
    assert np.median(r.detection_delay_s) <= 0.045


def test_noiseless_vectorised_runs_switch_once_per_rule(scenario):
    short = dataclasses.replace(scenario, duration_s=1.5)
    for rule in short.montecarlo_rules:
        r = simulate_1d(short, rule, seeds=[0], noise_std=0.0)
        assert r.switch_count[0] == 1, rule.name
        if rule.model == "trend" and rule.selector == "confidence":
            # Known bias, docs/paper_reading.md: on this decelerating
            # approach (e'' = 0.12 m/s^2) the line's endpoint lies
            # e'' W^2 / 12 (<= 0.9 mm at W = 300) below the truth, so the
            # noiseless trend rules (W >= 200) enter a few ms early.
            assert r.detection_delay_s[0] >= -0.005, rule.name
        else:
            assert r.false_contacts[0] == 0, rule.name


def test_summary_statistics_are_those_of_the_per_seed_numbers(scenario):
    r = simulate_1d(scenario, _rule(scenario, "posterior"), seeds=range(40))
    row = summarize("posterior", r)
    assert tuple(row) == TABLE_KEYS
    assert row["seeds"] == 40
    assert row["median_switches"] == np.median(r.switch_count)
    assert row["max_switches"] == r.switch_count.max()
    assert row["frac_one_switch"] == np.mean(r.switch_count == 1)
    delay = r.first_contact_time_s - r.true_contact_time_s
    npt.assert_allclose(row["p95_delay_s"], np.percentile(delay, 95))


def test_montecarlo_writes_json_and_table_and_workers_agree(scenario,
                                                            tmp_path):
    short = dataclasses.replace(scenario, duration_s=0.6)
    text = StringIO()
    one = montecarlo_1d(short, 6, 1, tmp_path, progress=False, stream=text)
    data = json.loads((tmp_path / "montecarlo.json").read_text())
    names = [r.name for r in short.montecarlo_rules]
    assert [r["rule"] for r in data["rules"]] == names
    for row in data["rules"]:
        assert set(TABLE_KEYS) <= set(row)
    table = text.getvalue()
    for name in names:
        assert f"| {name} |" in table
    # Two workers, seeds split in chunks of 4 + 2: the same numbers.
    two = montecarlo_1d(short, 6, 2, tmp_path, progress=False,
                        stream=StringIO(), chunk_seeds=4)
    assert one["rules"] == two["rules"]
