"""Kind `paper_1d`: the paper's 1-D example (eqs. 10-11, Fig. 2) as a Drake
diagram.

    system (10):  x'   = x + u,   x(0)   = 0.1
    agent  (11):  x^e' = 0.1,     x^e(0) = 0
    u1 = -10 x + 9 x^e + 0.1   (contact law, eq. 2a / 9a)
    u2 = -2 x + x^e            (free-space law, eq. 2b / 9b)

The control laws use the TRUE states; only the switching decision sees the
measurements: a `NoisySensor` samples [x, x^e] every `sample_period_s` with
Gaussian noise (sigma on each), a `ConfidenceEstimator` (d = 1) keeps the
window of x_k - x^e_k, and a selector (`systems.selector.make_selector`:
eq. (9) with hysteresis, or an eq. (2)-style baseline; chains/switching.py)
picks u1 or u2.
Sensor, estimator and selector tick together; see `systems/selector.py` for
the resulting 2-sample latency (which `montecarlo.simulate_1d` reproduces).

Under u2 the error e = x - x^e obeys e' = -e - 0.1, e(t) = -0.1 + 0.2 e^-t,
which first reaches delta = 0.02 at t = ln(1/0.6) = 0.511 s; under u1,
e' = -9 e, so contact holds once made (docs/paper_reading.md).

`run(scenario, options)` (kind ``paper_1d``) simulates every case of
``scenario.example_1d.cases``, writes ``fig2.png`` and returns the metrics.
The runner applies ``scenario.simulator`` tightened to
INTEGRATOR_ACCURACY and a maximum step of one sample period.
Layer: jobs (composes chains and systems; runs with runner.py).
"""

from __future__ import annotations

import copy
import math
import signal
from dataclasses import dataclass, field

import numpy as np

from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import (AffineSystem, ConstantVectorSource,
                                        Demultiplexer, LogVectorOutput,
                                        Multiplexer)

from drake_handover.chains.switching import (add_switching,
                                             confidence_params as _params)
from drake_handover.confidence.probability import relative_noise_std
from drake_handover.results import ProgressLine
from drake_handover.runner import run_simulation
from drake_handover.systems.sensor import add_noisy_sensor

# The control laws of the example, u = K . [x, x^e] + c.
#: u1, the contact law (eq. 2a): -10 x + 9 x^e + 0.1.
U_CONTACT = (np.array([-10.0, 9.0]), 0.1)
#: u2, the free-space law (eq. 2b): -2 x + x^e.
U_FREE = (np.array([-2.0, 1.0]), 0.0)
#: The system's own drift of eq. (10): x' = A_SYSTEM x + u.
A_SYSTEM = 1.0

# Continuous integration: tight enough that the Drake run and the exact
# per-sample integration of `montecarlo.simulate_1d` agree to ~1e-10.
INTEGRATOR_ACCURACY = 1e-10


class ScalarLinearSystem(LeafSystem):
    """x' = a x + u, one continuous state; output ``state`` = x.

    With a = 1 it is the system of eq. (10); with a = 0 and a constant u it
    is the agent of eq. (11).
    """

    def __init__(self, a: float, x0: float):
        super().__init__()
        self._a = float(a)
        self.DeclareContinuousState(BasicVector([float(x0)]))
        self.DeclareVectorInputPort("u", 1)
        self.DeclareVectorOutputPort("state", 1, self._calc_state,
                                     prerequisites_of_calc={self.xc_ticket()})

    def _calc_state(self, context, output):
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector())

    def DoCalcTimeDerivatives(self, context, derivatives):
        x = context.get_continuous_state_vector().GetAtIndex(0)
        u = self.get_input_port(0).Eval(context)[0]
        derivatives.get_mutable_vector().SetAtIndex(0, self._a * x + u)


def _linear_law(gain: np.ndarray, constant: float) -> AffineSystem:
    """The static law u = gain . [x, x^e] + constant as a Drake AffineSystem."""
    return AffineSystem(A=np.zeros((0, 0)), B=np.zeros((0, 2)),
                        f0=np.zeros(0), C=np.zeros((1, 0)),
                        D=gain.reshape(1, 2), y0=np.array([constant]))


def confidence_params(scenario, rule, sensor_noise_std: float):
    """The estimator parameters for `rule` in the 1-D example (d = 1), by
    the noise rule (chains/switching.py) with the derived sigma~ =
    sqrt(2) * the sensor's sigma (both x and x^e carry it; eq. 5,
    docs/paper_reading.md)."""
    return _params(scenario, rule, 1,
                   relative_noise_std(sensor_noise_std, sensor_noise_std),
                   scenario.example_1d.sample_period_s)


def find_rule(scenario, name: str):
    """The RuleConfig called `name` in example_1d.rules."""
    for rule in scenario.example_1d.rules:
        if rule.name == name:
            return rule
    raise KeyError(name)


