"""The switching: ConfidenceEstimator (eq. 8) -> selector (eq. 9 or a
baseline of eq. 2) choosing between u1 and u2.

    sw = add_switching(builder, scenario, scenario.rule,
                       system_state=..., agent_state=..., valid=...,
                       derived_noise_std=sigma, period=T,
                       u_free=u2, u_contact=u1)
    builder.Connect(sw.control, plant_actuation)

d is the size of `system_state` (1 in the paper's example, 6 for the two
pads against the two grab points).  For the hand-over (`pads_valid` given:
the mocap's per-marker flags), two things are added:

* time alignment: the pads' FK pass through a `PadHistory` that delays them
  by the latency the estimator assumes (`assumed_latency_s`:
  confidence.latency_s, or the mocap's configured latency when null), so
  that each mocap sample is compared with the pads at its own time;
* the criterion (confidence.criterion): ``per_pad`` (default) is a
  `PadConfidenceEstimator`, one window, validity and P_i per pad on the
  contact distance confidence.distance (``point``: pad - grab point,
  d = 3; ``normal_gap``: the signed gap along the pad's normal, d = 1,
  with `pad_normals` time-aligned in the same PadHistory), deciding on
  P = min_i P_i; ``joint_6d`` is the
  paper's stacked d = 6 `ConfidenceEstimator` on `valid` (both tracked).  The selector decides on the
estimator's output named like its decision input (`probability` for the
confidence rule, `measured_distance` for the distance baselines); with
`connect_decision=False` the caller routes it (the hand-over passes it
through the PhaseSupervisor's release override).  `control` is the
selector's choice of u_free / u_contact through a C++ `PortSwitch`
(`selector.add_control_switch`).  `selector` (a LeafSystem) replaces the
rule's own: it needs inputs ``u_free``, ``u_contact`` and one decision
input named like an estimator output (``probability``), and outputs
``control`` and ``mode`` (0 free, 1 contact); with a ``port_selector``
output it gets the C++ PortSwitch too.  `outputs` names the estimator's
outputs: for the per-pad estimator the slices of its `outputs` state port,
split by a C++ Demultiplexer, so that their readers make no Python call.

The noise rule (one, everywhere): confidence.noise_std when set; else
None (estimated from the window) when confidence.estimate_noise; else the
job's `derived_noise_std` from its sensors' noise.

Layer: chains.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import Demultiplexer, Multiplexer

from drake_handover.confidence.probability import (
    DISTANCES, ConfidenceParams, evidence_window, noise_std_for,
    relative_noise_std)
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.systems.confidence_estimator import ConfidenceEstimator
from drake_handover.systems.pad_confidence_estimator import (
    PAD_DIM, PadConfidenceEstimator)
from drake_handover.systems.pad_history import PadHistory
from drake_handover.systems.selector import add_control_switch, make_selector

# The largest distance of an arm's pad from its base (iiwa14 + pad, ~1.0 m):
# encoder noise (rad) times this bounds the pad position noise (m).
ARM_REACH_M = 1.0
# The pads' half-size (models/iiwa14: a 0.1 x 0.1 m pad): the radius of
# the disc the normal-gap distance takes a pad for.
PAD_RADIUS_M = 0.05
# The most samples a window may hold (confidence.window's cap).
WINDOW_CAP = 10_000


def face_radius(scenario: Scenario) -> float:
    """How far across its normal a pad's centre may be from its grab point
    (the face's centre) and still touch the face, m: half the box's
    diagonal (at least any face's half-diagonal, whichever way it is
    grabbed) plus the pad's radius."""
    return 0.5 * math.hypot(*scenario.world.box_size) + PAD_RADIUS_M


def mocap_relative_noise_std(scenario: Scenario) -> float:
    """The derived sigma~ per axis of pad - grab point (eqs. 5-6):
    relative_noise_std(system, agent) with the agent's (mocap grab point)
    sigma from the marker noise and the orientation noise times the marker
    offset, and the system's (pad FK) from the encoders' error (noise and
    quantization, robot.encoder_position_std) times the arm's reach."""
    m = scenario.mocap
    agent = math.hypot(m.noise_std, m.orientation_noise_std * m.marker_offset)
    system = scenario.robot.encoder_position_std() * ARM_REACH_M
    return relative_noise_std(system, agent)


def assumed_latency_s(scenario: Scenario) -> float:
    """The mocap latency the estimator assumes: confidence.latency_s, or
    (null) the mocap's own, round(latency_s * rate_hz) / rate_hz."""
    if scenario.confidence.latency_s is not None:
        return float(scenario.confidence.latency_s)
    m = scenario.mocap
    return round(m.latency_s * m.rate_hz) / m.rate_hz


def confidence_params(scenario: Scenario, rule, dim: int,
                      derived_noise_std: float,
                      period: float | None = None) -> ConfidenceParams:
    """The estimator's parameters: scenario.confidence's delta and gate,
    `rule`'s model (and trend window), d = dim, sigma~ by the noise rule;
    T_k = confidence.window, or more when confidence.evidence_ratio asks
    for it at this sigma~ (`confidence.evidence_window`); max_gap =
    ceil(max_age_s / period) updates (0: never stale); the staleness
    law's q = drift_std^2 period per update without a sample; delta_in =
    press_delta for the posterior on a signed d = 1 distance (the normal
    gap)."""
    c = scenario.confidence
    max_gap = 0
    if c.max_age_s > 0 and period:
        max_gap = max(1, math.ceil(c.max_age_s / period - 1e-9))
    sigma = noise_std_for(c, derived_noise_std)
    window = evidence_window(int(c.window), float(c.evidence_ratio), sigma,
                             float(c.delta))
    if window > WINDOW_CAP:
        raise ScenarioError(
            f"confidence.evidence_ratio: {c.evidence_ratio:g} needs a "
            f"window of {window} samples at sigma~ = {sigma:g} m, delta = "
            f"{c.delta:g} m; allowed: at most {WINDOW_CAP}")
    drift_var = float(c.drift_std) ** 2 * period if period else 0.0
    return ConfidenceParams(window=window, dim=dim,
                            delta=float(c.delta), model=rule.model,
                            noise_std=sigma,
                            outlier_gate=float(c.outlier_gate),
                            max_gap=max_gap,
                            trend_window=getattr(rule, "trend_window", None),
                            drift_var=drift_var,
                            # The signed distances (d = 1) only; the
                            # paper models read norms (ConfidenceParams).
                            delta_in=(float(c.press_delta)
                                      if dim == 1 and rule.model
                                      == "posterior" else 0.0))


@dataclass
class Switching:
    """What `add_switching` added."""
    estimator: object
    selector: object
    # The pads' FK history (time alignment: the positions, then with
    # normal_gap the normals); None without pads_valid.
    history: Optional[PadHistory]
    # The estimator's value the rule decides on (probability or distance).
    decision: OutputPort
    # The selector's decision input (connected unless connect_decision=False).
    decision_input: InputPort
    # The selector's mode (FREE = 0, CONTACT = 1) and applied control.
    mode: OutputPort
    control: OutputPort
    # The estimator's outputs by name: for the per-pad estimator, the
    # slices of its `outputs` state port split in C++ (reading them costs
    # no Python call); else its own output ports.
    outputs: dict = field(default_factory=dict)
    # The estimator's inputs' sources by input name (time-aligned pads).
    sources: dict = field(default_factory=dict)


def add_switching(builder: DiagramBuilder, scenario: Scenario, rule, *,
                  system_state: OutputPort, agent_state: OutputPort,
                  valid: OutputPort, derived_noise_std: float,
                  period: float, u_free: OutputPort, u_contact: OutputPort,
                  connect_decision: bool = True,
                  pads_valid: Optional[OutputPort] = None,
                  pad_normals: Optional[OutputPort] = None,
                  log_capacity: Optional[int] = None,
                  names=("confidence_estimator", "selector"),
                  selector=None) -> Switching:
    """Add the estimator and the selector of `rule` (module doc), both
    ticking every `period`; the inputs given are connected."""
    c = scenario.confidence
    history = None
    per_pad = pads_valid is not None and c.criterion == "per_pad"
    gap = per_pad and c.distance == "normal_gap"
    if gap and pad_normals is None:
        raise ScenarioError("confidence.distance: normal_gap needs the "
                            "pads' normals; allowed: point")
    dim = (DISTANCES[c.distance] if per_pad else system_state.size())
    params = confidence_params(scenario, rule, dim, derived_noise_std, period)
    if per_pad:
        estimator = PadConfidenceEstimator(
            params, period, pads=system_state.size() // PAD_DIM,
            distance=c.distance, pad_radius=PAD_RADIUS_M,
            face_radius=face_radius(scenario))
    else:
        estimator = ConfidenceEstimator(params, period)
    builder.AddNamedSystem(names[0], estimator)
    if pads_valid is not None:
        # One history of the pads' FK: the positions, and with
        # `normal_gap` the normals (time-aligned like the positions), one
        # vector through C++ (de)multiplexers.
        fk = [system_state] + ([pad_normals] if gap else [])
        sizes = [port.size() for port in fk]
        history = builder.AddNamedSystem("pad_history", PadHistory(
            sum(sizes), period, assumed_latency_s(scenario)))
        delayed = [history.get_output_port()]
        if gap:
            mux = builder.AddNamedSystem("pad_fk_mux", Multiplexer(sizes))
            demux = builder.AddNamedSystem("pad_fk_demux",
                                           Demultiplexer(sizes))
            for i, port in enumerate(fk):
                builder.Connect(port, mux.get_input_port(i))
            builder.Connect(mux.get_output_port(0), history.get_input_port())
            builder.Connect(history.get_output_port(),
                            demux.get_input_port(0))
            delayed = [demux.get_output_port(i) for i in range(len(fk))]
        else:
            builder.Connect(system_state, history.get_input_port())
        system_state = delayed[0]
        if gap:
            builder.Connect(delayed[1], estimator.GetInputPort("pad_normals"))
    builder.Connect(system_state, estimator.GetInputPort("system_state"))
    builder.Connect(agent_state, estimator.GetInputPort("agent_state"))
    builder.Connect(pads_valid if per_pad else valid,
                    estimator.GetInputPort("valid"))
    # What the estimator reads, by input name (a second estimator on the
    # same samples: chains/contact_evidence.py).
    sources = {"system_state": system_state, "agent_state": agent_state,
               "valid": pads_valid if per_pad else valid}
    if gap:
        sources["pad_normals"] = delayed[1]
    extra = {} if log_capacity is None else {"log_capacity": log_capacity}
    if selector is None:
        selector = make_selector(rule, u_free.size(), period, c.delta,
                                 **extra)
    builder.AddNamedSystem(names[1], selector)
    outputs = {estimator.get_output_port(i).get_name():
               estimator.get_output_port(i)
               for i in range(estimator.num_output_ports())}
    if per_pad:
        layout = estimator.outputs_layout()
        split = builder.AddNamedSystem(f"{names[0]}_split", Demultiplexer(
            [size for _, size in layout]))
        builder.Connect(outputs.pop("outputs"), split.get_input_port())
        outputs.update({name: split.get_output_port(i)
                        for i, (name, _) in enumerate(layout)})
    decision_input = _decision_input(selector, outputs)
    decision = outputs[decision_input.get_name()]
    if connect_decision:
        builder.Connect(decision, decision_input)
    builder.Connect(u_free, selector.GetInputPort("u_free"))
    builder.Connect(u_contact, selector.GetInputPort("u_contact"))
    control = (add_control_switch(builder, selector, u_free, u_contact)
               if selector.HasOutputPort("port_selector")
               else selector.GetOutputPort("control"))
    return Switching(estimator=estimator, selector=selector, history=history,
                     decision=decision, decision_input=decision_input,
                     mode=selector.GetOutputPort("mode"), control=control,
                     outputs=outputs, sources=sources)


def _decision_input(selector, outputs: dict) -> InputPort:
    """The selector's decision input: its own `decision_input()`, else its
    one input named like an estimator output."""
    if hasattr(selector, "decision_input"):
        return selector.decision_input()
    named = [selector.get_input_port(i) for i in
             range(selector.num_input_ports())
             if selector.get_input_port(i).get_name() in outputs]
    if len(named) != 1:
        raise ScenarioError(
            f"selector {selector.get_name()!r} has {len(named)} inputs "
            "named like an estimator output; allowed: exactly one of "
            + ", ".join(sorted(outputs)))
    return named[0]
