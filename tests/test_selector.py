"""The hybrid selector of eq. (9) (with hysteresis and dwell) and the
baselines: ports, one update through FixValue + EvalUniquePeriodicDiscreteUpdate,
and the decision sequences a user relies on."""

import math

import numpy.testing as npt
import pytest

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from drake_handover.scenario import RuleConfig
from drake_handover.systems.selector import (DebounceSelector, HybridSelector,
                                             MovingAverageSelector,
                                             ThresholdSelector,
                                             add_control_switch, make_selector)

PERIOD = 0.001
U_FREE = [1.0, -2.0]
U_CONTACT = [5.0, 7.0]


def _context(selector):
    context = selector.CreateDefaultContext()
    n = selector.GetInputPort("u_free").size()
    selector.GetInputPort("u_free").FixValue(context, U_FREE[:n])
    selector.GetInputPort("u_contact").FixValue(context, U_CONTACT[:n])
    return context


def _tick(selector, context, value, t):
    """One periodic update at time t with decision input `value`."""
    context.SetTime(t)
    selector.decision_input().FixValue(context, [value])
    update = selector.EvalUniquePeriodicDiscreteUpdate(context)
    context.get_mutable_discrete_state().SetFrom(update)
    return selector.mode(context)


def _modes(selector, values, t0=0.0):
    context = _context(selector)
    modes = [_tick(selector, context, v, t0 + k * PERIOD)
             for k, v in enumerate(values)]
    return modes, context


@pytest.mark.parametrize("selector, decision", [
    (HybridSelector(2, PERIOD, 0.99, 0.5), "probability"),
    (ThresholdSelector(2, PERIOD, 0.02), "measured_distance"),
    (DebounceSelector(2, PERIOD, 0.02, 3), "measured_distance"),
    (MovingAverageSelector(2, PERIOD, 0.02, 3), "measured_distance"),
])
def test_ports_and_initial_outputs(selector, decision):
    assert selector.num_input_ports() == 3
    assert selector.GetInputPort("u_free").size() == 2
    assert selector.GetInputPort("u_contact").size() == 2
    assert selector.decision_input().get_name() == decision
    assert selector.GetInputPort(decision).size() == 1
    assert selector.GetOutputPort("control").size() == 2
    assert selector.GetOutputPort("mode").size() == 1
    context = _context(selector)
    # Starts free: the free-space law drives, nothing logged.
    npt.assert_array_equal(selector.GetOutputPort("control").Eval(context),
                           U_FREE)
    npt.assert_array_equal(selector.GetOutputPort("mode").Eval(context), [0])
    assert selector.transitions(context) == []
    # control does not depend on the decision input (no algebraic loop
    # through the estimator), only on the u inputs.
    assert not selector.HasDirectFeedthrough(
        selector.decision_input().get_index(),
        selector.GetOutputPort("control").get_index())


def test_hybrid_update_enters_contact_and_logs_transition():
    selector = HybridSelector(2, PERIOD, 0.99, 0.5)
    context = _context(selector)
    context.SetTime(0.25)
    selector.GetInputPort("probability").FixValue(context, [0.995])
    update = selector.EvalUniquePeriodicDiscreteUpdate(context)
    context.get_mutable_discrete_state().SetFrom(update)
    npt.assert_array_equal(selector.GetOutputPort("mode").Eval(context), [1])
    npt.assert_array_equal(selector.GetOutputPort("control").Eval(context),
                           U_CONTACT)
    assert selector.transitions(context) == [
        {"time_s": 0.25, "from": 0, "to": 1, "probability": 0.995}]
    assert selector.switch_count(context) == 1


def test_hybrid_hysteresis_holds_contact_between_thresholds():
    selector = HybridSelector(1, PERIOD, 0.99, 0.5)
    modes, context = _modes(selector, [0.5, 0.98, 0.995, 0.9, 0.51, 0.5,
                                       0.9, 0.99, 0.991])
    # Enters only above 0.99, stays until P <= 0.5, re-enters above 0.99.
    assert modes == [0, 0, 1, 1, 1, 0, 0, 0, 1]
    log = selector.transitions(context)
    npt.assert_allclose([tr["time_s"] for tr in log],
                        [2 * PERIOD, 5 * PERIOD, 8 * PERIOD])
    assert [(tr["from"], tr["to"]) for tr in log] == [(0, 1), (1, 0), (0, 1)]
    npt.assert_allclose([tr["probability"] for tr in log], [0.995, 0.5, 0.991])


