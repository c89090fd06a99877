"""The contact chain u1: ProjectedInverseDynamics (eqs. 19-27) on the
robots' state, tracking a desired object state.

    contact = add_contact_chain(builder, world, scenario,
                                desired_object_state=port, armed=True)
    builder.Connect(contact.actuation, ...)

With `grasp.grip_load_coupling`, a PadWrenchObserver (the momentum
observer on u1's torque and the encoders) feeds the controller's
`observed_pad_wrenches` (grip_load.py); it reads the controller's
ArmModel (the arms' M, C v, g and J at the state, computed once a tick).

With `grasp.estimate_mass` too, a CarriedLoadEstimator on that
observer's wrenches and the desired object state feeds the controller's
`object_mass` (carried_load.py: the measured mass from the switch, the
prior `grasp.object_mass` before; the box's height from the world's
`pad_positions`, the encoders' FK); its `load_carried` output is left for
the caller (the hand-over's supervisor: the lift until carried).

The controller's `contact_mode` input (and, armed, its `armed` input: the
supervisor's phase) are left for the caller to connect.

Layer: chains.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import math

import numpy as np

from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import Adder

from drake_handover.control import carried_load
from drake_handover.planning.phases import Phase
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.systems.impedance import plant_effort_limits
from drake_handover.systems.carried_load_estimator import (
    CarriedLoadEstimator, CarriedLoadParams)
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
    # The carried-load estimator, with grasp.estimate_mass (else None).
    load_estimator: Optional[CarriedLoadEstimator] = None
    # Its load_carried output (1), for the supervisor (else None).
    load_carried: Optional[OutputPort] = None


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
            armed_values=(Phase.CLOSING, Phase.CONTACT) if armed else None,
            mass_input=scenario.grasp.estimate_mass))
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
    estimator = None
    if scenario.grasp.estimate_mass:
        estimator = builder.AddNamedSystem(
            "carried_load_estimator",
            CarriedLoadEstimator(carried_load_params(
                scenario, params, max(period, scenario.grasp.qp_period_s))))
        builder.Connect(observer.GetOutputPort("pad_wrenches"),
                        estimator.GetInputPort("observed_pad_wrenches"))
        builder.Connect(desired_object_state,
                        estimator.GetInputPort("desired_object_state"))
        builder.Connect(world.ports["pad_positions"],
                        estimator.GetInputPort("pad_positions"))
        builder.Connect(estimator.GetOutputPort("object_mass"),
                        controller.GetInputPort("object_mass"))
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
        observer=observer, load_estimator=estimator,
        load_carried=(None if estimator is None
                      else estimator.GetOutputPort("load_carried")))


def carried_load_params(scenario: Scenario, params,
                        period: float) -> CarriedLoadParams:
    """The estimator's numbers, ticking every `period`: the prior (the
    controller's object mass),
    grasp.mass_time_constant_s and release_stiffness, and m_hat's clip at
    the most the QP's squeeze holds by friction (2 mu f_max / g at the
    model's margin; `carried_load.payload_capacity`'s grasp bound)."""
    g = scenario.grasp
    mu = params.pad_limits[0].mu
    return CarriedLoadParams(
        prior_mass=params.object_mass,
        time_constant_s=g.mass_time_constant_s,
        max_mass=carried_load.squeeze_capacity(mu, g.max_normal_force),
        free_stiffness=g.release_stiffness, period=period)


def carry_capacity(arms, scenario: Scenario, q) -> tuple[float, float]:
    """The most the two arms carry, kg (`carried_load.payload_capacity`),
    as (the torque limits' bound, the squeeze's bound):
    at posture q (14, e.g. the hand-over posture) within the actuators'
    effort limits of the arms' model, the pads sharing the weight and
    squeezing it at the QP's friction grasp.friction_margin x mu (mu:
    grasp.friction, else the world's pad/box combination), each pad at most
    grasp.max_normal_force."""
    plant = arms.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q, float))
    jacobians, normals = [], []
    for frame in arms.pads:
        jacobians.append(plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, frame, np.zeros(3),
            plant.world_frame(), plant.world_frame()))
        normals.append(frame.CalcPoseInWorld(context).rotation().matrix()[
            :, 2])
    g = scenario.grasp
    # The QP's friction (margin x mu), as the controller's pad limits.
    mu = controller_params(g, scenario.world).pad_limits[0].mu
    torque = carried_load.payload_capacity(
        plant.CalcGravityGeneralizedForces(context), jacobians, normals,
        plant_effort_limits(plant), mu, math.inf)
    return torque, carried_load.squeeze_capacity(mu, g.max_normal_force)


def check_carry_capacity(arms, scenario: Scenario, q) -> float:
    """Raise ScenarioError when world.box_mass or grasp.object_mass exceeds
    `carry_capacity` at q; returns the capacity, kg."""
    torque, squeeze = carry_capacity(arms, scenario, q)
    cap = min(torque, squeeze)
    mu = controller_params(scenario.grasp, scenario.world).pad_limits[0].mu
    for path, mass in (("world.box_mass", scenario.world.box_mass),
                       ("grasp.object_mass", scenario.grasp.object_mass)):
        if mass is not None and mass > cap:
            raise ScenarioError(
                f"{path} = {mass:g} is not allowed; allowed: in (0, "
                f"{cap:.2f}] kg, what the two arms carry at the hand-over "
                f"posture (their joint torque limits: {torque:.2f} kg; the "
                f"squeeze at grasp.max_normal_force = "
                f"{scenario.grasp.max_normal_force:g} N with the QP's "
                f"friction {mu:g}: {squeeze:.2f} kg)")
    return cap
