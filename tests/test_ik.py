"""The centralised IK of both arms (one DifferentialInverseKinematicsSystem
QP): it reaches pad goals, keeps the arms apart and within their limits,
and its solver prints nothing."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pydrake.systems.analysis import Simulator

from drake_handover.scenario import IkConfig, Scenario
from drake_handover.systems.ik import CentralizedIk

PADS = ["left_arm::pad_contact", "right_arm::pad_contact"]
NORMALS = np.array([0.0, -1.0, 0.0, 0.0, 1.0, 0.0])


def make_ik(config=None, box_clearance=None):
    """The IK on the reach scene; with box_clearance, the box as its
    obstacle at that clearance (then also returns the scenario)."""
    from drake_handover.scene.plant import make_robot_diagram
    scenario = Scenario(kind="reach")
    if box_clearance is not None:
        scenario.ik.box_clearance = box_clearance
    robot, instances = make_robot_diagram(scenario,
                                          box_obstacle=box_clearance is not None)
    q0 = np.concatenate([scenario.world.left_arm.q0,
                         scenario.world.right_arm.q0])
    cfg = scenario.ik if box_clearance is not None else (config or IkConfig())
    ik = CentralizedIk(robot, instances, PADS, q0, cfg)
    return (ik, q0) if box_clearance is None else (ik, q0, scenario)


def run_to(ik, q0, p_goal, T=2.0, box_pose=None):
    ctx = ik.CreateDefaultContext()
    if box_pose is not None:
        ik.GetInputPort("box_pose").FixValue(ctx, box_pose)
    ik.GetInputPort("robot_state").FixValue(ctx, np.concatenate(
        [q0, np.zeros(14)]))
    ik.GetInputPort("desired_pad_positions").FixValue(ctx, p_goal)
    ik.GetInputPort("desired_pad_velocities").FixValue(ctx, np.zeros(6))
    ik.GetInputPort("desired_pad_normals").FixValue(ctx, NORMALS)
    sim = Simulator(ik, ctx)
    clear = []
    qs = []

    def monitor(root):
        clear.append(ik.GetOutputPort("clearance").Eval(root)[0])
        qs.append(np.array(ik.GetOutputPort("desired_state").Eval(root)[:14]))
        from pydrake.systems.framework import EventStatus
        return EventStatus.Succeeded()

    sim.set_monitor(monitor)
    sim.AdvanceTo(T)
    return ctx, np.array(clear), np.array(qs)


def test_reaches_both_pad_goals_with_normals_and_stays_quiet(capfd):
    ik, q0 = make_ik()
    goal = np.array([0.6, 0.3, 0.8, 0.6, -0.3, 0.8])
    ctx, clear, qs = run_to(ik, q0, goal)
    pads = ik.GetOutputPort("pad_positions").Eval(ctx)
    assert_allclose(pads, goal, atol=2e-3)
    x = ik.GetOutputPort("desired_state").Eval(ctx)
    _, z = ik._pad_kinematics(np.asarray(x[:14]))
    assert_allclose(z.reshape(-1), NORMALS, atol=0.02)
    # the solver printed nothing on stdout
    out, _ = capfd.readouterr()
    assert "Polishing" not in out and out.strip() == ""
    # joint limits respected all along
    plant = ik.plant
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    assert np.all(qs >= lo - 1e-9) and np.all(qs <= hi + 1e-9)


def test_arms_never_closer_than_safety_distance():
    """Goals that would make the pads overlap: the collision constraint keeps
    the arms at least the safety distance apart instead."""
    cfg = IkConfig(safety_distance=0.03)
    ik, q0 = make_ik(cfg)
    goal = np.array([0.6, 0.0, 0.8, 0.6, 0.0, 0.8])     # the same point
    ctx, clear, _ = run_to(ik, q0, goal)
    assert clear.min() >= cfg.safety_distance - 5e-3
    pads = np.asarray(ik.GetOutputPort("pad_positions").Eval(ctx))
    # pad_contact sits on the pad surfaces: their gap is the safety distance
    assert np.linalg.norm(pads[:3] - pads[3:]) >= cfg.safety_distance - 5e-3


def test_desired_velocity_is_consistent_with_desired_position():
    """qd_d integrates to q_d: the reference is consistent for eq. (18)."""
    ik, q0 = make_ik()
    ctx = ik.CreateDefaultContext()
    ik.GetInputPort("robot_state").FixValue(ctx, np.concatenate(
        [q0, np.zeros(14)]))
    ik.GetInputPort("desired_pad_positions").FixValue(
        ctx, [0.6, 0.3, 0.8, 0.6, -0.3, 0.8])
    ik.GetInputPort("desired_pad_velocities").FixValue(ctx, np.zeros(6))
    ik.GetInputPort("desired_pad_normals").FixValue(ctx, NORMALS)
    sim = Simulator(ik, ctx)
    dt = 0.001
    xs = []
    for k in range(1, 200):
        sim.AdvanceTo(k * dt)
        xs.append(np.array(ik.GetOutputPort("desired_state").Eval(ctx)))
    xs = np.array(xs)
    dq = np.diff(xs[:, :14], axis=0) / dt
    # between solves dq/dt equals the output velocity exactly
    assert np.max(np.abs(dq - xs[:-1, 14:])) < 0.05 * np.max(np.abs(dq)) + 1e-6
    assert np.max(np.abs(xs[:, 14:])) > 0.05   # it did move


def test_bad_ik_config_is_a_scenario_error():
    from drake_handover.scenario import ScenarioError, load_scenario
    with pytest.raises(ScenarioError, match="ik.influence_distance"):
        load_scenario(scenario_text="kind: reach\nik: {safety_distance: 0.2, "
                      "influence_distance: 0.1}")
    with pytest.raises(ScenarioError, match="ik.period_s"):
        load_scenario(scenario_text="kind: reach\nik: {period_s: 0.0}")


def test_a_held_ik_rests_at_the_measured_posture_then_solves_from_there():
    """`hold` (u1 drives the arms): no QP, q_d re-seeded at the measured
    posture with v = a = 0 on every tick; released, it moves from there."""
    ik, q0 = make_ik()
    ctx = ik.CreateDefaultContext()
    state = ik.GetInputPort("robot_state")
    state.FixValue(ctx, np.concatenate([q0, np.zeros(14)]))
    ik.GetInputPort("desired_pad_positions").FixValue(
        ctx, [0.6, 0.3, 0.8, 0.6, -0.3, 0.8])
    ik.GetInputPort("desired_pad_velocities").FixValue(ctx, np.zeros(6))
    ik.GetInputPort("desired_pad_normals").FixValue(ctx, NORMALS)
    hold = ik.GetInputPort("hold")
    hold.FixValue(ctx, [1.0])
    sim = Simulator(ik, ctx)
    sim.AdvanceTo(0.05)
    # The arms were moved by someone else: q_d follows the measurement.
    q_moved = q0 + 0.01
    state.FixValue(ctx, np.concatenate([q_moved, np.zeros(14)]))
    sim.AdvanceTo(0.1 + 1e-6)
    x = np.asarray(ik.GetOutputPort("desired_state").Eval(ctx))
    assert_allclose(x[:14], q_moved, atol=1e-12)
    assert_allclose(x[14:], 0.0, atol=0)
    assert_allclose(ik.GetOutputPort("desired_acceleration").Eval(ctx), 0.0,
                    atol=0)
    hold.FixValue(ctx, [0.0])
    sim.AdvanceTo(0.105 + 1e-6)                   # the next tick solved
    x = np.asarray(ik.GetOutputPort("desired_state").Eval(ctx))
    assert np.abs(x[14:]).max() > 1e-2            # the QP drives it again
    assert np.abs(x[:14] - q_moved).max() < 1e-5  # from where it was held


def test_the_clip_is_skipped_only_for_segments_inside_the_limits():
    ik, q0 = make_ik()
    plant = ik.plant
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    h = IkConfig().period_s
    v = np.zeros(14)
    assert ik._inside(q0, v) == 1.0
    q = q0.copy()
    q[3] = hi[3] - 0.5 * h            # reaches the limit within the segment
    v[3] = 1.0
    assert ik._inside(q, v) == 0.0
    n = 14
    x = np.concatenate([q, v, np.zeros(n), [0.0, 0.0]])
    out = ik._q_at(x, h, np.empty(n))
    assert out[3] == hi[3] and np.all(out >= lo) and np.all(out <= hi)


def test_the_handover_posture_is_solved_once_per_scenario_and_seed_blind():
    """handover_posture keeps its result by the scenario (seed aside): the
    kept posture is bit-identical to a fresh solve, another seed reuses it,
    and a changed scenario solves again."""
    from pydrake.systems.framework import DiagramBuilder

    from drake_handover.chains import numerics
    from drake_handover.chains.free_space import _add_ik
    from drake_handover.chains.station import add_world
    from drake_handover.scenario import load_scenario
    from conftest import SCENARIOS

    def posture(sc):
        builder = DiagramBuilder()
        world = add_world(builder, sc)
        return _add_ik(builder, world, sc)[1]

    sc = load_scenario(SCENARIOS / "handover.yaml")
    numerics._POSTURES.clear()
    first = posture(sc)
    assert len(numerics._POSTURES) == 1
    sc.seed += 7
    again = posture(sc)
    assert len(numerics._POSTURES) == 1
    numerics._POSTURES.clear()
    fresh = posture(sc)
    np.testing.assert_array_equal(again, first)
    np.testing.assert_array_equal(fresh, first)
    sc.planner.standoff += 0.01
    wider = posture(sc)
    assert len(numerics._POSTURES) == 2
    assert np.max(np.abs(wider - first)) > 1e-4


def test_the_box_keeps_the_arm_links_off_it_but_lets_the_pads_reach_it():
    """With the box the mocap sees as an obstacle, the pads still reach
    their standoff goals on its grab faces (link 7 may touch it), while
    every other link keeps ik.box_clearance from it; parked (NaN), the
    obstacle changes nothing."""
    ik, q0, scenario = make_ik(box_clearance=0.01)
    centre = np.array([0.6, 0.0, 0.7])
    half = 0.5 * scenario.world.box_size[1] + 0.006
    goal = np.concatenate([centre + [0, half, 0], centre - [0, half, 0]])
    box_pose = np.concatenate([centre, [0.0, 1.0, 0.0]])
    ctx, _, _ = run_to(ik, q0, goal, T=2.5, box_pose=box_pose)
    pads = ik.GetOutputPort("pad_positions").Eval(ctx)
    assert_allclose(pads, goal, atol=3e-3)
    # The links' distance to the (grown or shrunk) obstacle: the safety
    # distance, i.e. box_clearance from the box itself.
    q = np.asarray(ik.GetOutputPort("desired_state").Eval(ctx)[:14])
    assert ik._clearance(q) >= scenario.ik.safety_distance - 2e-3
    # The same posture against the parked obstacle: nothing near.
    ik._pose_box(np.full(6, np.nan))
    far = ik._clearance(q)
    ik._pose_box(np.concatenate([q_link4_point(ik, q), [0.0, 1.0, 0.0]]))
    assert ik._clearance(q) < 0.0 < far      # a box on the elbow is seen


def q_link4_point(ik, q):
    """The left arm's elbow (iiwa_link_4's origin) at q."""
    plant = ik.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    left = plant.GetModelInstanceByName("left_arm")
    return plant.GetBodyByName("iiwa_link_4", left).EvalPoseInWorld(
        ctx).translation()
