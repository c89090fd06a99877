"""The simulated person (issue 3, part 3): carrying, seeded paths, letting
go on felt support, withdrawal and pushes."""

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.common import RandomGenerator
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (AddMultibodyPlant, CoulombFriction,
                                     ExternallyAppliedSpatialForce,
                                     ExternallyAppliedSpatialForceMultiplexer,
                                     MultibodyPlantConfig)
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_handover.scenario import (OperatorConfig, PushConfig,
                                     ScenarioError, load_scenario)
from drake_handover.systems.operator import add_operator

SIZE = (0.3, 0.4, 0.3)
MASS = 1.5
START = np.array([1.6, 0.0, 1.0])


def _config(**kw):
    """A quicker approach than the default, for test time."""
    base = dict(approach_duration_s=1.5, start_delay_s=0.1)
    base.update(kw)
    return OperatorConfig(**base)


class _Support(LeafSystem):
    """Something else (the robots, say) lifting the box: an upward force of
    `fraction` * weight, ramped in over `ramp` seconds from `t0`."""

    def __init__(self, box_index, fraction, t0, ramp=0.3):
        super().__init__()
        self._args = (box_index, fraction * MASS * 9.81, t0, ramp)
        self.DeclareAbstractOutputPort(
            "force", lambda: AbstractValue.Make(
                [ExternallyAppliedSpatialForce()]), self._calc)

    def _calc(self, context, output):
        index, full, t0, ramp = self._args
        s = np.clip((context.get_time() - t0) / ramp, 0.0, 1.0)
        f = ExternallyAppliedSpatialForce()
        f.body_index = index
        f.F_Bq_W = SpatialForce(np.zeros(3), [0.0, 0.0, full * s])
        output.set_value([f])


class _Rig:
    def __init__(self, config, seed, support=None, platform_top=None):
        builder = DiagramBuilder()
        plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
            time_step=0.001, discrete_contact_approximation="sap",
            contact_model="point"), builder)
        box = plant.AddRigidBody(
            "box", SpatialInertia.SolidBoxWithMass(MASS, *SIZE))
        friction = CoulombFriction(0.5, 0.5)
        if platform_top is not None:
            plant.RegisterCollisionGeometry(
                box, RigidTransform(), Box(*SIZE), "box", friction)
            x, y, z = platform_top
            plant.RegisterCollisionGeometry(
                plant.world_body(), RigidTransform([x, y, z - 0.05]),
                Box(0.2, 0.2, 0.1), "platform", friction)
        plant.Finalize()
        plant.SetDefaultFloatingBaseBodyPose(box, RigidTransform(START))
        self.op = add_operator(builder, config, plant, box,
                               connect_force=support is None)
        if support is not None:
            fraction, t0 = support
            sup = builder.AddSystem(_Support(box.index(), fraction, t0))
            mux = builder.AddSystem(ExternallyAppliedSpatialForceMultiplexer(2))
            builder.Connect(self.op.GetOutputPort("applied_force"),
                            mux.get_input_port(0))
            builder.Connect(sup.get_output_port(0), mux.get_input_port(1))
            builder.Connect(mux.get_output_port(0),
                            plant.get_applied_spatial_force_input_port())
        self.plant, self.box = plant, box
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.diagram.SetRandomContext(self.context, RandomGenerator(seed))
        self.sim = Simulator(self.diagram, self.context)
        self.sim.Initialize()
        self.op_context = self.op.GetMyContextFromRoot(self.context)
        self.plant_context = plant.GetMyContextFromRoot(self.context)

    def path(self):
        return self.op.path(self.op_context)

    def run(self, t_end, dt=0.01):
        """Record t, box position, box velocity, released, holding force,
        hand position every dt."""
        rows = []
        t = self.context.get_time()
        while t < t_end - 1e-9:
            t = min(t + dt, t_end)
            self.sim.AdvanceTo(t)
            X = self.plant.EvalBodyPoseInWorld(self.plant_context, self.box)
            V = self.plant.EvalBodySpatialVelocityInWorld(
                self.plant_context, self.box)
            op = self.op
            rows.append(np.concatenate([
                [t], X.translation(), V.translational(),
                op.GetOutputPort("released").Eval(self.op_context),
                op.GetOutputPort("holding_force").Eval(self.op_context),
                op.GetOutputPort("hand_position").Eval(self.op_context)]))
        r = np.array(rows)
        return dict(t=r[:, 0], p=r[:, 1:4], v=r[:, 4:7], released=r[:, 7],
                    holding=r[:, 8], hand=r[:, 9:12])


