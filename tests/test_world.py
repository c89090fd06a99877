"""The world diagram (issue 3, part 2's world builder and part 6)."""

import subprocess
import sys

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_handover.cli import main
from drake_handover.results import RunOptions
from drake_handover.scenario import ScenarioError, load_scenario
from drake_handover.systems.gravity_hold import GravityHold
from drake_handover.chains.station import add_world
from drake_handover.jobs.world import build_world_job, run


def _scenario(world=None, **top):
    data = {"kind": "world", "world": world or {}, **top}
    return load_scenario(scenario_text=yaml.safe_dump(data))


def test_box_resting_on_the_table_stays_there():
    # Box bottom 1 mm above the table top (z = 0.30); no person.
    scenario = _scenario({"box_xyz": [0.6, 0.05, 0.451]},
                         operator={"enabled": False})
    diagram, world = build_world_job(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = world.plant.GetMyContextFromRoot(context)
    simulator.AdvanceTo(0.3)       # settle onto the table
    p_settled = world.box_pose(plant_context).translation().copy()
    assert p_settled[2] == pytest.approx(0.45, abs=3e-3)
    simulator.AdvanceTo(1.5)
    X_WB = world.box_pose(plant_context)
    assert_allclose(X_WB.translation(), p_settled, atol=1e-3)
    v = world.plant.EvalBodySpatialVelocityInWorld(plant_context,
                                                   world.box_body)
    assert np.linalg.norm(v.translational()) < 1e-3
    # Upright: the box's z axis still points up.
    assert X_WB.rotation().matrix()[2, 2] > 0.9999


def _robot_state_after(tau, duration=0.05):
    scenario = _scenario(operator={"enabled": False})
    builder = DiagramBuilder()
    world = add_world(builder, scenario, add_mocap=False)
    builder.ExportInput(world.robot_actuation, "robot_actuation")
    builder.ExportOutput(world.robot_state, "robot_state")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.get_input_port(0).FixValue(context, tau)
    simulator.AdvanceTo(duration)
    plant_context = world.plant.GetMyContextFromRoot(context)
    x = diagram.get_output_port(0).Eval(context)
    return x, world, plant_context


def test_robot_ports_are_q_l_q_r_v_l_v_r_and_tau_l_tau_r():
    x0, _, _ = _robot_state_after(np.zeros(14))
    tau = np.zeros(14)
    tau[7] = 30.0                  # the RIGHT arm's joint 1
    x, world, plant_context = _robot_state_after(tau)
    plant = world.plant
    assert x.shape == (28,)
    assert_allclose(x[:7], plant.GetPositions(plant_context, world.left_arm))
    assert_allclose(x[7:14], plant.GetPositions(plant_context,
                                                world.right_arm))
    assert_allclose(x[14:21], plant.GetVelocities(plant_context,
                                                  world.left_arm))
    assert_allclose(x[21:28], plant.GetVelocities(plant_context,
                                                  world.right_arm))
    # Both arms sag under gravity alike; the torque changes only the right
    # arm, turning its joint 1 the positive way.
    left = np.r_[0:7, 14:21]
    assert_allclose(x[left], x0[left], atol=1e-12)
    assert x[21] - x0[21] > 0.1
    assert x[7] - x0[7] > 0.0


def test_world_run_metrics_headless(tmp_path):
    scenario = _scenario(duration_s=0.5)
    metrics = run(scenario, RunOptions(out_dir=tmp_path, progress=False))
    assert metrics["sim_time_s"] == pytest.approx(0.5)
    assert metrics["real_time_factor"] > 0
    assert metrics["arm_posture_drift_max_rad"] < 1e-3
    # The person holds the box near their hand.
    assert metrics["box_to_hand_m"] < 0.02
    assert metrics["operator_released"] is False


def test_same_seed_same_world_different_seed_different_path():
    def final_box(seed):
        scenario = _scenario(seed=seed, duration_s=0.6)
        diagram, world = build_world_job(scenario)
        simulator = Simulator(diagram)
        context = simulator.get_mutable_context()
        diagram.SetRandomContext(context, RandomGenerator(seed))
        simulator.AdvanceTo(0.6)
        grab = world.mocap.GetOutputPort("grab_points").Eval(
            world.mocap.GetMyContextFromRoot(context))
        return world.box_pose(world.plant.GetMyContextFromRoot(
            context)).translation(), np.array(grab)
    a, grab_a = final_box(1)
    b, grab_b = final_box(1)
    c, _ = final_box(2)
    assert_allclose(a, b, atol=0)
    assert_allclose(grab_a, grab_b, atol=0)
    assert np.linalg.norm(a - c) > 1e-4


@pytest.mark.parametrize("text, field", [
    ("world: {box_mass: -1.0}", "world.box_mass"),
    ("world: {pad_hydroelastic_modulus: 0.0}", "world.pad_hydroelastic_modulus"),
    ("world: {left_arm: {q0: [0, 2.5, 0, 0, 0, 0, 0]}}", "world.left_arm.q0[1]"),
    ("world: {right_arm: {xyz: [0, 0]}}", "world.right_arm.xyz"),
    ("world: {arm_model: no_such_arm.urdf}", "world.arm_model"),
    ("world: {directives: package://drake_handover/nope.dmd.yaml}",
     "world.directives"),
    ("world: {place_target_xy: [2.0, 0.0]}", "world.place_target_xy"),
    ("world: {box_size: [0.3, 0.3, 0.3]}\nmocap: {marker_offset: 0.17}",
     "mocap.marker_offset"),
    ("world: {pad_friction: 1.0, grip: 3}", "world.grip"),
    ("visualization: {overlay_radius: 0}", "visualization.overlay_radius"),
])
def test_bad_world_fields_exit_2_with_one_line_naming_the_field(
        tmp_path, capsys, text, field):
    path = tmp_path / "bad.yaml"
    path.write_text("kind: world\nduration_s: 0.01\n" + text + "\n")
    status = main(["run", str(path), "--out", str(tmp_path / "out"),
                   "--quiet"])
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1, err
    assert field in err
    assert "allowed" in err


def test_bad_world_field_from_the_installed_command(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("kind: world\nworld: {box_mass: 0}\n")
    proc = subprocess.run(
        [sys.executable, "-m", "drake_handover.cli", "run", str(path),
         "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0
    assert "world.box_mass" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_scenario_error_is_raised_by_the_builder_for_limits():
    scenario = _scenario({"right_arm": {"xyz": [0, -0.4, 0],
                                        "q0": [0, 0, 0, 0, 0, 0, -3.1]}})
    with pytest.raises(ScenarioError, match=r"world\.right_arm\.q0\[6\].*"
                       r"allowed: \[-3\.05"):
        add_world(DiagramBuilder(), scenario)


def _squeeze_slip(contact_model, depth=0.02, kp=400.0):
    """Both pads pressed `depth` into the box's grab faces (postures by IK),
    held by GravityHold; returns the box's sinking over [0.5, 1.5] s and the
    pads' total vertical force."""
    from pydrake.multibody.inverse_kinematics import InverseKinematics
    from pydrake.solvers import Solve
    box = [0.65, 0.0, 0.75]

    def scenario(q=None):
        world = {"box_xyz": box}
        if q is not None:
            world["left_arm"] = {"xyz": [0.1, 0.4, 0], "q0": q[:7].tolist()}
            world["right_arm"] = {"xyz": [0.1, -0.4, 0], "q0": q[7:].tolist()}
        return _scenario(world, operator={"enabled": False},
                         plant={"time_step": 0.001,
                                "discrete_contact_approximation": "sap",
                                "contact_model": contact_model})

    arms = add_world(DiagramBuilder(), scenario(), add_mocap=False).arms
    plant = arms.plant

    def posture(d):
        ik = InverseKinematics(plant)
        for pad, sign in ((arms.left_pad, 1), (arms.right_pad, -1)):
            target = np.array(box) + [0, sign * (0.2 - d), 0]
            ik.AddPositionConstraint(pad, np.zeros(3), plant.world_frame(),
                                     target - 1e-5, target + 1e-5)
            # The pad's normal anti-parallel to the grab face's normal.
            ik.AddAngleBetweenVectorsConstraint(
                pad, [0, 0, 1], plant.world_frame(), [0, -sign, 0], 0, 1e-3)
        ik.get_mutable_prog().AddQuadraticErrorCost(np.eye(14), arms.q0,
                                                     ik.q())
        ik.get_mutable_prog().SetInitialGuess(ik.q(), arms.q0)
        result = Solve(ik.prog())
        assert result.is_success()
        return result.GetSolution(ik.q())

    q_touch, q_squeeze = posture(0.0), posture(depth)
    builder = DiagramBuilder()
    world = add_world(builder, scenario(q_touch), add_mocap=False)
    hold = builder.AddSystem(GravityHold(world.arms.plant, q_squeeze, kp=kp,
                                         kd=2 * np.sqrt(kp)))
    builder.Connect(world.robot_state, hold.get_input_port())
    builder.Connect(hold.get_output_port(), world.robot_actuation)
    simulator = Simulator(builder.Build())
    plant_context = world.plant.GetMyContextFromRoot(
        simulator.get_mutable_context())
    simulator.AdvanceTo(0.5)
    z_settled = world.box_pose(plant_context).translation()[2]
    simulator.AdvanceTo(1.5)
    z_end = world.box_pose(plant_context).translation()[2]
    contacts = world.plant.get_contact_results_output_port().Eval(
        plant_context)
    lift = sum(abs(contacts.hydroelastic_contact_info(i).F_Ac_W()
                   .translational()[2])
               for i in range(contacts.num_hydroelastic_contacts()))
    return z_settled - z_end, z_settled - box[2], lift


def test_hydroelastic_pads_squeezing_the_box_hold_it():
    sink, settle, lift = _squeeze_slip("hydroelastic_with_fallback")
    # Held: after settling (a few mm) the box does not slide down.
    assert abs(sink) < 2e-4
    assert abs(settle) < 0.01
    # The two pad/box contact surfaces carry the box's weight (1.5 kg).
    assert lift == pytest.approx(1.5 * 9.81, rel=0.05)
    # Point contact (SAP) at the same squeeze lets it creep down: this is
    # why the pads are compliant-hydroelastic.
    sink_point, _, _ = _squeeze_slip("point")
    assert sink_point > 10 * max(abs(sink), 1e-4)


def test_world_yaml_spells_out_the_world_defaults_and_builds(scenarios_dir):
    from drake_handover.scenario import Scenario
    scenario = load_scenario(scenarios_dir / "world.yaml")
    assert scenario.kind == "world"
    # Every physical number of the scene is in the file, equal to the
    # documented defaults (a changed default must update the file).
    assert scenario.world == Scenario().world
    diagram, world = build_world_job(scenario)
    assert world.operator is not None and world.mocap is not None
    assert diagram.HasSubsystemNamed("gravity_hold")
