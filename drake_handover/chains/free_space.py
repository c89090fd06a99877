"""The free-space chain u2: planner -> (phase supervisor) -> centralised IK
-> joint impedance.

  VirtualObjectPlanner (eqs. 14-16) turns the mocap's grab points into
  desired pad positions, velocities and normals; optionally a
  PhaseSupervisor (the hand-over) sits between the planner and the IK and
  replaces those references while closing and retreating; the
  CentralizedIk turns the references into q_d, qd_d, qdd_d of both arms; the
  JointImpedanceController (eq. 18) tracks them: its `actuation` is u2.

    chain = add_free_space_chain(builder, world, scenario)          # reach
    chain = add_free_space_chain(builder, world, scenario,
                                 phase_params=params)               # hand-over
    builder.Connect(chain.actuation, ...)

With a supervisor, its inputs `mean_relative`, `decision` and `mode` are
left for the caller (they come from the switching); the others are wired.
The IK's optional `hold` is left for the caller too (the hand-over: the
selector's mode, so that no QP is solved while u1 drives the arms).

Layer: chains.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pydrake.multibody.tree import JacobianWrtVariable

from pydrake.systems.framework import DiagramBuilder, OutputPort

from drake_handover.control.carried_load import G
from drake_handover.chains.numerics import handover_posture
from drake_handover.scene.plant import PAD_FRAMES, make_robot_diagram
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.systems.ik import CentralizedIk
from drake_handover.systems.impedance import make_impedance_controller
from drake_handover.control.contact_params import (assumed_object_mass,
                                                   contact_friction)
from drake_handover.systems.phase_supervisor import (
    PhaseParams, PhaseSupervisor)
from drake_handover.systems.virtual_object import make_planner

_REFERENCES = ("desired_pad_positions", "desired_pad_velocities",
               "desired_pad_normals")


@dataclass
class FreeSpaceChain:
    """What `add_free_space_chain` added."""
    planner: object
    # The PhaseSupervisor, or None when the planner feeds the IK directly.
    supervisor: Optional[PhaseSupervisor]
    ik: CentralizedIk
    impedance: object
    # u2: the impedance controller's torque [tau_l, tau_r] (14).
    actuation: OutputPort
    # The impedance controller's saturation flag (1).
    saturated: OutputPort
    # With impedance.integral_gain: the integral action's torque (14) and,
    # with a supervisor, its hold input (1, the selector's mode: the
    # integral holds while u1 drives the arms); else None.
    integral_torque: Optional[OutputPort] = None
    integral_hold: Optional[object] = None


def add_centralized_ik(builder: DiagramBuilder, world, scenario: Scenario,
                       name: str = "centralized_ik") -> CentralizedIk:
    """Add the centralised IK of both arms on the world's robot model,
    centred as `scenario.ik.centering_posture` says, its `robot_state`
    connected; the caller connects the pad references."""
    return _add_ik(builder, world, scenario, name)[0]


def _add_ik(builder, world, scenario, name="centralized_ik",
            box_obstacle=False):
    """add_centralized_ik's IK and its centering posture (14); with
    `box_obstacle` (and ik.box_clearance > 0) the box is an obstacle of
    its collision constraint (its `box_pose` input to be connected)."""
    robot, instances = make_robot_diagram(
        scenario, box_obstacle and scenario.ik.box_clearance > 0)
    q0 = world.arms.q0
    ik = builder.AddNamedSystem(name, CentralizedIk(
        robot, instances, PAD_FRAMES, q0, scenario.ik))
    q_nominal = np.asarray(q0, float)
    if scenario.ik.centering_posture == "handover":
        q_nominal = handover_posture(ik, scenario, q0)
        ik.set_nominal_posture(q_nominal)
    builder.Connect(world.robot_state, ik.GetInputPort("robot_state"))
    return ik, q_nominal


def regrasp_offsets(arms, q, scenario: Scenario) -> tuple:
    """Each pad's reference offset (world, m) at which the joint impedance
    (eq. 18, tau = M K_d (q_d - q) + ...) holds the box after a safe exit:
    C_i f_i, with C_i = J_i (M K_d)^-1 J_i^T the translational compliance
    at pad i in posture q (both arms, 14), and f_i the force pad i must
    exert on the box: N n_i (n_i its +z, into the box) plus half the
    box's weight upward, N = handover.regrasp_force_safety * m g / (2 mu)
    (the least squeeze that holds the weight by friction at both pads).
    mu: `contact_friction`, m: `assumed_object_mass`."""
    plant = arms.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q, float))
    stiffness = np.tile(np.asarray(scenario.impedance.stiffness, float), 2)
    joint_stiffness = plant.CalcMassMatrix(context) * stiffness[None, :]
    mu = contact_friction(scenario.grasp, scenario.world)
    weight = assumed_object_mass(scenario.grasp, scenario.world) * G
    squeeze = scenario.handover.regrasp_force_safety * weight / (2.0 * mu)
    offsets = []
    for frame in (arms.left_pad, arms.right_pad):
        J = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, frame, np.zeros(3),
            plant.world_frame(), plant.world_frame())
        compliance = J @ np.linalg.solve(joint_stiffness, J.T)
        normal = plant.CalcRelativeTransform(
            context, plant.world_frame(), frame).rotation().matrix()[:, 2]
        force = squeeze * normal + np.array([0.0, 0.0, 0.5 * weight])
        offsets.append(tuple(float(v) for v in compliance @ force))
    return tuple(offsets)


def add_free_space_chain(builder: DiagramBuilder, world, scenario: Scenario,
                         phase_params: Optional[PhaseParams] = None
                         ) -> FreeSpaceChain:
    """Add the chain (module doc) on `world` (chains.world.World with the
    mocap wired).  `phase_params`: put a PhaseSupervisor between the planner
    and the IK (the hand-over); None: the planner drives the IK (reach)."""
    if "mocap_grab_points" not in world.ports:
        raise ScenarioError("the free-space chain needs the mocap; allowed: "
                            "a world built with add_mocap=True")
    arms = world.arms
    planner = builder.AddNamedSystem("virtual_object_planner",
                                     make_planner(arms, scenario))
    builder.Connect(world.ports["mocap_grab_points"],
                    planner.GetInputPort("grab_points"))
    builder.Connect(world.ports["mocap_valid"], planner.GetInputPort("valid"))
    builder.Connect(world.robot_state, planner.GetInputPort("robot_state"))
    references = planner
    supervisor = None
    ik, q_nominal = _add_ik(builder, world, scenario, box_obstacle=True)
    # The box the planner sees keeps the arm links off it (the pads may
    # touch it); NaN once the planner stops, after the closing.
    builder.Connect(planner.GetOutputPort("box_pose"),
                    ik.GetInputPort("box_pose"))
    if phase_params is not None:
        if scenario.handover.regrasp_force_safety > 0:
            phase_params = dataclasses.replace(
                phase_params, regrasp_offsets=regrasp_offsets(
                    arms, q_nominal, scenario))
        supervisor = builder.AddNamedSystem(
            "phase_supervisor", PhaseSupervisor(phase_params))
        for name in ("positions", "velocities", "normals"):
            builder.Connect(planner.GetOutputPort(f"desired_pad_{name}"),
                            supervisor.GetInputPort(f"planner_pad_{name}"))
        builder.Connect(world.ports["pad_positions"],
                        supervisor.GetInputPort("pad_positions"))
        builder.Connect(world.ports["pad_normals"],
                        supervisor.GetInputPort("pad_normals"))
        builder.Connect(world.ports["mocap_grab_points"],
                        supervisor.GetInputPort("grab_points"))
        builder.Connect(planner.GetOutputPort("object_estimate"),
                        supervisor.GetInputPort("object_estimate"))
        # Nothing reads the planner after the closing: it stops there.
        builder.Connect(supervisor.GetOutputPort("planner_enabled"),
                        planner.GetInputPort("enabled"))
        references = supervisor
    for name in _REFERENCES:
        builder.Connect(references.GetOutputPort(name), ik.GetInputPort(name))
    integral = any(k > 0 for k in scenario.impedance.integral_gain)
    impedance = builder.AddNamedSystem(
        "joint_impedance",
        make_impedance_controller(
            arms.plant, scenario.impedance,
            integral_hold=integral and phase_params is not None))
    builder.Connect(world.robot_state,
                    impedance.GetInputPort("estimated_state"))
    builder.Connect(ik.GetOutputPort("desired_state"),
                    impedance.GetInputPort("desired_state"))
    builder.Connect(ik.GetOutputPort("desired_acceleration"),
                    impedance.GetInputPort("desired_acceleration"))
    return FreeSpaceChain(planner=planner, supervisor=supervisor, ik=ik,
                          impedance=impedance,
                          actuation=impedance.GetOutputPort("actuation"),
                          saturated=impedance.GetOutputPort("saturated"),
                          integral_torque=(impedance.GetOutputPort(
                              "integral_torque") if integral else None),
                          integral_hold=(impedance.GetInputPort(
                              "integral_hold") if integral
                              and phase_params is not None else None))