@pytest.fixture(scope="module")
def carried():
    config = _config()
    rig = _Rig(config, seed=0)
    arrival = rig.path().arrival_time()
    return config, rig.path(), rig.run(arrival + 1.5)


def test_the_box_reaches_the_handover_region(carried):
    config, path, log = carried
    centre = np.asarray(config.handover_xyz)
    margin = (np.asarray(config.handover_half_extent)
              + 2 * config.sway_amplitude + 0.01)
    final = log["p"][-1]
    npt.assert_array_less(np.abs(final - centre), margin)
    # It came from about a metre away, along a smooth path.
    assert np.linalg.norm(START - final) > 0.9
    assert np.max(np.linalg.norm(log["v"], axis=1)) < 2.0
    # The hand holds it: the box tracks the hand within a few millimetres.
    err = np.linalg.norm(log["p"] - log["hand"], axis=1)
    assert np.max(err) < 0.01
    # ...and the person never let go: nobody else took the weight.
    assert np.all(log["released"] == 0.0)
    npt.assert_allclose(log["holding"][-1], MASS * 9.81, rtol=0.1)


def test_the_sway_keeps_the_hand_moving_after_arrival(carried):
    config, path, log = carried
    after = log["t"] > path.arrival_time()
    spread = np.ptp(log["hand"][after], axis=0)
    assert np.max(spread) > 0.003                    # it wobbles
    assert np.max(spread) < 4 * config.sway_amplitude + 1e-9   # a little


def test_the_path_differs_between_seeds_but_not_within_a_seed():
    config = _config()
    a = _Rig(config, seed=3)
    b = _Rig(config, seed=3)
    c = _Rig(config, seed=4)
    la, lb, lc = a.run(1.2), b.run(1.2), c.run(1.2)
    npt.assert_array_equal(la["p"], lb["p"])
    assert np.max(np.abs(la["p"] - lc["p"])) > 0.005
    npt.assert_array_equal(a.path().p1, b.path().p1)
    assert np.linalg.norm(a.path().p1 - c.path().p1) > 1e-3
    assert a.path().duration_s != c.path().duration_s


@pytest.fixture(scope="module")
def handed_over():
    """After arrival, something else lifts the box with its full weight."""
    push = PushConfig(time_s=0.5, force=[6.0, 0.0, 0.0], duration_s=0.25)
    config = _config(pushes=[push])
    probe = _Rig(config, seed=0)
    t_lift = probe.path().arrival_time() + 0.3
    rig = _Rig(config, seed=0, support=(1.0, t_lift))
    log = rig.run(t_lift + 2.5, dt=0.005)
    return config, t_lift, log


def test_lets_go_when_the_support_is_taken_over(handed_over):
    config, t_lift, log = handed_over
    t_release = log["t"][np.argmax(log["released"] > 0.5)]
    assert log["released"][-1] == 1.0
    # Not before the support took over, and soon after it had.
    assert t_release > t_lift + config.release_hold_s
    assert t_release < t_lift + 0.3 + config.release_hold_s + 0.1
    # Once let go: no force from the person, and the hand withdraws.
    after = log["t"] > t_release + 0.01
    assert np.all(log["holding"][after] == 0.0)
    i = np.argmax(log["t"] > t_release)
    retreat = log["hand"][-1] - log["hand"][i]
    npt.assert_allclose(np.linalg.norm(retreat), config.withdraw_distance,
                        rtol=0.02)
    assert retreat[0] > 0.0               # back toward where they came from
    # The box, carried by the other support, does not drop.
    assert np.min(log["p"][after, 2]) > log["p"][i, 2] - 0.02


