"""PadWrenchSensor on a small plant: a box resting (pressed by its weight)
on a flat pad.  At rest, the wrench the pad exerts on the box balances the
box's weight: in the pad frame f = [0, 0, m g] and, about the pad_contact
origin, m = r x f with r the box's centre of mass from that origin.  The
sensor's input is fixed (FixValue) from the settled plant's contact
results; its world-frame output is turned into the pad frames by
`pad_frame_wrenches` on the pads' poses; the other pad, touching nothing,
reads zero.  `pad_frame_wrenches` on many samples at once is, bit for bit,
the transform of each sample alone; on the world itself, the ground
truth's `true_wrenches` log transforms with the plant's own pad poses."""

import numpy as np
import pytest
import yaml
from numpy.testing import assert_allclose

from pydrake.geometry import AddCompliantHydroelasticProperties, Box, Sphere
from pydrake.geometry import ProximityProperties
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import (AddMultibodyPlantSceneGraph,
                                     ContactModel, CoulombFriction)
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_handover.chains.ground_truth import add_ground_truth
from drake_handover.chains.station import add_world
from drake_handover.scenario import load_scenario
from drake_handover.systems.pad_wrench_sensor import (PadWrenchSensor,
                                                      pad_frame_wrenches)

MASS, G = 0.8, 9.81
SIZE = 0.06
OFFSET = np.array([0.012, -0.007])       # box centre from the pad's, m


def _proximity(hydro: bool) -> ProximityProperties:
    props = ProximityProperties()
    if hydro:
        AddCompliantHydroelasticProperties(0.01, 1e6, props)
    props.AddProperty("material", "coulomb_friction",
                      CoulombFriction(1.0, 1.0))
    return props


def _settled(model: str, pad_yaw: float):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 1e-3)
    plant.set_contact_model(ContactModel.kPoint if model == "point" else
                            ContactModel.kHydroelasticWithFallback)
    hydro = model != "point"
    pads, pad_gids = [], []
    for i, xy in enumerate(([0.0, 0.0], [1.0, 0.0])):
        body = plant.AddRigidBody(f"pad{i}", SpatialInertia.SolidBoxWithMass(
            0.1, 0.1, 0.1, 0.02))
        X_WB = RigidTransform(RollPitchYaw(0, 0, pad_yaw), [*xy, 0.0])
        plant.WeldFrames(plant.world_frame(), body.body_frame(), X_WB)
        gid = plant.RegisterCollisionGeometry(
            body, RigidTransform(), Box(0.1, 0.1, 0.02), f"pad{i}",
            _proximity(hydro))
        frame = plant.AddFrame(FixedOffsetFrame(
            f"pad_contact{i}", body.body_frame(),
            RigidTransform([0.0, 0.0, 0.01])))
        pads.append(frame)
        pad_gids.append([gid])
    box = plant.AddRigidBody("box", SpatialInertia.SolidBoxWithMass(
        MASS, SIZE, SIZE, SIZE))
    if hydro:
        box_gids = [plant.RegisterCollisionGeometry(
            box, RigidTransform(), Box(SIZE, SIZE, SIZE), "box",
            _proximity(True))]
    else:
        # Four feet: a stable rest with point contact.
        h = SIZE / 2 - 0.005
        box_gids = [plant.RegisterCollisionGeometry(
            box, RigidTransform([sx * h, sy * h, -SIZE / 2 + 0.005]),
            Sphere(0.005), f"foot{k}", _proximity(False))
            for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1),
                                          (-1, -1)))]
    plant.Finalize()
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    X_WP = pads[0].CalcPoseInWorld(plant.CreateDefaultContext())
    p = X_WP.multiply([*OFFSET, SIZE / 2 + 1e-4])
    plant.SetFreeBodyPose(pctx, box, RigidTransform(X_WP.rotation(), p))
    sim.AdvanceTo(1.0)
    sensor = PadWrenchSensor(pad_gids, box_gids)
    sctx = sensor.CreateDefaultContext()
    sensor.GetInputPort("contact_results").FixValue(
        sctx, plant.get_contact_results_output_port().Eval(pctx))
    world = sensor.GetOutputPort("world_wrenches").Eval(sctx)
    X_WP = np.array([[f.CalcPoseInWorld(pctx).GetAsMatrix34() for f in pads]])
    out = pad_frame_wrenches(world[:, None], X_WP)[:, 0]
    # The box's centre of mass in the pad frame.
    X_WB = plant.EvalBodyPoseInWorld(pctx, box)
    r = pads[0].CalcPoseInWorld(pctx).inverse().multiply(X_WB.translation())
    speed = np.linalg.norm(
        plant.EvalBodySpatialVelocityInWorld(pctx, box).get_coeffs())
    return out, r, speed


