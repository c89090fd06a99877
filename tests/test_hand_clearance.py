"""HandClearance (systems/hand_clearance.py) on the world's SceneGraph: the
robots' signed distance to the person's hands, although the hands are
filtered out of the plant's contact."""

import numpy as np
import pytest

from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import DiagramBuilder

from drake_handover.chains.station import add_world
from drake_handover.scene.hands import hand_offsets
from drake_handover.scenario import load_scenario
from drake_handover.systems.hand_clearance import HandClearance

from conftest import SCENARIOS


@pytest.fixture(scope="module")
def world_with_hands():
    scenario = load_scenario(str(SCENARIOS / "world.yaml"), scenario_text=(
        "{operator: {hand_spacing_m: 0.0}}"))
    builder = DiagramBuilder()
    world = add_world(builder, scenario, add_mocap=False)
    hands = world.hands[0]
    clearance = builder.AddSystem(HandClearance(
        hands.geometry_ids, world.robot_geometries(),
        world.scene_graph.model_inspector()))
    builder.Connect(world.scene_graph.get_query_output_port(),
                    clearance.GetInputPort("geometry_query"))
    diagram = builder.Build()
    return scenario, world, hands, clearance, diagram


def _put_hand_on_the_left_pad(world, hands, diagram, context, height):
    """Both hands (spacing 0) with their palm `height` off the left pad's
    surface, palm towards it."""
    plant_ctx = world.plant.GetMyContextFromRoot(context)
    X_WP = world.left_pad.CalcPoseInWorld(plant_ctx)
    thickness = 0.03
    # The hand frame H: z the palm's outward normal; facing the pad: H's
    # z is -P's z, its centre along P's +z.
    X_PH = RigidTransform(RotationMatrix(np.diag([1.0, -1.0, -1.0])),
                          [0.0, 0.0, height + 0.5 * thickness])
    X_BH = RigidTransform(hand_offsets(
        [0.3, 0.4, 0.3], "-z", [0.18, 0.09, thickness], 0.0)[0])
    hands.set_frame(hands.GetMyMutableContextFromRoot(context),
                    X_WP @ X_PH @ X_BH.inverse())


def test_clearance_is_the_signed_distance_to_the_nearest_robot_geometry(
        world_with_hands):
    _, world, hands, clearance, diagram = world_with_hands
    context = diagram.CreateDefaultContext()
    port = clearance.get_output_port()
    for height in (0.05, 0.002, -0.01):
        _put_hand_on_the_left_pad(world, hands, diagram, context, height)
        value = port.Eval(clearance.GetMyContextFromRoot(context))[0]
        assert value == pytest.approx(height, abs=1e-6), height


def test_clearance_is_the_least_distance_over_every_pair(world_with_hands):
    # The bounding-sphere pruning returns exactly the brute-force minimum
    # over all (hand, robot geometry) pairs, near and far.
    _, world, hands, clearance, diagram = world_with_hands
    context = diagram.CreateDefaultContext()
    plant_ctx = world.plant.GetMyMutableContextFromRoot(context)
    rng = np.random.default_rng(7)
    lo = world.plant.GetPositionLowerLimits()
    hi = world.plant.GetPositionUpperLimits()
    arms = [i for i in range(world.plant.num_positions())
            if np.isfinite(lo[i]) and np.isfinite(hi[i])]
    for height in (0.3, 0.08, 0.01, -0.005):
        q = world.plant.GetPositions(plant_ctx)
        q[arms] = rng.uniform(0.3 * lo[arms], 0.3 * hi[arms])
        world.plant.SetPositions(plant_ctx, q)
        _put_hand_on_the_left_pad(world, hands, diagram, context, height)
        query = world.scene_graph.get_query_output_port().Eval(
            world.scene_graph.GetMyContextFromRoot(context))
        brute = min(query.ComputeSignedDistancePairClosestPoints(h, r).distance
                    for h in hands.geometry_ids
                    for r in world.robot_geometries())
        value = clearance.get_output_port().Eval(
            clearance.GetMyContextFromRoot(context))[0]
        assert value == brute


def test_the_plant_does_not_touch_the_hands(world_with_hands):
    _, world, hands, _, diagram = world_with_hands
    context = diagram.CreateDefaultContext()
    _put_hand_on_the_left_pad(world, hands, diagram, context, -0.01)
    query = world.scene_graph.get_query_output_port().Eval(
        world.scene_graph.GetMyContextFromRoot(context))
    ids = set(hands.geometry_ids)
    pairs = query.ComputePointPairPenetration()
    assert not any(p.id_A in ids or p.id_B in ids for p in pairs)
    # The plant's contact results have no pair with a hand either.
    results = world.plant.get_contact_results_output_port().Eval(
        world.plant.GetMyContextFromRoot(context))
    assert results.num_point_pair_contacts() == 0
    assert results.num_hydroelastic_contacts() == 0