def test_paper_rule_without_hysteresis_is_eq9():
    # exit == entry: u1 iff P > delta_p, the paper's rule exactly.
    selector = HybridSelector(1, PERIOD, 0.99)
    values = [0.995, 0.99, 0.991, 0.5, 0.999]
    modes, _ = _modes(selector, values)
    assert modes == [int(v > 0.99) for v in values]


def test_minimum_dwell_holds_a_switch_back():
    selector = HybridSelector(1, PERIOD, 0.99, 0.5, min_dwell_s=0.003)
    # In contact at tick 0; P collapses at tick 1 but the exit waits until
    # 3 ms after the entry.
    modes, context = _modes(selector, [0.999, 0.1, 0.1, 0.1, 0.1])
    assert modes == [1, 1, 1, 0, 0]
    npt.assert_allclose([tr["time_s"] for tr in selector.transitions(context)],
                        [0.0, 0.003])


def test_threshold_selector_is_eq2_on_the_latest_distance():
    selector = ThresholdSelector(1, PERIOD, 0.02)
    modes, context = _modes(selector, [math.nan, 0.03, 0.02, 0.019, 0.021,
                                       0.01])
    assert modes == [0, 0, 1, 1, 0, 1]
    assert selector.switch_count(context) == 3
    assert selector.transitions(context)[0]["measured_distance"] == 0.02


def test_debounce_needs_n_consecutive_samples_each_way():
    selector = DebounceSelector(1, PERIOD, 0.02, 3)
    inside, outside = 0.01, 0.03
    values = [inside, inside, outside, inside, inside, inside,   # enter at 5
              outside, outside, inside, outside, outside, outside]  # leave 11
    modes, _ = _modes(selector, values)
    assert modes == [0] * 5 + [1] * 6 + [0]


def test_moving_average_uses_the_last_n_distances():
    selector = MovingAverageSelector(1, PERIOD, 0.02, 3)
    # Means of the last 3: -, -, 0.0183, 0.025, 0.0233, 0.0133, 0.0267.
    modes, _ = _modes(selector, [0.01, 0.01, 0.035, 0.03, 0.005, 0.005, 0.07])
    assert modes == [0, 0, 1, 0, 0, 1, 0]
    # A missing sample (NaN) is skipped, not counted as a distance.
    modes, _ = _modes(MovingAverageSelector(1, PERIOD, 0.02, 2),
                      [math.nan, 0.01, math.nan, 0.01])
    assert modes == [0, 0, 0, 1]


def test_entry_threshold_is_a_numeric_parameter_settable_in_the_context():
    selector = HybridSelector(1, PERIOD, 0.99, 0.5)
    context = _context(selector)
    assert _tick(selector, context, 0.9, 0.0) == 0
    # A slider lowers delta_p in this context only.
    selector.set_thresholds(context, entry_threshold=0.8)
    assert selector.entry_threshold(context) == 0.8
    assert selector.exit_threshold(context) == 0.5
    assert _tick(selector, context, 0.9, PERIOD) == 1
    # Below the exit threshold, the exit follows the entry down.
    selector.set_thresholds(context, entry_threshold=0.3)
    assert selector.exit_threshold(context) == 0.3
    # The system's default is untouched.
    assert selector.entry_threshold(selector.CreateDefaultContext()) == 0.99
    with pytest.raises(ValueError, match=r"entry_threshold.*\(0, 1\)"):
        selector.set_thresholds(context, entry_threshold=1.5)
    with pytest.raises(ValueError, match="exit_threshold"):
        selector.set_thresholds(context, exit_threshold=0.9)