def test_pushes_apply_after_the_handover(handed_over):
    config, t_lift, log = handed_over
    push = config.pushes[0]
    t_release = log["t"][np.argmax(log["released"] > 0.5)]
    t0 = t_release + push.time_s
    before = np.argmin(np.abs(log["t"] - (t0 - 0.01)))
    after = np.argmin(np.abs(log["t"] - (t0 + push.duration_s + 0.01)))
    dv = log["v"][after] - log["v"][before]
    # Impulse / mass, along the push.
    npt.assert_allclose(dv, np.asarray(push.force) * push.duration_s / MASS,
                        atol=0.03)


def test_partial_support_does_not_make_the_person_let_go():
    config = _config(hesitation_count=0)
    probe = _Rig(config, seed=1)
    t_lift = probe.path().arrival_time() + 0.2
    # Half the weight taken: the person still carries half > 0.3.
    rig = _Rig(config, seed=1, support=(0.5, t_lift))
    log = rig.run(t_lift + 1.5, dt=0.02)
    assert np.all(log["released"] == 0.0)
    npt.assert_allclose(log["holding"][-1], 0.5 * MASS * 9.81, rtol=0.15)


def test_lets_go_onto_a_platform():
    """Physical support: the hand lowers the box onto a platform whose top
    is 1 cm above where the hand would put the box's bottom."""
    centre = np.array([0.6, 0.0, 0.7])
    config = _config(handover_xyz=list(centre),
                     handover_half_extent=[0.0, 0.0, 0.0],
                     hesitation_count=0, sway_amplitude=0.0, sway_yaw_deg=0.0)
    top = centre - [0.0, 0.0, SIZE[2] / 2 - 0.01]
    rig = _Rig(config, seed=0, platform_top=top)
    arrival = rig.path().arrival_time()
    log = rig.run(arrival + 1.0, dt=0.01)
    assert log["released"][-1] == 1.0
    t_release = log["t"][np.argmax(log["released"] > 0.5)]
    assert t_release > arrival - 0.3
    # The box rests on the platform.
    npt.assert_allclose(log["p"][-1, 2], top[2] + SIZE[2] / 2, atol=0.003)
    npt.assert_allclose(log["v"][-1], 0.0, atol=0.01)


def test_bad_operator_fields_name_the_field():
    with pytest.raises(ScenarioError, match=r"operator\.release_fraction"):
        load_scenario(scenario_text="operator: {release_fraction: 1.0}")
    with pytest.raises(ScenarioError,
                       match=r"operator\.pushes\[0\]\.duration_s"):
        load_scenario(scenario_text=(
            "operator: {pushes: [{time_s: 1, force: [1, 0, 0], "
            "duration_s: 0}]}"))
    with pytest.raises(ScenarioError,
                       match=r"operator\.hesitation_duration_s\[1\]"):
        load_scenario(
            scenario_text="operator: {hesitation_duration_s: [0.5, 0.2]}")


def _path(draws, **kw):
    from drake_handover.planning.hand_path import HandPath
    args = dict(p0=START, centre=[0.6, 0.0, 0.7],
                half_extent=[0.04, 0.04, 0.03], start_delay_s=0.2,
                duration_s=2.0, speed_variation=0.2,
                hesitation_probability=1.0, hesitation_duration_s=[0.3, 0.5],
                hesitation_depth=1.0, sway_amplitude=0.015,
                sway_frequency_hz=0.4, sway_yaw=0.03)
    args.update(kw)
    return HandPath.from_draws(draws, **args)


