"""The simulated arms' truth, their drives and their encoders:
what lies between the controllers and the world plant on a real robot.

    arm_urls = world_arm_urls(scenario)         # perturbed models, or None
    io = add_robot_io(builder, plant, arms, scenario, true_state)
    builder.Connect(io.measured_state, controller_input)   # what they read
    builder.Connect(controller_output, io.actuation)        # what they send

The world plant's arms are the nominal model with each link's mass and
centre of mass drawn from the seed (`robot.link_mass_error`,
`robot.link_com_error_m`) and the viscous friction `robot.viscous_friction`
added to the joints' damping: a perturbed copy of the URDF per arm
(arm_truth.py).  The controllers' model (scene.make_arms_plant) stays
nominal.  Between them, all built from Drake's C++ primitives (no Python
runs per tick):

  drives   commanded tau -> DiscreteTimeDelay (robot.actuation_delay_s, in
           1 ms periods) -> + torque noise (drawn every 1 ms x
           robot.torque_noise_std) + Coulomb friction tau_f = -F_c
           tanh(v / v_s) (a SymbolicVectorSystem of the true v; v_s per
           joint from arm_truth.coulomb_smoothing) -> the plant's actuation;
  encoders true q -> + noise (drawn every 1 ms x
           robot.encoder_noise_std) -> quantized to
           robot.encoder_resolution (a SymbolicVectorSystem) -> q~;
  velocity robot.velocity_estimate: `filtered_difference` is one discrete
           LinearSystem at 1 ms: v~ = a v~_prev + (1 - a) (q~ - q~_prev) / h,
           a = exp(-2 pi f_c h); it outputs q~ as read and v~ as its last
           update computed it (its state), never a difference formed at
           output time: between two updates the plant's sampled state port
           already equals q~_prev, so a direct feedthrough of
           b (q~ - q~_prev) read a v~ shrunk to a v~ (the damping of every
           controller cut by a: 0.53 at 100 Hz) and, with no actuation
           delay, the arms' tracking errors grew to 20-50 mm;
           `exact` passes the true v (the ideal robot only).

Every random draw comes from the scenario seed (the URDF's from
default_rng([seed, 23]), the noises' from default_rng([seed, 23,
stream]) as held sequences, `_noise`: they leave the RandomSources'
draws, the person's and the mocap's (runner.seed_random_sources), as the
ideal robot has them).  With the ideal robot (robot.is_ideal()) nothing is
added: the measured state is the true state, bit for bit.

Layer: chains.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from pydrake.symbolic import Variable, floor, tanh
from pydrake.trajectories import PiecewisePolynomial
from pydrake.systems.framework import DiagramBuilder, InputPort, OutputPort
from pydrake.systems.primitives import (Adder, Demultiplexer,
                                        DiscreteTimeDelay, LinearSystem,
                                        Multiplexer, PassThrough,
                                        SymbolicVectorSystem,
                                        TrajectorySource)

from drake_handover.scene import arm_truth
from drake_handover.scene.plant import ARM_NAMES, MODELS_DIR, resolve_model
from drake_handover.scenario import Scenario
from drake_handover.scenario.robot_config import CONTROL_PERIOD_S


@dataclass
class RobotIO:
    """What `add_robot_io` added."""
    # [q~, v~] (28): what the controllers and estimators read.
    measured_state: OutputPort
    # The commanded torque [tau_l, tau_r] (14), before the drives.
    actuation: InputPort
    # The torque the drives apply (14), before the plant (into its
    # actuation inputs); the commanded one with the ideal robot.
    applied_actuation: OutputPort
    # The added systems by role (empty with the ideal robot).
    blocks: dict = field(default_factory=dict)


def world_arm_urls(scenario: Scenario) -> Optional[dict]:
    """{arm name: file URL} of the world's perturbed arms (one draw per arm
    from the seed, arm_truth.draw_errors), or None when the world's arms
    are the nominal model (no link error, no extra viscous friction)."""
    r = scenario.robot
    if (r.link_mass_error == 0 and r.link_com_error_m == 0
            and not any(r.viscous_friction)):
        return None
    url = resolve_model("world.arm_model", scenario.world.arm_model)
    prefix = "package://drake_handover/"
    path = (MODELS_DIR / url[len(prefix):] if url.startswith(prefix)
            else url[len("file://"):])
    text = open(path, encoding="utf-8").read()
    draws = arm_truth.draw_errors(scenario.seed, len(ARM_NAMES),
                                  r.link_mass_error, r.link_com_error_m)
    urls = {}
    for name, (factors, offsets) in zip(ARM_NAMES, draws):
        model = arm_truth.perturbed_arm_urdf(text, factors, offsets,
                                             r.viscous_friction)
        urls[name] = "file://" + str(arm_truth.write_model(model))
    return urls


def _joint_inertias(arms) -> np.ndarray:
    """Each joint's smallest effective inertia 1 / (M^-1)_ii at the arms'
    start posture, kg m^2 (14), on the controllers' model."""
    plant = arms.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, arms.q0)
    return 1.0 / np.diag(np.linalg.inv(plant.CalcMassMatrix(context)))


