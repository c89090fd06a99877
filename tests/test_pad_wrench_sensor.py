"""PadWrenchSensor on a small plant: a box resting (pressed by its weight)
on a flat pad.  At rest, the wrench the pad exerts on the box balances the
box's weight: in the pad frame f = [0, 0, m g] and, about the pad_contact
origin, m = r x f with r the box's centre of mass from that origin.  The
sensor's inputs are fixed (FixValue) from the settled plant's contact
results and geometry poses; the other pad, touching nothing, reads zero."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pydrake.geometry import AddCompliantHydroelasticProperties, Box, Sphere
from pydrake.geometry import ProximityProperties
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import (AddMultibodyPlantSceneGraph,
                                     ContactModel, CoulombFriction)
from pydrake.multibody.tree import FixedOffsetFrame, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_handover.systems.pad_wrench_sensor import PadWrenchSensor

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
    sensor = PadWrenchSensor(plant, pads, pad_gids, box, box_gids)
    sctx = sensor.CreateDefaultContext()
    sensor.GetInputPort("contact_results").FixValue(
        sctx, plant.get_contact_results_output_port().Eval(pctx))
    sensor.GetInputPort("geometry_poses").FixValue(
        sctx, plant.get_geometry_pose_output_port().Eval(pctx))
    out = sensor.GetOutputPort("true_wrenches").Eval(sctx)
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