@pytest.mark.parametrize("make, match", [
    (lambda: HybridSelector(1, PERIOD, 1.5), "entry_threshold"),
    (lambda: HybridSelector(1, PERIOD, 0.9, 0.95), "exit_threshold"),
    (lambda: HybridSelector(1, 0.0, 0.9), "period"),
    (lambda: ThresholdSelector(1, PERIOD, -0.1), "delta"),
    (lambda: DebounceSelector(1, PERIOD, 0.02, 0), "samples"),
    (lambda: HybridSelector(1, PERIOD, 0.9, min_dwell_s=-1.0), "min_dwell_s"),
])
def test_bad_parameters_name_the_parameter(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_log_capacity_drops_entries_but_counts_every_switch():
    selector = ThresholdSelector(1, PERIOD, 0.02, log_capacity=2)
    _, context = _modes(selector, [0.01, 0.03, 0.01, 0.03])
    assert selector.switch_count(context) == 4
    assert len(selector.transitions(context)) == 2
    assert selector.log_overflowed(context)


def test_make_selector_builds_the_rule_of_the_scenario():
    cases = {"confidence": HybridSelector, "threshold": ThresholdSelector,
             "debounce": DebounceSelector,
             "moving_average": MovingAverageSelector}
    for name, cls in cases.items():
        rule = RuleConfig(name=name, selector=name, entry_threshold=0.95,
                          exit_threshold=0.6, min_dwell_s=0.01,
                          debounce_samples=4, moving_average_samples=5)
        selector = make_selector(rule, 3, PERIOD, 0.05)
        assert type(selector) is cls
        assert selector.GetOutputPort("control").size() == 3
    hybrid = make_selector(RuleConfig(entry_threshold=0.95, exit_threshold=0.6),
                           1, PERIOD, 0.05)
    context = hybrid.CreateDefaultContext()
    assert (hybrid.entry_threshold(context),
            hybrid.exit_threshold(context)) == (0.95, 0.6)


def test_in_a_simulator_the_mode_changes_at_the_first_tick():
    # P is constant 0.995 from t = 0: the selector enters contact at its
    # first periodic tick (t = 0) and the log survives the run.
    builder = DiagramBuilder()
    selector = builder.AddSystem(HybridSelector(1, PERIOD, 0.99, 0.5))
    for port, value in (("probability", [0.995]), ("u_free", [1.0]),
                        ("u_contact", [-1.0])):
        source = builder.AddSystem(ConstantVectorSource(value))
        builder.Connect(source.get_output_port(), selector.GetInputPort(port))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.01)
    context = selector.GetMyContextFromRoot(simulator.get_context())
    assert selector.transitions(context) == [
        {"time_s": 0.0, "from": 0, "to": 1, "probability": 0.995}]
    npt.assert_array_equal(selector.GetOutputPort("control").Eval(context),
                           [-1.0])



def test_control_switch_is_the_selectors_control_at_every_step():
    # add_control_switch (a C++ PortSwitch on port_selector) gives the
    # selector's own control, u_contact in contact and u_free else, at
    # every step, through a switch into contact and back (P 0.995 over
    # [0.004, 0.007), 0.1 else).
    from pydrake.systems.primitives import Sine, TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial
    builder = DiagramBuilder()
    selector = builder.AddSystem(HybridSelector(2, PERIOD, 0.99, 0.5))
    p = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
        [0.0, 0.004, 0.007, 1.0], [[0.1, 0.995, 0.1, 0.1]])))
    builder.Connect(p.get_output_port(), selector.decision_input())
    u = []
    for name, phase in (("u_free", 0.0), ("u_contact", 1.0)):
        u.append(builder.AddSystem(Sine([1.0, 2.0], [300.0, 500.0],
                                        [phase, phase + 0.5], 2)))
        builder.Connect(u[-1].get_output_port(0), selector.GetInputPort(name))
    control = add_control_switch(builder, selector, u[0].get_output_port(0),
                                 u[1].get_output_port(0))
    ports = [control, selector.GetOutputPort("control"),
             selector.GetOutputPort("mode"), u[0].get_output_port(0),
             u[1].get_output_port(0)]
    logs = [builder.AddSystem(VectorLogSink(port.size(), 0.0005))
            for port in ports]
    for port, log in zip(ports, logs):
        builder.Connect(port, log.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.012)
    context = simulator.get_context()
    got, ref, mode, free, contact = (log.FindLog(context).data()
                                     for log in logs)
    npt.assert_array_equal(got, ref)
    npt.assert_array_equal(got, (free * (mode == 0)) + contact * (mode == 1))
    assert set(mode[0]) == {0.0, 1.0}
    sub = selector.GetMyContextFromRoot(context)
    assert [(r["from"], r["to"]) for r in selector.transitions(sub)] == [
        (0, 1), (1, 0)]