def _coulomb_system(friction, smoothing, n: int) -> SymbolicVectorSystem:
    """tau_f = -F_c tanh(v / v_s) (n) of the state [q, v] (2 n)."""
    x = [Variable(f"x{i}") for i in range(2 * n)]
    out = [-float(f) * tanh(x[n + i] / float(s))
           for i, (f, s) in enumerate(zip(friction, smoothing))]
    return SymbolicVectorSystem(input=x, output=out)


def _quantizer(step: float, n: int) -> SymbolicVectorSystem:
    """step * floor(q / step + 1/2): the encoders' counts (n)."""
    q = [Variable(f"q{i}") for i in range(n)]
    return SymbolicVectorSystem(
        input=q, output=[step * floor(qi / step + 0.5) for qi in q])


def _velocity_filter(cutoff_hz: float, q0, h: float) -> LinearSystem:
    """The discrete LinearSystem of the module doc: state [q~_prev, v~]
    (from [q0, 0]), input q~, output [q~, v~]: the encoders passed
    through, the velocity as the last update computed it."""
    n = len(q0)
    a = arm_truth.lowpass_coefficient(cutoff_hz, h)
    I, Z = np.eye(n), np.zeros((n, n))
    b = (1.0 - a) / h
    # x+ = [q~, a v~ + b (q~ - q~_prev)];  y = [q~, v~].
    A = np.block([[Z, Z], [-b * I, a * I]])
    B = np.vstack([I, b * I])
    C = np.block([[Z, Z], [Z, I]])
    D = np.vstack([I, Z])
    system = LinearSystem(A, B, C, D, h)
    system.configure_default_state(np.concatenate([q0, np.zeros(n)]))
    return system


#: The robot's noise streams: default_rng([seed, ARM_STREAM, stream]).
NOISE_STREAMS = {"torque_noise": 1, "encoder_noise": 2}


def _noise(builder, scenario: Scenario, name: str, n: int, std: float,
           h: float):
    """std * N(0, I) drawn every h, held in between: a TrajectorySource
    of a zero-order hold over the run (plus a second), drawn from
    default_rng([seed, ARM_STREAM, NOISE_STREAMS[name]]).  Not a
    RandomSource: those take their seeds from the diagram's
    SetRandomContext in the order they were added, so adding the robot's
    noise would change every later draw (the person's path, the mocap's
    noise) and the ideal and the realistic robot would not meet the same
    person on the same seed."""
    steps = int(np.ceil((float(scenario.duration_s) + 1.0) / h)) + 1
    rng = np.random.default_rng([int(scenario.seed), arm_truth.ARM_STREAM,
                                 NOISE_STREAMS[name]])
    samples = float(std) * rng.standard_normal((n, steps))
    source = builder.AddNamedSystem(name, TrajectorySource(
        PiecewisePolynomial.ZeroOrderHold(np.arange(steps) * h, samples)))
    return source.get_output_port()


