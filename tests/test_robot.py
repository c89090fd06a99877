"""The simulated arms' truth against the controllers' model (issue 23,
chains/robot.py, arm_truth.py): the perturbed world arms, the drives, the
encoders and the velocity estimate, and that no controller, observer or
estimator reads the simulator's truth."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_handover.scene import arm_truth
from drake_handover.chains.station import add_world
from drake_handover.scenario import ScenarioError, load_scenario

from conftest import IDEAL, SCENARIOS

ROBOT = """
robot:
  link_mass_error: 0.1
  link_com_error_m: 0.01
  coulomb_friction: [1.0, 1.0, 0.6, 0.6, 0.3, 0.3, 0.2]
  viscous_friction: [0.5, 0.5, 0.3, 0.3, 0.2, 0.2, 0.1]
  encoder_noise_std: 1.0e-5
  encoder_resolution: 1.0e-5
  velocity_estimate: {method: filtered_difference, cutoff_hz: 100}
  actuation_delay_s: 0.002
  torque_noise_std: 0.1
impedance:
  integral_gain: [2000, 2000, 2000, 2000, 2000, 2000, 2000]
"""


def _scenario(text=ROBOT, kind="world", **kw):
    return load_scenario(SCENARIOS / "world.yaml", scenario_text=(
        f"kind: {kind}\noperator: {{enabled: false}}\n" + text), **kw)


def test_the_old_encoder_key_names_the_new_one():
    with pytest.raises(ScenarioError) as e:
        load_scenario(SCENARIOS / "handover.yaml",
                      scenario_text="mocap: {encoder_noise_std: 0.001}")
    message = str(e.value)
    assert "\n" not in message
    assert "mocap.encoder_noise_std" in message
    assert "robot.encoder_noise_std" in message and "radians" in message


@pytest.mark.parametrize("text, field", [
    ("robot: {actuation_delay_s: 0.0015}", "robot.actuation_delay_s"),
    ("robot: {link_mass_error: 0.5}", "robot.link_mass_error"),
    ("robot: {coulomb_friction: [1, 1, 1]}", "robot.coulomb_friction"),
    ("robot: {velocity_estimate: {method: kalman}}",
     "robot.velocity_estimate.method"),
])
def test_bad_robot_fields_name_the_field(text, field):
    with pytest.raises(ScenarioError, match=field.replace(".", r"\.")):
        load_scenario(SCENARIOS / "handover.yaml", scenario_text=text)


def _masses(plant, instance, context):
    return np.array([plant.GetBodyByName(name, instance).get_mass(context)
                     for name in arm_truth.LINKS])


def test_world_arms_are_drawn_from_the_seed_and_the_controllers_are_not():
    worlds = []
    for seed in (0, 0, 1):
        builder = DiagramBuilder()
        worlds.append(add_world(builder, _scenario(seed=seed),
                                add_mocap=False))
    nominal = worlds[0].arms
    m_nominal = _masses(nominal.plant, nominal.left,
                        nominal.plant.CreateDefaultContext())
    masses = []
    for world in worlds:
        ctx = world.plant.CreateDefaultContext()
        masses.append([_masses(world.plant, arm, ctx)
                       for arm in (world.left_arm, world.right_arm)])
        # The controllers' model stays nominal.
        assert_allclose(_masses(world.arms.plant, world.arms.left,
                                world.arms.plant.CreateDefaultContext()),
                        m_nominal)
        damping = [world.plant.GetJointByName(f"iiwa_joint_{i}",
                                              world.right_arm).default_damping()
                   for i in range(1, 8)]
        assert_allclose(damping, 0.5 + np.array(
            [0.5, 0.5, 0.3, 0.3, 0.2, 0.2, 0.1]))
    masses = np.array(masses)
    assert_allclose(masses[0], masses[1])            # same seed, same arms
    assert not np.allclose(masses[0], masses[2])     # another seed
    assert not np.allclose(masses[0][0], masses[0][1])   # two arms differ
    relative = masses[0] / m_nominal - 1.0
    assert 0.02 < np.std(relative) < 0.25


def test_velocity_estimate_is_the_filtered_difference_of_the_encoders():
    from drake_handover.chains.robot import _velocity_filter
    h, f_c = 0.001, 50.0
    q0 = np.linspace(-0.5, 0.5, 14)
    system = _velocity_filter(f_c, q0, h)
    context = system.CreateDefaultContext()
    a = np.exp(-2 * np.pi * f_c * h)
    rng = np.random.default_rng(0)
    q_prev, v_ref = q0.copy(), np.zeros(14)
    for k in range(20):
        q = q0 + 0.3 * np.sin(2 * np.pi * 2 * k * h) + 1e-5 * \
            rng.standard_normal(14)
        system.get_input_port().FixValue(context, q)
        v_ref = a * v_ref + (1 - a) * (q - q_prev) / h
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(
            context).get_vector().value())
        y = system.get_output_port().Eval(context)
        # The encoder sample as read, and the estimate its update made.
        assert_allclose(y[:14], q)
        assert_allclose(y[14:], v_ref, rtol=1e-9, atol=1e-9)
        q_prev = q


def test_the_velocity_estimate_in_the_loop_is_the_true_velocity_lagged():
    """In the world (the plant stepping at 1 ms beside the filter), the
    estimate is the true velocity lagged by the filter, not shrunk: a
    difference formed at output time read a v~ shrunk to a v~ (a = 0.53 at
    100 Hz), since between updates the plant's sampled state port already
    equals the filter's stored q~_prev."""
    text = ("robot: {velocity_estimate: {method: filtered_difference,"
            " cutoff_hz: 500}}\n")
    out = _simulated(text, np.zeros(14), 0.3)
    measured = np.array([o[1] for o in out])[100:, 14:]
    true = np.array([o[2] for o in out])[100:, 14:]
    moving = np.abs(true) > 0.05
    assert moving.sum() > 100
    # At 500 Hz the lag is 0.3 ms: the estimate is the velocity.
    ratio = np.sum(measured * true) / np.sum(true * true)
    assert 0.9 < ratio < 1.1, ratio


