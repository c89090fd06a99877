"""The fused per-pad confidence and the observer-only rules (issue 24):
confidence/fusion.py and systems/fused_confidence.py."""

import dataclasses
import math

import numpy as np
import pytest

from drake_handover.confidence import fusion
from drake_handover.planning.phases import Phase
from drake_handover.systems.fused_confidence import (FusedConfidence,
                                                     FusionParams,
                                                     fusion_step)
from drake_handover.scenario.sensing_config import RuleConfig

FUSED = FusionParams.from_rule(RuleConfig(evidence="fused"))


def _fused(p, forces):
    return fusion_step(FUSED, [0.0] * 5, p, forces)[1][0]


def test_logit_and_expit_are_inverse_and_bounded():
    for p in (1e-12, 0.01, 0.5, 0.99, 1 - 1e-12):
        assert fusion.expit(fusion.logit(p)) == pytest.approx(p, rel=1e-9)
    assert fusion.logit(0.0) == -fusion.LOGIT_CAP
    assert fusion.logit(1.0) == fusion.LOGIT_CAP
    assert fusion.expit(-1000.0) == 0.0 and fusion.expit(1000.0) == 1.0


def test_force_llr_is_clipped_and_saturates_at_the_contact_force():
    llr = lambda f: fusion.force_log_lr(f, 1.5, 0.3, 12.0, 5.0)  # noqa
    assert llr(0.75) == pytest.approx(0.0)
    assert llr(1.5) == llr(50.0) == 12.0        # a bump is not firmer
    assert llr(0.0) == llr(-40.0) == -5.0
    assert fusion.force_log_lr(math.nan, 1.5, 0.3, 12, 5) == 0.0


def test_both_pads_must_push_into_their_faces():
    half = [0.5, 0.5]
    assert _fused(half, [3.0, 3.0]) > 0.99
    assert _fused(half, [3.0, 0.0]) < 0.5         # one pad: not a grasp
    assert _fused(half, [-3.0, -3.0]) < 0.01      # pulling: not a grasp
    # A force on both pads outweighs a lagging mocap's "open" ...
    assert _fused([1e-30, 1e-30], [3.0, 3.0]) > 0.99
    # ... but not a mocap and a force that both say "open".
    assert _fused([1e-30, 1e-30], [0.0, 0.0]) < 1e-4
    # Without force the mocap alone enters only when it is sure.
    assert _fused([0.999, 0.999], [0.0, 0.0]) < 0.99
    assert _fused([1 - 1e-9, 1 - 1e-9], [0.0, 0.0]) > 0.99


def test_hysteresis_enters_on_both_and_leaves_on_one():
    step = lambda latched, f: fusion.hysteresis_step(latched, f, 3.0, 1.0)  # noqa
    assert not step(False, [5.0, 2.0])
    assert step(False, [5.0, 3.5])
    assert step(True, [2.0, 1.5])                 # between the levels
    assert not step(True, [5.0, 0.5])
    assert step(True, [math.nan, 0.0])            # no evidence: kept


def test_cusum_accumulates_a_mean_shift_and_resets_at_zero():
    up = down = 0.0
    for _ in range(5):
        up, down = fusion.cusum_step(up, down, 0.0, 2.0, 0.5)
    assert up == 0.0 and down > 0.0
    up, down = 0.0, 0.0
    for _ in range(3):
        up, down = fusion.cusum_step(up, down, 2.0, 2.0, 0.5)
    assert up == pytest.approx(3 * 2.0 / 0.25 * 1.0) and down == 0.0


def test_cusum_rule_needs_both_pads():
    p = dataclasses.replace(
        FusionParams.from_rule(RuleConfig(evidence="observer_cusum")),
        contact_force=2.0, noise=0.5, cusum_threshold=10.0)
    mem = [0.0] * 5
    for _ in range(10):
        mem, out = fusion_step(p, mem, [0, 0], [3.0, 0.0])
    assert out[0] == 0.0
    for _ in range(3):
        mem, out = fusion_step(p, mem, [0, 0], [3.0, 3.0])
    assert out[0] == 1.0
    for _ in range(3):
        mem, out = fusion_step(p, mem, [0, 0], [3.0, 0.0])
    assert out[0] == 0.0                          # one pad let go


@pytest.mark.parametrize("phase, entered", [
    (Phase.APPROACH, False), (Phase.CLOSING, True), (Phase.CONTACT, True),
    (Phase.RETREAT, False)])
def test_force_is_evidence_only_while_closing_or_holding(phase, entered):
    system = FusedConfidence(FUSED, 1.0 / 240)
    context = system.CreateDefaultContext()
    system.GetInputPort("probabilities").FixValue(context, [1e-30, 1e-30])
    system.GetInputPort("normal_forces").FixValue(context, [5.0, 5.0])
    system.GetInputPort("phase").FixValue(context, [float(phase)])
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(
        context))
    p = system.GetOutputPort("probability").Eval(context)[0]
    assert (p > 0.99) == entered


def test_pad_force_recovers_a_force_and_its_residual_is_orthogonal():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(3, 7))
    F = np.array([1.0, -2.0, 3.0])
    r = -J.T.dot(F) + 0.0
    est, residual = fusion.pad_force(J, r)
    np.testing.assert_allclose(est, F, atol=1e-6)
    np.testing.assert_allclose(residual, 0.0, atol=1e-6)
    extra = rng.normal(size=7)
    _, residual = fusion.pad_force(J, r + extra)
    np.testing.assert_allclose(J.dot(residual), 0.0, atol=1e-6)
