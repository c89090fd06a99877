"""The switching: ConfidenceEstimator (eq. 8) -> selector (eq. 9 or a
baseline of eq. 2) choosing between u1 and u2.

    sw = add_switching(builder, scenario, scenario.rule,
                       system_state=..., agent_state=..., valid=...,
                       derived_noise_std=sigma, period=T,
                       u_free=u2, u_contact=u1)
    builder.Connect(sw.control, plant_actuation)

d is the size of `system_state` (1 in the paper's example, 6 for the two
pads against the two grab points).  The selector decides on the
estimator's output named like its decision input (`probability` for the
confidence rule, `measured_distance` for the distance baselines); with
`connect_decision=False` the caller routes it (the hand-over passes it
through the PhaseSupervisor's release override).

The noise rule (one, everywhere): confidence.noise_std when set; else
None (estimated from the window) when confidence.estimate_noise; else the
job's `derived_noise_std` from its sensors' noise.

Layer: chains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort

from drake_handover.confidence import (ConfidenceParams, noise_std_for,
                                       relative_noise_std)
from drake_handover.scenario import Scenario
from drake_handover.systems.confidence_estimator import ConfidenceEstimator
from drake_handover.systems.selector import make_selector

# The largest distance of an arm's pad from its base (iiwa14 + pad, ~1.0 m):
# encoder noise (rad) times this bounds the pad position noise (m).
ARM_REACH_M = 1.0


def mocap_relative_noise_std(scenario: Scenario) -> float:
    """The derived sigma~ per axis of pad - grab point (eqs. 5-6):
    relative_noise_std(system, agent) with the agent's (mocap grab point)
    sigma from the marker noise and the orientation noise times the marker
    offset, and the system's (pad FK) from the encoder noise times the
    arm's reach."""
    m = scenario.mocap
    agent = math.hypot(m.noise_std, m.orientation_noise_std * m.marker_offset)
    system = m.encoder_noise_std * ARM_REACH_M
    return relative_noise_std(system, agent)


def confidence_params(scenario: Scenario, rule, dim: int,
                      derived_noise_std: float) -> ConfidenceParams:
    """The estimator's parameters: scenario.confidence's window, delta and
    gate, `rule`'s model, d = dim, sigma~ by the noise rule."""
    c = scenario.confidence
    return ConfidenceParams(window=int(c.window), dim=dim,
                            delta=float(c.delta), model=rule.model,
                            noise_std=noise_std_for(c, derived_noise_std),
                            outlier_gate=float(c.outlier_gate))


@dataclass
class Switching:
    """What `add_switching` added."""
    estimator: ConfidenceEstimator
    selector: object
    # The estimator's value the rule decides on (probability or distance).
    decision: OutputPort
    # The selector's decision input (connected unless connect_decision=False).
    decision_input: InputPort
    # The selector's mode (FREE = 0, CONTACT = 1) and applied control.
    mode: OutputPort
    control: OutputPort


def add_switching(builder: DiagramBuilder, scenario: Scenario, rule, *,
                  system_state: OutputPort, agent_state: OutputPort,
                  valid: OutputPort, derived_noise_std: float,
                  period: float, u_free: OutputPort, u_contact: OutputPort,
                  connect_decision: bool = True,
                  log_capacity: Optional[int] = None,
                  names=("confidence_estimator", "selector")) -> Switching:
    """Add the estimator and the selector of `rule` (module doc), both
    ticking every `period`; the inputs given are connected."""
    c = scenario.confidence
    params = confidence_params(scenario, rule, system_state.size(),
                               derived_noise_std)
    estimator = builder.AddNamedSystem(names[0],
                                       ConfidenceEstimator(params, period))
    builder.Connect(system_state, estimator.GetInputPort("system_state"))
    builder.Connect(agent_state, estimator.GetInputPort("agent_state"))
    builder.Connect(valid, estimator.GetInputPort("valid"))
    extra = {} if log_capacity is None else {"log_capacity": log_capacity}
    selector = builder.AddNamedSystem(names[1], make_selector(
        rule, u_free.size(), period, c.delta, **extra))
    decision = estimator.GetOutputPort(selector.decision_input().get_name())
    if connect_decision:
        builder.Connect(decision, selector.decision_input())
    builder.Connect(u_free, selector.GetInputPort("u_free"))
    builder.Connect(u_contact, selector.GetInputPort("u_contact"))
    return Switching(estimator=estimator, selector=selector,
                     decision=decision,
                     decision_input=selector.decision_input(),
                     mode=selector.GetOutputPort("mode"),
                     control=selector.GetOutputPort("control"))