def _simulated(text, tau, duration):
    builder = DiagramBuilder()
    world = add_world(builder, _scenario(text), add_mocap=False)
    builder.ExportInput(world.robot_actuation, "tau")
    applied = builder.ExportOutput(world.robot_io.applied_actuation,
                                   "applied")
    measured = builder.ExportOutput(world.robot_state, "measured")
    true = builder.ExportOutput(world.true_robot_state, "true")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(7))
    diagram.get_input_port(0).FixValue(context, tau)
    out = []
    t = 0.0
    while t < duration - 1e-12:
        t += 0.001
        simulator.AdvanceTo(t)
        out.append([diagram.get_output_port(i).Eval(context).copy()
                    for i in (applied, measured, true)])
    return out


def test_drives_delay_the_command_by_whole_periods():
    # Only the delay: the applied torque is 0 for 2 ms, then the command.
    text = "robot: {actuation_delay_s: 0.002}\n"
    tau = np.linspace(1.0, 14.0, 14)
    out = _simulated(text, tau, 0.005)
    applied = np.array([o[0] for o in out])
    assert_allclose(applied[0], 0.0)
    assert_allclose(applied[2:], np.tile(tau, (3, 1)))


def test_encoders_are_noisy_and_quantized_and_friction_opposes_motion():
    text = ("robot: {encoder_noise_std: 1.0e-4, encoder_resolution: 1.0e-4,"
            " coulomb_friction: [2, 2, 2, 2, 2, 2, 2],"
            " velocity_estimate: {method: filtered_difference,"
            " cutoff_hz: 100}}\n")
    out = _simulated(text, np.zeros(14), 0.05)
    measured = np.array([o[1] for o in out])
    true = np.array([o[2] for o in out])
    q_err = measured[:, :14] - true[:, :14]
    # On the encoder's grid, off the truth by the noise and the step.
    assert_allclose(measured[:, :14] / 1e-4,
                    np.round(measured[:, :14] / 1e-4), atol=1e-6)
    assert 0.5e-4 < np.std(q_err) < 2e-4
    # The friction torque opposes each joint's true velocity.
    applied = np.array([o[0] for o in out])
    moving = np.abs(true[:, 14:]) > 0.05
    assert moving.any()
    assert np.all(applied[moving] * true[:, 14:][moving] < 0)


# The systems that may read the world plant's outputs: the world itself
# (the person, the mocap as a sensor of the box, the drives' friction and
# the encoders), the ground truth and the logs, Meshcat.
WORLD_SIDE = ("plant", "scene_graph", "operator", "presenter", "taker",
              "mocap", "true_robot_state", "true_state_split",
              "coulomb_friction", "pad_wrench_sensor", "overlays")


def _truth_readers(diagram, world):
    """(system name, input port name) of every input wired to the world
    plant's outputs or the arms' true state, outside WORLD_SIDE."""
    plant = world.plant
    truth = {(plant, i) for i in range(plant.num_output_ports())}
    truth.add((world.true_robot_state.get_system(),
               world.true_robot_state.get_index()))
    readers = []
    for (system, inport), (source, outport) in \
            diagram.connection_map().items():
        if (source, outport) not in truth:
            continue
        name = system.get_name()
        if name in WORLD_SIDE or name.startswith("log_"):
            continue
        readers.append((name, system.get_input_port(inport).get_name()))
    return readers


@pytest.mark.parametrize("job", ["handover", "takeback", "hold"])
def test_no_controller_or_estimator_reads_the_simulators_truth(job):
    scenario = load_scenario(SCENARIOS / f"{job}.yaml", scenario_text=ROBOT)
    if job == "handover":
        from drake_handover.jobs.handover import build_handover_diagram
        diagram, parts = build_handover_diagram(scenario)
        world = parts.world
    elif job == "takeback":
        from drake_handover.jobs.takeback import build_takeback
        parts = build_takeback(scenario)
        diagram, world = parts.diagram, parts.world
    else:
        from drake_handover.jobs.hold import build_hold
        parts = build_hold(scenario)
        diagram, world = parts.diagram, parts.world
    assert _truth_readers(diagram, world) == []
    # The check can fail: the ideal robot's controllers read the truth.
    ideal = load_scenario(SCENARIOS / f"{job}.yaml", scenario_text=IDEAL)
    if job == "hold":
        from drake_handover.jobs.hold import build_hold
        p = build_hold(ideal)
        assert ("free_space_impedance", "estimated_state") in \
            _truth_readers(p.diagram, p.world)


def test_the_overlays_and_the_robot_sweep_load_on_every_arm_job():
    from drake_handover.scenario.loading import apply_scenario_text
    from drake_handover.studies.sweep import load_sweep
    for job in ("handover", "takeback", "hold"):
        # The realistic robot is the scenarios' default.
        scenario = load_scenario(SCENARIOS / f"{job}.yaml")
        assert not scenario.robot.is_ideal()
        assert load_scenario(SCENARIOS / f"{job}.yaml",
                             scenario_text=IDEAL).robot.is_ideal()
    sweep = load_sweep(SCENARIOS.parent / "sweeps" / "robot.yaml")
    names = [axis.name for axis in sweep.axes]
    assert names == ["link_mass_error", "link_com_error", "coulomb_friction",
                     "encoder_noise", "actuation_delay", "torque_noise"]
    for axis in sweep.axes:
        for value in axis.values:
            apply_scenario_text(scenario, value.override, value.label)
