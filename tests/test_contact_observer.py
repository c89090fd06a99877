"""ContactObserver (issue 24): each pad's normal force from the arms' own
momentum observer, on the controllers' model, no force sensor."""

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_handover.scenario import load_scenario
from drake_handover.scene.plant import make_arms_plant
from drake_handover.systems.arm_model import ArmModel
from drake_handover.systems.contact_observer import (ContactObserver,
                                                     add_torque_integral)


@pytest.fixture(scope="module")
def arms():
    return make_arms_plant(load_scenario("handover"))


def _held_against(arms, forces_on_box, duration=0.3, period=0.004):
    """The arms at rest at q0, commanded to hold gravity and push the box
    with `forces_on_box` (2 x 3, world) at each pad's origin; returns the
    observer's outputs after `duration`."""
    plant, pads = arms.plant, arms.pads
    model = ArmModel(plant, pads)
    n = plant.num_velocities()
    x = np.concatenate([arms.q0, np.zeros(n)])
    terms = model.terms(x)
    tau = -terms.gravity.copy()
    for i, F in enumerate(forces_on_box):
        J = terms.J_blk[6 * i + 3:6 * i + 6]
        tau += J.T.dot(F)      # the arm pushes F on the box
    builder = DiagramBuilder()
    state = builder.AddSystem(ConstantVectorSource(x))
    command = builder.AddSystem(ConstantVectorSource(tau))
    observer = builder.AddSystem(ContactObserver(plant, pads, gain=100.0,
                                                 period=period))
    builder.Connect(state.get_output_port(),
                    observer.GetInputPort("robot_state"))
    builder.Connect(add_torque_integral(builder, command.get_output_port()),
                    observer.GetInputPort("torque_integral"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    ctx = observer.GetMyContextFromRoot(simulator.get_context())
    return (observer.GetOutputPort("normal_forces").Eval(ctx),
            observer.GetOutputPort("fit_residual").Eval(ctx), terms)


def test_no_force_reads_zero(arms):
    forces, residual, _ = _held_against(arms, np.zeros((2, 3)))
    np.testing.assert_allclose(forces, 0.0, atol=1e-6)
    np.testing.assert_allclose(residual, 0.0, atol=1e-6)


def test_a_push_into_the_face_reads_its_normal_component(arms):
    model = ArmModel(arms.plant, arms.pads)
    x = np.concatenate([arms.q0, np.zeros(arms.plant.num_velocities())])
    z = model.terms(x).R_WC[:, :, 2]          # the pads' normals
    tangent = np.cross(z[0], [0.0, 0.0, 1.0])
    # Left: 5 N into the face plus 3 N along it; right: 4 N pulling out.
    F = np.stack([5.0 * z[0] + 3.0 * tangent, -4.0 * z[1]])
    forces, residual, _ = _held_against(arms, F)
    np.testing.assert_allclose(forces, [5.0, -4.0], atol=1e-3)
    np.testing.assert_allclose(residual, 0.0, atol=1e-6)


def test_a_torque_on_an_upper_joint_leaves_a_fit_residual(arms):
    # What a bump on the elbow does: torque on joints 1-3 only.  Not a pad
    # force: the force-only fit leaves part of it unexplained.
    plant, pads = arms.plant, arms.pads
    model = ArmModel(plant, pads)
    n = plant.num_velocities()
    x = np.concatenate([arms.q0, np.zeros(n)])
    tau = -model.terms(x).gravity.copy()
    tau[:3] += [0.0, 8.0, 0.0]
    builder = DiagramBuilder()
    state = builder.AddSystem(ConstantVectorSource(x))
    command = builder.AddSystem(ConstantVectorSource(tau))
    observer = builder.AddSystem(ContactObserver(plant, pads, gain=100.0))
    builder.Connect(state.get_output_port(),
                    observer.GetInputPort("robot_state"))
    builder.Connect(add_torque_integral(builder, command.get_output_port()),
                    observer.GetInputPort("torque_integral"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.3)
    ctx = observer.GetMyContextFromRoot(simulator.get_context())
    residual = observer.GetOutputPort("fit_residual").Eval(ctx)
    assert residual[0] > 0.1 and residual[1] < 1e-6


def test_gain_times_period_must_be_below_one(arms):
    with pytest.raises(ValueError, match="gain \\* period"):
        ContactObserver(arms.plant, arms.pads, gain=300.0, period=0.004)