@dataclass
class Diagram1d:
    """The built 1-D diagram and the handles a run needs."""
    diagram: object
    system: ScalarLinearSystem
    agent: ScalarLinearSystem
    sensor: object
    estimator: ConfidenceEstimator
    selector: object
    # Loggers, all at the sample period: true [x, x^e], measured [x, x^e],
    # probability, measured distance, control, mode.
    loggers: dict = field(default_factory=dict)


def build_1d_diagram(scenario, rule, noise_std: float) -> Diagram1d:
    """The closed loop of eqs. (10)-(11) switched by `rule` from noisy
    measurements with standard deviation `noise_std` on x and x^e."""
    ex = scenario.example_1d
    period = ex.sample_period_s
    builder = DiagramBuilder()
    system = builder.AddNamedSystem("system", ScalarLinearSystem(A_SYSTEM,
                                                                 ex.x0))
    agent = builder.AddNamedSystem("agent", ScalarLinearSystem(0.0, ex.xe0))
    velocity = builder.AddNamedSystem(
        "agent_velocity", ConstantVectorSource([ex.agent_velocity]))
    builder.Connect(velocity.get_output_port(), agent.get_input_port(0))
    truth = builder.AddNamedSystem("true_states", Multiplexer([1, 1]))
    builder.Connect(system.get_output_port(0), truth.get_input_port(0))
    builder.Connect(agent.get_output_port(0), truth.get_input_port(1))

    u_contact = builder.AddNamedSystem("u_contact", _linear_law(*U_CONTACT))
    u_free = builder.AddNamedSystem("u_free", _linear_law(*U_FREE))
    builder.Connect(truth.get_output_port(0), u_contact.get_input_port())
    builder.Connect(truth.get_output_port(0), u_free.get_input_port())

    sensor = add_noisy_sensor(builder, 2, period, noise_std, "sensor")
    builder.Connect(truth.get_output_port(0), sensor.get_input_port(0))
    split = builder.AddNamedSystem("measured_states", Demultiplexer(2, 1))
    builder.Connect(sensor.GetOutputPort("measured"), split.get_input_port(0))

    # sigma~ derived from the sensor: both x and x^e carry noise_std.
    switching = add_switching(
        builder, scenario, rule, system_state=split.get_output_port(0),
        agent_state=split.get_output_port(1),
        valid=sensor.GetOutputPort("valid"),
        derived_noise_std=relative_noise_std(noise_std, noise_std),
        period=period, u_free=u_free.get_output_port(),
        u_contact=u_contact.get_output_port(),
        log_capacity=int(math.ceil(scenario.duration_s / period)) + 2,
        names=("estimator", "selector"))
    estimator, selector = switching.estimator, switching.selector
    builder.Connect(selector.GetOutputPort("control"),
                    system.get_input_port(0))

    loggers = {
        "true": LogVectorOutput(truth.get_output_port(0), builder, period),
        "measured": LogVectorOutput(sensor.GetOutputPort("measured"), builder,
                                    period),
        "probability": LogVectorOutput(estimator.GetOutputPort("probability"),
                                       builder, period),
        "measured_distance": LogVectorOutput(
            estimator.GetOutputPort("measured_distance"), builder, period),
        "control": LogVectorOutput(selector.GetOutputPort("control"), builder,
                                   period),
        "mode": LogVectorOutput(selector.GetOutputPort("mode"), builder,
                                period),
    }
    for name, logger in loggers.items():
        logger.set_name(f"log_{name}")
    diagram = builder.Build()
    diagram.set_name("paper_1d")
    return Diagram1d(diagram, system, agent, sensor, estimator, selector,
                     loggers)


@dataclass
class CaseResult:
    """One simulated case: the traces at the sample ticks and the metrics."""
    name: str
    rule: str
    noise_std: float
    # Tick times t_k = k * period (s), k = 0 .. N.
    t: np.ndarray
    # True x and x^e at t_k.
    x: np.ndarray
    xe: np.ndarray
    # The sample taken at t_k: x and x^e measured (NaN where none).
    x_measured: np.ndarray
    xe_measured: np.ndarray
    # Mode applied over [t_k, t_{k+1}); control at t_k^- (the law of mode
    # k-1 at the true state at t_k); P output at t_k^-.
    control: np.ndarray
    mode: np.ndarray
    probability: np.ndarray
    transitions: list
    metrics: dict
    # The runner's status of this case (runner.RunRecord.status).
    status: str = "completed"
    signal: int | None = None


def case_metrics(t: np.ndarray, true_distance: np.ndarray, transitions,
                 delta: float, period: float) -> dict:
    """The per-run metrics from a run's transitions.

    t, true_distance: at the sample ticks.  false_contacts counts entries
    into contact at a tick where the true distance is > delta;
    detection_delay_s is the first contact minus the first tick at which the
    true distance was <= delta (None when either never happened).
    """
    inside = np.nonzero(true_distance <= delta)[0]
    t_star = float(t[inside[0]]) if inside.size else None
    entries = [tr for tr in transitions if tr["to"] == 1]
    false_contacts = 0
    for tr in entries:
        k = int(round(tr["time_s"] / period))
        if true_distance[k] > delta:
            false_contacts += 1
    first = entries[0]["time_s"] if entries else None
    # Rounded to well below a tick: times are multiples of the period.
    delay = (round(first - t_star, 9)
             if (first is not None and t_star is not None) else None)
    return {"switch_count": len(transitions),
            "false_contacts": false_contacts,
            "first_contact_time_s": first,
            "true_contact_time_s": t_star,
            "detection_delay_s": delay}