@pytest.mark.parametrize("model", ["hydroelastic_with_fallback", "point"])
@pytest.mark.parametrize("pad_yaw", [0.0, 0.7])
def test_the_pad_wrench_balances_the_resting_box(model, pad_yaw):
    out, r, speed = _settled(model, pad_yaw)
    assert speed < 1e-3
    weight = MASS * G
    f = out[3:6]
    assert_allclose(f, [0.0, 0.0, weight], atol=2e-3 * weight)
    # The moment about the pad_contact origin is r x f (the weight's arm).
    assert_allclose(out[:3], np.cross(r, f), atol=2e-3 * weight * SIZE)
    assert abs(out[0]) > 0.5 * abs(OFFSET[1]) * weight
    assert abs(out[1]) > 0.5 * abs(OFFSET[0]) * weight
    # The other pad touches nothing.
    assert_allclose(out[6:], 0.0)


def _one_sample(w, X):
    """The pad-frame transform of one sample (12,), X (2, 3, 4), written
    per pad as a reader of the formula would, on each pad's [R | p] laid
    out as RigidTransform.GetAsMatrix34() returns it (column-major)."""
    out = np.zeros(12)
    for i in range(2):
        m, f = w[6 * i:6 * i + 3], w[6 * i + 3:6 * i + 6]
        if not np.any(w[6 * i:6 * i + 6]):
            continue
        Xi = np.asfortranarray(X[i])
        px, py, pz = Xi[:, 3].tolist()
        mx, my, mz = m.tolist()
        fx, fy, fz = f.tolist()
        Rt = Xi[:, :3].T
        out[6 * i:6 * i + 3] = Rt @ np.array([mx - (py * fz - pz * fy),
                                              my - (pz * fx - px * fz),
                                              mz - (px * fy - py * fx)])
        out[6 * i + 3:6 * i + 6] = Rt @ np.array([fx, fy, fz])
    return out


def test_pad_frame_wrenches_of_a_log_are_those_of_each_sample():
    rng = np.random.default_rng(3)
    T = 400
    W = rng.normal(scale=50.0, size=(12, T))
    W[:6, :50] = 0.0                 # the left pad touches nothing at first
    W[6:, 300:] = 0.0                # the right pad lets go
    X = np.zeros((T, 2, 3, 4))
    for k in range(T):
        for i in range(2):
            q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
            X[k, i] = np.hstack([q, rng.normal(size=(3, 1))])
    out = pad_frame_wrenches(W, X)
    expected = np.stack([_one_sample(W[:, k], X[k]) for k in range(T)],
                        axis=1)
    np.testing.assert_array_equal(out, expected)
    assert not np.any(out[:6, :50]) and not np.any(out[6:, 300:])
    # A rotation keeps the force's norm; the moment is about the pad.
    assert_allclose(np.linalg.norm(out[3:6], axis=0),
                    np.linalg.norm(W[3:6], axis=0), rtol=1e-12)
    k = 200
    R, p = X[k, 0, :, :3], X[k, 0, :, 3]
    assert_allclose(R @ out[:3, k], W[:3, k] - np.cross(p, W[3:6, k]),
                    rtol=1e-10, atol=1e-9)


def test_the_logged_truth_is_in_the_pad_frames_of_the_plants_own_poses():
    """`add_ground_truth`'s `true_wrenches` log: after a short run of the
    world (arms falling under zero torque, the person off), its samples
    are those of the robot log, zero while nothing touches, and the pads'
    poses it transforms with are, bit for bit, the plant's geometry poses
    (the pads' bodies) composed with the pad frames."""
    scenario = load_scenario(scenario_text=yaml.safe_dump(
        {"kind": "world", "operator": {"enabled": False}}))
    builder = DiagramBuilder()
    world = add_world(builder, scenario, add_mocap=False)
    builder.ExportInput(world.robot_actuation, "tau")
    truth = add_ground_truth(builder, world, 0.01)
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.get_input_port(0).FixValue(ctx, np.zeros(14))
    sim.AdvanceTo(0.05)
    robot = truth.logs["robot"].FindLog(ctx)
    true = truth.logs["true_wrenches"].FindLog(ctx)
    np.testing.assert_array_equal(true.sample_times(), robot.sample_times())
    assert true.data().shape == (12, robot.num_samples())
    assert not np.any(true.data())
    # The last sample is the state the plant's context ends in.
    pctx = world.plant.GetMyContextFromRoot(ctx)
    poses = world.plant.get_geometry_pose_output_port().Eval(pctx)
    last = robot.num_samples() - 1
    X = truth.logs["true_wrenches"].pad_poses(robot.data(), [last])[last]
    for i, frame in enumerate(world.pads):
        fid = world.plant.GetBodyFrameIdOrThrow(frame.body().index())
        X_WP = poses.value(fid) @ frame.GetFixedPoseInBodyFrame()
        np.testing.assert_array_equal(X[i], X_WP.GetAsMatrix34())
    # The arms moved: not the default pose.
    assert not np.allclose(robot.data()[:14, 0], robot.data()[:14, last])
