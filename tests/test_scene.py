"""The arm, box and scene models (issue 3, parts 1 and 6)."""

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose

from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_handover.scenario import load_scenario
from drake_handover.systems.gravity_hold import GravityHold
from drake_handover.chains.station import add_world
from drake_handover.scene.plant import JOINT_NAMES, make_arms_plant, make_parser

ARM_URL = "package://drake_handover/iiwa14/iiwa14.urdf"

# The published facts of issue 3.
MASSES = [5.0, 5.76, 6.35, 3.5, 3.5, 3.5, 1.8, 1.2]
POSITION_LIMITS = [2.967, 2.094, 2.967, 2.094, 2.967, 2.094, 3.054]
VELOCITY_LIMITS = [1.4835, 1.4835, 1.7453, 1.3090, 2.2689, 2.3562, 2.3562]
EFFORT_LIMITS = [320, 320, 176, 176, 110, 40, 40]


def _single_arm():
    plant = MultibodyPlant(0.0)
    instance = make_parser(plant).AddModels(url=ARM_URL)[0]
    plant.WeldFrames(plant.world_frame(),
                     plant.GetFrameByName("iiwa_link_0", instance))
    plant.Finalize()
    return plant, instance


def _scenario(world=None, **top):
    """A world scenario without the person, the box resting on the table."""
    data = {"kind": "world", "operator": {"enabled": False},
            "world": {"box_xyz": [0.6, 0.0, 0.551], **(world or {})}, **top}
    return load_scenario(scenario_text=yaml.safe_dump(data))


def test_arm_loads_with_published_masses_limits_and_actuators():
    plant, arm = _single_arm()
    assert plant.num_positions() == 7
    assert plant.num_actuators() == 7
    assert plant.num_actuated_dofs() == 7
    masses = [plant.GetBodyByName(f"iiwa_link_{i}", arm).default_mass()
              for i in range(8)]
    assert_allclose(masses, MASSES)
    for i, name in enumerate(JOINT_NAMES):
        joint = plant.GetJointByName(name, arm)
        assert_allclose(joint.position_upper_limits(), [POSITION_LIMITS[i]],
                        atol=5e-4)
        assert_allclose(joint.position_lower_limits(), [-POSITION_LIMITS[i]],
                        atol=5e-4)
        assert_allclose(joint.velocity_upper_limits(), [VELOCITY_LIMITS[i]],
                        atol=5e-5)
        assert joint.default_damping() > 0.0
        actuator = plant.GetJointActuatorByName(name, arm)
        assert actuator.joint().name() == name
        assert actuator.effort_limit() == pytest.approx(EFFORT_LIMITS[i])
    # Published centres of mass, e.g. link 2 and link 4 (Drake's iiwa14).
    assert_allclose(plant.GetBodyByName("iiwa_link_2", arm).default_com(),
                    [0.0003, 0.059, 0.042])
    assert_allclose(plant.GetBodyByName("iiwa_link_4", arm).default_com(),
                    [0.0, 0.067, 0.034])


def test_zero_configuration_flange_is_1306_mm_above_the_base():
    plant, arm = _single_arm()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.zeros(7))
    X_WF = plant.GetFrameByName("flange", arm).CalcPoseInWorld(context)
    assert_allclose(X_WF.translation(), [0.0, 0.0, 1.306], atol=1e-9)
    # The pad's outer surface is 0.02 m beyond, its normal pointing away.
    X_WP = plant.GetFrameByName("pad_contact", arm).CalcPoseInWorld(context)
    assert_allclose(X_WP.translation(), [0.0, 0.0, 1.326], atol=1e-9)
    assert_allclose(X_WP.rotation().matrix()[:, 2], [0, 0, 1], atol=1e-9)


def test_arms_plant_state_order_and_mounts():
    scenario = _scenario()
    arms = make_arms_plant(scenario)
    plant = arms.plant
    assert plant.num_multibody_states() == 28
    assert plant.num_actuated_dofs() == 14
    assert plant.num_bodies() == 1 + 16      # world + two arms, nothing else
    context = plant.CreateDefaultContext()
    assert_allclose(plant.GetPositions(context), arms.q0)
    # [q_l, q_r]: the left arm's positions come first.
    assert_allclose(plant.GetPositions(context, arms.left),
                    scenario.world.left_arm.q0)
    X_left = arms.left_pad.CalcPoseInWorld(context)
    X_right = arms.right_pad.CalcPoseInWorld(context)
    assert X_left.translation()[1] > 0.3 and X_right.translation()[1] < -0.3
    base = plant.GetFrameByName("iiwa_link_0", arms.right).CalcPoseInWorld(
        context)
    assert_allclose(base.translation(), [0.1, -0.4, 0.0])