def add_robot_io(builder: DiagramBuilder, arms, scenario: Scenario,
                 true_state: OutputPort) -> RobotIO:
    """Add the drives and the encoders of the module doc around the world
    plant's arms.  `arms`: the controllers' ArmsPlant (its q0 starts the
    velocity filter, its M the Coulomb smoothing); `true_state`: the arms'
    true [q, v] (28).  The caller connects `applied_actuation` to the
    plant."""
    r = scenario.robot
    n = arms.plant.num_velocities()
    h = CONTROL_PERIOD_S
    blocks = {}
    command = builder.AddNamedSystem("robot_actuation", PassThrough(n))
    applied = command.get_output_port()

    # Drives: delay, then noise and friction added.
    steps = r.delay_steps()
    if steps > 0:
        delay = blocks["actuation_delay"] = builder.AddNamedSystem(
            "actuation_delay", DiscreteTimeDelay(h, steps, n))
        builder.Connect(applied, delay.get_input_port())
        applied = delay.get_output_port()
    terms = [applied]
    if r.torque_noise_std > 0:
        terms.append(_noise(builder, scenario, "torque_noise", n,
                            r.torque_noise_std, h))
        blocks["torque_noise"] = terms[-1].get_system()
    friction = np.tile(np.asarray(r.coulomb_friction, float),
                       n // len(r.coulomb_friction))
    if np.any(friction > 0):
        smoothing = arm_truth.coulomb_smoothing(
            friction, _joint_inertias(arms),
            scenario.plant.time_step or h)
        coulomb = blocks["coulomb_friction"] = builder.AddNamedSystem(
            "coulomb_friction", _coulomb_system(friction, smoothing, n))
        builder.Connect(true_state, coulomb.get_input_port())
        terms.append(coulomb.get_output_port())
    if len(terms) > 1:
        total = builder.AddNamedSystem("applied_torque",
                                       Adder(len(terms), n))
        for i, port in enumerate(terms):
            builder.Connect(port, total.get_input_port(i))
        applied = total.get_output_port()

    # Encoders and the velocity estimate.
    measured = true_state
    noisy = r.encoder_noise_std > 0
    quantized = r.encoder_resolution > 0
    filtered = r.velocity_estimate.method == "filtered_difference"
    if noisy or quantized or filtered:
        split = builder.AddNamedSystem("true_state_split",
                                       Demultiplexer([n, n]))
        builder.Connect(true_state, split.get_input_port())
        q = split.get_output_port(0)
        if noisy:
            add = builder.AddNamedSystem("encoder_sum", Adder(2, n))
            builder.Connect(q, add.get_input_port(0))
            builder.Connect(_noise(builder, scenario, "encoder_noise", n,
                                   r.encoder_noise_std, h),
                            add.get_input_port(1))
            q = add.get_output_port()
            blocks["encoder_noise"] = add
        if quantized:
            quant = blocks["encoder_quantizer"] = builder.AddNamedSystem(
                "encoder_quantizer", _quantizer(r.encoder_resolution, n))
            builder.Connect(q, quant.get_input_port())
            q = quant.get_output_port()
        if filtered:
            est = blocks["velocity_estimate"] = builder.AddNamedSystem(
                "velocity_estimate", _velocity_filter(
                    r.velocity_estimate.cutoff_hz, arms.q0, h))
            builder.Connect(q, est.get_input_port())
            measured = est.get_output_port()
        else:
            mux = builder.AddNamedSystem("measured_state_mux",
                                         Multiplexer([n, n]))
            builder.Connect(q, mux.get_input_port(0))
            builder.Connect(split.get_output_port(1), mux.get_input_port(1))
            measured = mux.get_output_port(0)
    return RobotIO(measured_state=measured,
                   actuation=command.get_input_port(),
                   applied_actuation=applied, blocks=blocks)


#: The compensation's slope F_c / v_c and F_v together stay below this
#: fraction of the joint impedance's damping D_d I (the law's own damping).
COMPENSATION_DAMPING_FRACTION = 0.5


def compensation_smoothing(coulomb, viscous, damping, inertia,
                           smoothing: float) -> np.ndarray:
    """v_c per joint of u + F_c tanh(v / v_c) + F_v v: at least
    `smoothing`, and wide enough that the compensation's slope near v = 0,
    F_c / v_c + F_v, stays below COMPENSATION_DAMPING_FRACTION of the
    impedance's damping D_d I (I the joint's smallest effective inertia):
    a compensation steeper than the damping is a negative damping wherever
    the true friction is smaller or already saturated (a wrist joint of
    0.01 kg m^2 has only 0.4 N m s/rad of D_d I at D_d = 40 1/s)."""
    budget = COMPENSATION_DAMPING_FRACTION * np.asarray(damping) * inertia
    room = np.maximum(budget - np.asarray(viscous), 1e-9)
    return np.maximum(float(smoothing), np.asarray(coulomb) / room)


def add_friction_compensation(builder: DiagramBuilder, scenario: Scenario,
                              measured_state: OutputPort,
                              command: OutputPort, arms) -> OutputPort:
    """The command (14) plus the controllers' friction model on the
    measured velocity, u + F_c tanh(v~ / v_c) + F_v v~
    (`friction_compensation:`; v_c per joint from
    `compensation_smoothing` on `arms`' (the controllers' ArmsPlant)
    inertia and impedance.damping; one SymbolicVectorSystem), or `command`
    itself when that model is zero.  Connect the result to the world's
    robot_actuation; observers keep reading the uncompensated torque (their
    residual then holds only the friction the model misses)."""
    fc = scenario.friction_compensation
    if fc.is_off():
        return command
    n = command.size()
    reps = n // len(fc.coulomb)
    coulomb = np.tile(np.asarray(fc.coulomb, float), reps)
    viscous = np.tile(np.asarray(fc.viscous, float), reps)
    damping = np.tile(np.asarray(scenario.impedance.damping, float), reps)
    smoothing = compensation_smoothing(coulomb, viscous, damping,
                                       _joint_inertias(arms),
                                       fc.smoothing_velocity)
    x = [Variable(f"x{i}") for i in range(2 * n)]
    u = [Variable(f"u{i}") for i in range(n)]
    out = [u[i] + float(coulomb[i]) * tanh(x[n + i] / float(smoothing[i]))
           + float(viscous[i]) * x[n + i] for i in range(n)]
    system = builder.AddNamedSystem("friction_compensation",
                                    SymbolicVectorSystem(input=x + u,
                                                         output=out))
    mux = builder.AddNamedSystem("friction_compensation_inputs",
                                 Multiplexer([2 * n, n]))
    builder.Connect(measured_state, mux.get_input_port(0))
    builder.Connect(command, mux.get_input_port(1))
    builder.Connect(mux.get_output_port(0), system.get_input_port())
    return system.get_output_port()
