"""The contact chain u1: ProjectedInverseDynamics (eqs. 19-27) on the
robots' state, tracking a desired object state.

    contact = add_contact_chain(builder, world, scenario,
                                desired_object_state=port, armed=True)
    builder.Connect(contact.actuation, ...)

With `grasp.grip_load_coupling`, a PadWrenchObserver (the momentum
observer on u1's torque and the encoders) feeds the controller's
`observed_pad_wrenches` (grip_load.py); it reads the controller's
ArmModel (the arms' M, C v, g and J at the state, computed once a tick).

The controller's `contact_mode` input (and, armed, its `armed` input: the
supervisor's phase) are left for the caller to connect.

Layer: chains.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import Adder

from drake_handover.phases import Phase
from drake_handover.scenario import Scenario
from drake_handover.systems.pad_wrench_observer import PadWrenchObserver
from drake_handover.systems.projected_inverse_dynamics import (
    ProjectedInverseDynamics, controller_params)

#: The contact controller's period, s.
CONTROL_PERIOD = 0.001


@dataclass
class ContactChain:
    """What `add_contact_chain` added."""
    controller: ProjectedInverseDynamics
    # u1: [tau_l, tau_r] (14) (plus the bias torque, when given).
    actuation: OutputPort
    # [qp status, qp failures, saturated steps, ...] (see the controller).
    qp_status: OutputPort
    # The QP's predicted pad wrenches (12).
    predicted_wrenches: OutputPort
    # Input: the selector's mode (1).
    contact_mode: InputPort
    # Input: the phase gating the idle work (1), when armed (else None).
    armed: Optional[InputPort] = None
    # The grip-load coupling's observer, when on (else None).
    observer: Optional[PadWrenchObserver] = None


def add_contact_chain(builder: DiagramBuilder, world, scenario: Scenario,
                      desired_object_state: OutputPort,
                      start_time: float = 0.0, armed: bool = False,
                      period: float = CONTROL_PERIOD,
                      bias_torque: Optional[OutputPort] = None
                      ) -> ContactChain:
    """Add the contact controller of `scenario.grasp` on `world`'s arms,
    `robot_state` and `desired_object_state` (9) connected.  `armed`: skip
    the idle re-latching while the `armed` input (the supervisor's phase)
    is neither closing nor contact (the hand-over).  `bias_torque` (14):
    the free-space joint impedance's integral torque, held while u1 drives
    the arms, is added to u1 (docs/robot.md: it is the model's error at
    the grasp posture, which u1's own model lacks); the observer reads u1
    without it, so that its residual sees the load and not that error."""
    arms = world.arms
    params = controller_params(scenario.grasp, scenario.world, period=period,
                               start_time=start_time)
    controller = builder.AddNamedSystem(
        "projected_inverse_dynamics",
        ProjectedInverseDynamics(
            arms.plant, arms.pads, params, armed_input=armed,
            armed_values=(Phase.CLOSING, Phase.CONTACT) if armed else None))
    builder.Connect(world.robot_state,
                    controller.GetInputPort("robot_state"))
    builder.Connect(desired_object_state,
                    controller.GetInputPort("desired_object_state"))
    observer = None
    if scenario.grasp.grip_load_coupling:
        # The observer shares the controller's ArmModel: the same M, C v,
        # g and J at the same state, computed once per tick.
        observer = builder.AddNamedSystem("pad_wrench_observer",
                                          PadWrenchObserver(
            arms.plant, arms.pads, scenario.grasp.load_observer_gain, period,
            arm_model=controller.arm_model))
        builder.Connect(world.robot_state,
                        observer.GetInputPort("robot_state"))
        builder.Connect(controller.GetOutputPort("actuation"),
                        observer.GetInputPort("actuation"))
        builder.Connect(controller.GetOutputPort("qp_status"),
                        observer.GetInputPort("controller_status"))
        builder.Connect(observer.GetOutputPort("pad_wrenches"),
                        controller.GetInputPort("observed_pad_wrenches"))
    actuation = controller.GetOutputPort("actuation")
    if bias_torque is not None:
        total = builder.AddNamedSystem("contact_actuation_with_bias",
                                       Adder(2, actuation.size()))
        builder.Connect(actuation, total.get_input_port(0))
        builder.Connect(bias_torque, total.get_input_port(1))
        actuation = total.get_output_port()
    return ContactChain(
        controller=controller,
        actuation=actuation,
        qp_status=controller.GetOutputPort("qp_status"),
        predicted_wrenches=controller.GetOutputPort("predicted_wrenches"),
        contact_mode=controller.GetInputPort("contact_mode"),
        armed=controller.GetInputPort("armed") if armed else None,
        observer=observer)