def test_pad_and_box_contact_properties_come_from_the_scenario():
    scenario = _scenario(dict(pad_friction=1.7, pad_hydroelastic_modulus=3.0e6,
                              box_friction=0.9, box_mass=1.2,
                              box_size=[0.25, 0.36, 0.28]))
    builder = DiagramBuilder()
    world = add_world(builder, scenario, add_operator=False, add_mocap=False)
    inspector = world.scene_graph.model_inspector()
    plant = world.plant
    for arm, pads in zip((world.left_arm, world.right_arm),
                         world.pad_geometries()):
        assert len(pads) == 1
        assert inspector.GetFrameId(pads[0]) == plant.GetBodyFrameIdOrThrow(
            plant.GetBodyByName("iiwa_link_7", arm).index())
        props = inspector.GetProximityProperties(pads[0])
        assert props.GetProperty("material", "coulomb_friction"
                                 ).static_friction() == pytest.approx(1.7)
        assert props.GetProperty("hydroelastic", "hydroelastic_modulus"
                                 ) == pytest.approx(3.0e6)
    (box_geom,) = world.box_geometries()
    props = inspector.GetProximityProperties(box_geom)
    assert props.GetProperty("material", "coulomb_friction"
                             ).dynamic_friction() == pytest.approx(0.9)
    assert world.box_body.default_mass() == pytest.approx(1.2)
    assert_allclose(inspector.GetShape(box_geom).size(), [0.25, 0.36, 0.28])


def test_box_grab_and_marker_frames():
    scenario = _scenario(mocap={"marker_offset": 0.17})
    builder = DiagramBuilder()
    world = add_world(builder, scenario, add_operator=False, add_mocap=False)
    context = world.plant.CreateDefaultContext()
    X_WB = world.box_pose(context)
    centre = X_WB.translation()
    for grab, marker, sign in ((world.grab_left, world.marker_left, 1),
                               (world.grab_right, world.marker_right, -1)):
        X_WG = grab.CalcPoseInWorld(context)
        assert_allclose(X_WG.translation(), centre + [0, sign * 0.2, 0],
                        atol=1e-12)
        assert_allclose(X_WG.rotation().matrix()[:, 2], [0, sign, 0],
                        atol=1e-12)
        X_WM = marker.CalcPoseInWorld(context)
        assert_allclose(X_WM.translation(),
                        X_WG.translation() - 0.17 * np.array([0, sign, 0]),
                        atol=1e-12)
    X_WT = world.place_target.CalcPoseInWorld(context)
    assert_allclose(X_WT.translation(), [0.68, 0.0, 0.30], atol=1e-12)


def _hold_drift(scenario, kp, kd, compensate=True, duration=2.0):
    builder = DiagramBuilder()
    world = add_world(builder, scenario, add_operator=False, add_mocap=False)
    hold = builder.AddSystem(GravityHold(world.arms.plant, world.arms.q0,
                                         kp=kp, kd=kd))
    builder.Connect(world.robot_state, hold.get_input_port())
    if compensate:
        builder.Connect(hold.get_output_port(), world.robot_actuation)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    if not compensate:
        world.robot_actuation.FixValue(
            diagram.GetMutableSubsystemContext(
                diagram.GetSubsystemByName("robot_actuation"), context),
            np.zeros(14))
    simulator.AdvanceTo(duration)
    plant_context = world.plant.GetMyContextFromRoot(context)
    return np.max(np.abs(world.arm_positions(plant_context) - world.arms.q0))


def test_gravity_compensation_holds_the_posture():
    # A posture with every joint loaded (arms reaching forward and sideways).
    q = [0.5, 0.6, -0.4, -1.2, 0.3, 0.8, 0.2]
    mirrored = [-q[0]] + q[1:]
    scenario = _scenario(dict(left_arm={"xyz": [0, 0.4, 0], "q0": q},
                              right_arm={"xyz": [0, -0.4, 0], "q0": mirrored}))
    # Pure gravity compensation (no PD): the model is exact, the arm stays.
    assert _hold_drift(scenario, kp=0.0, kd=0.0) < 1e-3
    # The world job's hold (compensation + PD) too.
    assert _hold_drift(scenario, kp=100.0, kd=20.0) < 1e-3
    # And without any torque the same arm falls: the check can fail.
    assert _hold_drift(scenario, 0.0, 0.0, compensate=False,
                       duration=0.5) > 0.1


def test_gravity_hold_output_is_minus_tau_g_plus_mass_scaled_pd():
    arms = make_arms_plant(_scenario())
    plant = arms.plant
    hold = GravityHold(plant, arms.q0, kp=100.0, kd=20.0)
    context = hold.CreateDefaultContext()
    q = arms.q0 + 0.01
    v = np.full(14, 0.1)
    hold.get_input_port().FixValue(context, np.concatenate([q, v]))
    tau = hold.get_output_port().Eval(context)
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, q)
    M = plant.CalcMassMatrix(pc)
    expected = (-plant.CalcGravityGeneralizedForces(pc)
                + M @ (100.0 * (arms.q0 - q) - 20.0 * v))
    assert_allclose(tau, expected, rtol=1e-12, atol=1e-9)
    # The effort limits clip.
    hold.get_input_port().FixValue(context, np.concatenate(
        [arms.q0 + 2.0, np.zeros(14)]))
    tau = hold.get_output_port().Eval(context)
    limits = np.tile(EFFORT_LIMITS, 2)
    assert np.all(np.abs(tau) <= limits + 1e-9)
    assert np.any(np.isclose(np.abs(tau), limits))
