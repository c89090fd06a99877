"""The arms' own contact evidence beside the mocap's:

    ev = add_contact_evidence(builder, world, scenario, rule, switching,
                              free, contact)
    builder.Connect(ev.decision, ...)   # instead of switching.decision

adds a `ContactObserver` (the momentum observer on the selector's applied
command, less u2's integral torque when there is one, summed at 1 kHz in
C++, and the robot's measured state; the contact controller's ArmModel
shared) ticking every 4 ms, and a `FusedConfidence` of `rule.evidence` at the mocap's
rate on the per-pad P_i (for `fused`, of its own short window,
`rule.fusion_window`, on the same time-aligned samples), the observer's
normal forces and the supervisor's phase.
Its `decision` (probability, 1) is what the selector decides on.

Layer: chains.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from pydrake.systems.framework import OutputPort

from drake_handover.chains.switching import (PAD_RADIUS_M, confidence_params,
                                             face_radius,
                                             mocap_relative_noise_std)
from drake_handover.scenario import ScenarioError
from drake_handover.systems.pad_confidence_estimator import (
    DISTANCES, PadConfidenceEstimator)
from drake_handover.systems.contact_observer import (ContactObserver,
                                                     add_torque_integral)
from drake_handover.systems.fused_confidence import (FusedConfidence,
                                                     FusionParams)

#: The observer's period, s: every 4th tick of the plant and the
#: controllers (the torque is summed at every tick in C++).
OBSERVER_PERIOD = 0.004
#: The controllers' tick, s.
CONTROL_PERIOD = 0.001


@dataclass
class ContactEvidence:
    observer: ContactObserver
    fused: FusedConfidence
    # The value the selector decides on (1).
    decision: OutputPort
    # The observer's per-pad normal forces (2), N.
    normal_forces: OutputPort


def add_contact_evidence(builder, world, scenario, rule, switching, free,
                         contact) -> ContactEvidence:
    """See the module doc."""
    if "probabilities" not in switching.outputs:
        raise ScenarioError(f"rule.evidence: {rule.evidence!r} needs the "
                            "per-pad criterion; allowed: "
                            "confidence.criterion: per_pad")
    observer = builder.AddNamedSystem("contact_observer", ContactObserver(
        world.arms.plant, world.arms.pads, rule.observer_gain,
        OBSERVER_PERIOD, arm_model=contact.controller.arm_model,
        filter_hz=rule.force_filter_hz))
    builder.Connect(world.robot_state, observer.GetInputPort("robot_state"))
    builder.Connect(add_torque_integral(builder, switching.control,
                                        free.integral_torque,
                                        CONTROL_PERIOD),
                    observer.GetInputPort("torque_integral"))
    period = 1.0 / scenario.mocap.rate_hz
    fused = builder.AddNamedSystem("fused_confidence", FusedConfidence(
        FusionParams.from_rule(rule), period))
    probabilities = switching.outputs["probabilities"]
    if rule.evidence == "fused":
        # The fused rule's own per-pad window on the same time-aligned
        # samples (fusion_window; not sized by the evidence: that one lags
        # a closing pad by half of its 0.25-0.56 s at 2-3 mm noise).
        c = scenario.confidence
        params = dataclasses.replace(
            confidence_params(scenario, rule, DISTANCES[c.distance],
                              mocap_relative_noise_std(scenario), period),
            window=int(rule.fusion_window))
        short = builder.AddNamedSystem(
            "fusion_window", PadConfidenceEstimator(
                params, period, pads=2, distance=c.distance,
                pad_radius=PAD_RADIUS_M, face_radius=face_radius(scenario)))
        for name, port in switching.sources.items():
            builder.Connect(port, short.GetInputPort(name))
        probabilities = short.GetOutputPort("probabilities")
    builder.Connect(probabilities, fused.GetInputPort("probabilities"))
    forces = observer.GetOutputPort("normal_forces")
    builder.Connect(forces, fused.GetInputPort("normal_forces"))
    builder.Connect(free.supervisor.GetOutputPort("phase"),
                    fused.GetInputPort("phase"))
    return ContactEvidence(observer=observer, fused=fused,
                           decision=fused.GetOutputPort("probability"),
                           normal_forces=forces)