def simulator_config(scenario):
    """scenario.simulator, tightened to INTEGRATOR_ACCURACY and a maximum
    step of one sample period (so the Drake run and the exact per-sample
    integration of `montecarlo.simulate_1d` agree to ~1e-10)."""
    config = copy.copy(scenario.simulator)
    config.accuracy = min(config.accuracy, INTEGRATOR_ACCURACY)
    config.max_step_size = min(config.max_step_size,
                               scenario.example_1d.sample_period_s)
    return config


def simulate_case(scenario, rule, noise_std: float, seed: int,
                  name: str = "", progress=None) -> CaseResult:
    """Build and simulate one case for scenario.duration_s (runner.py).

    progress: optional callable(t) called as the simulation advances."""
    built = build_1d_diagram(scenario, rule, noise_std)
    record = run_simulation(
        built.diagram, scenario, seed=seed, config=simulator_config(scenario),
        progress=(lambda t, extra: progress(t)) if progress else False)
    if record.error is not None:
        raise record.error
    result = _collect(scenario, built, record.context, rule, noise_std, name)
    result.status = record.status
    result.signal = record.signal
    return result


def _collect(scenario, built: Diagram1d, context, rule, noise_std,
             name) -> CaseResult:
    """Align the loggers to the sample ticks.

    A periodic publish at t_k sees the state before that tick's discrete
    updates: the true state at t_k, the sensor's sample from t_{k-1}, the
    selector's mode applied over [t_{k-1}, t_k), and the control at t_k^-
    (that mode's law at the true state at t_k).
    """
    period = scenario.example_1d.sample_period_s
    logs = {k: v.FindLog(context) for k, v in built.loggers.items()}
    t = logs["true"].sample_times()
    ticks = np.rint(t / period).astype(int)
    n = ticks[-1] + 1
    true = np.full((n, 2), np.nan)
    true[ticks] = logs["true"].data().T
    measured = np.full((n, 2), np.nan)
    control = np.full(n, np.nan)
    mode = np.full(n, np.nan)
    probability = np.full(n, np.nan)
    shifted = ticks[ticks >= 1] - 1
    meas_data = logs["measured"].data().T[ticks >= 1]
    measured[shifted] = meas_data
    control[ticks] = logs["control"].data()[0]
    mode[shifted] = logs["mode"].data()[0][ticks >= 1]
    probability[ticks] = logs["probability"].data()[0]
    sel_context = built.selector.GetMyContextFromRoot(context)
    transitions = built.selector.transitions(sel_context)
    tk = ticks.astype(float) * period
    metrics = case_metrics(tk, np.abs(true[:, 0] - true[:, 1]), transitions,
                           scenario.confidence.delta, period)
    return CaseResult(name=name, rule=rule.name, noise_std=noise_std,
                      t=np.arange(n) * period, x=true[:, 0], xe=true[:, 1],
                      x_measured=measured[:, 0], xe_measured=measured[:, 1],
                      control=control, mode=mode, probability=probability,
                      transitions=transitions, metrics=metrics)


def run(scenario, options) -> dict:
    """Kind paper_1d: every case of scenario.example_1d.cases (none: one
    case with scenario.rule), metrics per case, and out_dir/fig2.png."""
    from drake_handover.plots import plot_fig2

    ex = scenario.example_1d
    # (name, rule, noise_std) per case; no cases: the scenario's own rule.
    cases = [(c.name, find_rule(scenario, c.rule), c.noise_std)
             for c in ex.cases] or [(scenario.rule.name, scenario.rule,
                                     ex.noise_std)]
    results = []
    total = len(cases) * scenario.duration_s
    progress = ProgressLine(total, label="paper_1d", enabled=options.progress)
    status = {"status": "completed"}
    for i, (name, rule, noise_std) in enumerate(cases):
        done = i * scenario.duration_s
        results.append(simulate_case(
            scenario, rule, noise_std, scenario.seed, name,
            progress=lambda t, d=done, c=name: progress.update(
                d + t, f"case {c}")))
        if results[-1].status != "completed":
            # Interrupted: report the cases simulated so far.
            status = {"status": results[-1].status}
            if results[-1].signal is not None:
                status["signal"] = signal.Signals(results[-1].signal).name
            break
    progress.update(done + results[-1].t[-1] if results else 0.0)
    progress.done()
    out = options.out_dir
    plot_fig2(results, out / "fig2.png", delta=scenario.confidence.delta)
    metrics = []
    for r in results:
        entry = {"name": r.name, "rule": r.rule, "noise_std": r.noise_std}
        entry.update(r.metrics)
        entry["transitions"] = r.transitions
        metrics.append(entry)
    return {"cases": metrics, **status}
