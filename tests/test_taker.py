"""Taker: the taking person's grip on the box, on its own context."""

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator

from drake_handover.planning.hand_path import TAKE_DRAWS, TakePath
from drake_handover.scenario import OperatorConfig
from drake_handover.systems.taker import Taker


@pytest.fixture()
def setup():
    plant = MultibodyPlant(0.001)
    box = plant.AddRigidBody("box", SpatialInertia(
        1.5, np.zeros(3), UnitInertia.SolidBox(0.3, 0.4, 0.3)))
    plant.Finalize()
    u = np.full(TAKE_DRAWS, 0.5)
    path = TakePath.from_draws(
        u, p_grip=[0.6, 0.0, 0.72], reach_from=[0.3, 0.0, 0.1],
        reach_start_s=0.0, reach_start_jitter_s=0.0, reach_duration_s=0.01,
        speed_variation=0.0, grip_delay_s=[0.05, 0.05], lift_m=0.1,
        pull_m=0.0, pull_yaw_deg=0.0, lift_speed=[0.5, 0.5],
        share_ramp_s=0.1, hesitation_probability=0.0,
        hesitation_duration_s=[1.0, 1.0], hesitation_share=[0.0, 0.0])
    cfg = OperatorConfig()
    taker = Taker(cfg, plant, box, path)
    ctx = taker.CreateDefaultContext()
    poses = [RigidTransform() for _ in range(plant.num_bodies())]
    vels = [SpatialVelocity.Zero() for _ in range(plant.num_bodies())]
    poses[int(box.index())] = RigidTransform([0.6, 0.0, 0.72])

    def fix(p_box):
        poses[int(box.index())] = RigidTransform(p_box)
        taker.GetInputPort("body_poses").FixValue(ctx, poses)
        taker.GetInputPort("body_spatial_velocities").FixValue(ctx, vels)
    fix([0.6, 0.0, 0.72])
    return taker, ctx, fix, cfg, path


def test_no_force_before_the_grip_then_latched(setup):
    taker, ctx, fix, cfg, path = setup
    npt.assert_array_equal(taker.wrench(ctx), np.zeros(6))
    assert taker.GetOutputPort("engaged").Eval(ctx)[0] == 0.0
    npt.assert_allclose(taker.GetOutputPort("hand_position").Eval(ctx),
                        [0.9, 0.0, 0.82])
    Simulator(taker, ctx).AdvanceTo(path.t_grip + 0.002)
    assert taker.GetOutputPort("engaged").Eval(ctx)[0] == 1.0
    # At the anchor, before the lift: no spring force, no weight share.
    npt.assert_allclose(taker.wrench(ctx), np.zeros(6), atol=1e-12)
    # The box 1 cm below the anchor: the spring pulls it up.
    fix([0.6, 0.0, 0.71])
    npt.assert_allclose(taker.GetOutputPort("holding_force").Eval(ctx)[0],
                        cfg.stiffness * 0.01)
    # After the share ramp: the weight on top, and the lifted anchor.
    fix([0.6, 0.0, 0.72])
    ctx.SetTime(path.lift_start_s + path.lift_duration_s + 0.2)
    npt.assert_allclose(taker.GetOutputPort("holding_force").Eval(ctx)[0],
                        min(cfg.stiffness * 0.1, cfg.max_force) + 1.5 * 9.81,
                        rtol=1e-3)
    npt.assert_allclose(taker.GetOutputPort("hand_position").Eval(ctx),
                        [0.6, 0.0, 0.82])
    forces = taker.GetOutputPort("applied_force").Eval(ctx)
    assert len(forces) == 1