def test_hand_path_velocity_is_the_derivative_of_its_position():
    from drake_handover.planning.hand_path import num_draws
    path = _path(np.random.default_rng(0).uniform(size=num_draws(2)))
    assert len(path.hesitations) == 2
    h = 1e-6
    for t in np.linspace(0.0, path.arrival_time() + 1.0, 37):
        p, v, yaw, yaw_rate = path.evaluate(t)
        fd = (path.position(t + h) - path.position(t - h)) / (2 * h)
        npt.assert_allclose(v, fd, atol=1e-6)
        npt.assert_allclose(yaw_rate, (path.yaw(t + h) - path.yaw(t - h))
                            / (2 * h), atol=1e-6)
    # It starts at rest exactly at the box.
    p, v, yaw, _ = path.evaluate(0.0)
    npt.assert_allclose(p, START, atol=1e-12)
    npt.assert_allclose(v, 0.0, atol=1e-12)


def test_hesitations_delay_the_arrival_at_the_drawn_end_point():
    from drake_handover.planning.hand_path import num_draws
    draws = np.random.default_rng(1).uniform(size=num_draws(2))
    still = dict(sway_amplitude=0.0, sway_yaw=0.0)
    slow = _path(draws, **still)
    fast = _path(draws, hesitation_probability=0.0, **still)
    assert slow.arrival_time() > fast.arrival_time() + 0.2
    for path in (slow, fast):
        npt.assert_allclose(path.position(path.arrival_time()), path.p1,
                            atol=1e-12)
        assert np.linalg.norm(path.position(path.arrival_time() - 0.3)
                              - path.p1) > 1e-3
    # In the middle of a hesitation the hand moves (1 - depth) times as fast
    # as it would at the same point of the path without hesitating.
    h = slow.hesitations[0]
    mid = h.start_s + h.duration_s / 2
    same_point = slow.path_clock(mid) + fast.start_delay_s
    npt.assert_allclose(slow.position(mid), fast.position(same_point),
                        atol=1e-12)
    npt.assert_allclose(np.linalg.norm(slow.velocity(mid)),
                        (1 - h.depth) * np.linalg.norm(
                            fast.velocity(same_point)), rtol=1e-9)
    # They never overlap.
    ends = [x.start_s + x.duration_s for x in slow.hesitations]
    assert all(b.start_s >= e for b, e in zip(slow.hesitations[1:], ends))
    assert np.all(np.abs(slow.p1 - [0.6, 0.0, 0.7])
                  <= np.array([0.04, 0.04, 0.03]) + 1e-12)


def test_rotation_of_quaternion_is_the_plants_to_the_bit():
    """The person reads the box's rotation off the plant's state: the same
    bits as the plant's own body pose, for any (not quite unit) quaternion."""
    from pydrake.common.eigen_geometry import Quaternion
    from pydrake.math import RotationMatrix
    from pydrake.multibody.plant import MultibodyPlant
    from drake_handover.control.free_body import rotation_of_quaternion
    plant = MultibodyPlant(0.001)
    box = plant.AddRigidBody(
        "box", SpatialInertia.SolidBoxWithMass(MASS, *SIZE))
    plant.Finalize()
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(0)
    for _ in range(2000):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q *= 1.0 + 1e-10 * rng.normal()
        x = plant.GetPositions(context)
        x[box.floating_positions_start():][:4] = q
        plant.SetPositions(context, x)
        R = plant.EvalBodyPoseInWorld(context, box).rotation().matrix()
        npt.assert_array_equal(np.array(rotation_of_quaternion(*q)), R)
        npt.assert_array_equal(
            RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix(),
            np.array(rotation_of_quaternion(*(q / np.linalg.norm(q)))))


def test_let_go_sets_the_released_output_and_starts_the_withdrawal():
    rig = _Rig(_config(), seed=2)
    op, ctx = rig.op, rig.op_context
    assert op.GetOutputPort("released").Eval(ctx)[0] == 0.0
    t = rig.context.get_time()
    hand = op.GetOutputPort("hand_position").Eval(ctx).copy()
    op.let_go(ctx, t)
    assert op.GetOutputPort("released").Eval(ctx)[0] == 1.0
    # The hand starts from where the path had it and applies no force.
    np.testing.assert_allclose(
        op.GetOutputPort("hand_position").Eval(ctx), hand, atol=1e-12)
    assert op.GetOutputPort("holding_force").Eval(ctx)[0] == 0.0
