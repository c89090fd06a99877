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

Layer: chains.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from pydrake.systems.framework import DiagramBuilder, OutputPort

from drake_handover.chains.numerics import handover_posture
from drake_handover.models import PAD_FRAMES, make_robot_diagram
from drake_handover.scenario import Scenario, ScenarioError
from drake_handover.systems.ik import CentralizedIk
from drake_handover.systems.impedance import make_impedance_controller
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


def add_centralized_ik(builder: DiagramBuilder, world, scenario: Scenario,
                       name: str = "centralized_ik") -> CentralizedIk:
    """Add the centralised IK of both arms on the world's robot model,
    centred as `scenario.ik.centering_posture` says, its `robot_state`
    connected; the caller connects the pad references."""
    robot, instances = make_robot_diagram(scenario)
    q0 = world.arms.q0
    ik = builder.AddNamedSystem(name, CentralizedIk(
        robot, instances, PAD_FRAMES, q0, scenario.ik))
    if scenario.ik.centering_posture == "handover":
        ik.set_nominal_posture(handover_posture(ik, scenario, q0))
    builder.Connect(world.robot_state, ik.GetInputPort("robot_state"))
    return ik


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
    if phase_params is not None:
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
        references = supervisor
    ik = add_centralized_ik(builder, world, scenario)
    for name in _REFERENCES:
        builder.Connect(references.GetOutputPort(name), ik.GetInputPort(name))
    impedance = builder.AddNamedSystem(
        "joint_impedance",
        make_impedance_controller(arms.plant, scenario.impedance))
    builder.Connect(world.robot_state,
                    impedance.GetInputPort("estimated_state"))
    builder.Connect(ik.GetOutputPort("desired_state"),
                    impedance.GetInputPort("desired_state"))
    builder.Connect(ik.GetOutputPort("desired_acceleration"),
                    impedance.GetInputPort("desired_acceleration"))
    return FreeSpaceChain(planner=planner, supervisor=supervisor, ik=ik,
                          impedance=impedance,
                          actuation=impedance.GetOutputPort("actuation"),
                          saturated=impedance.GetOutputPort("saturated"))
