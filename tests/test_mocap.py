"""The noisy mocap (issue 3, part 4) and the pads' forward kinematics."""

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.common import RandomGenerator
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (FixedOffsetFrame, RevoluteJoint,
                                    SpatialInertia)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_handover.scenario import (MocapConfig, ScenarioError,
                                     load_scenario)
from drake_handover.systems.mocap import Mocap, add_mocap
from drake_handover.systems.pad_kinematics import add_pad_forward_kinematics

BOX_SIZE = (0.3, 0.4, 0.3)
X_WB = RigidTransform(RollPitchYaw(0.0, 0.0, 0.3), [0.6, 0.05, 0.7])


def _box_plant():
    """A box body with grab frames on its +-y faces, +z outward."""
    plant = MultibodyPlant(0.0)
    box = plant.AddRigidBody(
        "box", SpatialInertia.SolidBoxWithMass(1.5, *BOX_SIZE))
    half = BOX_SIZE[1] / 2
    left = plant.AddFrame(FixedOffsetFrame(
        "grab_left", box.body_frame(),
        RigidTransform(RollPitchYaw(-np.pi / 2, 0, 0), [0, half, 0])))
    right = plant.AddFrame(FixedOffsetFrame(
        "grab_right", box.body_frame(),
        RigidTransform(RollPitchYaw(np.pi / 2, 0, 0), [0, -half, 0])))
    plant.Finalize()
    return plant, box, [left, right]


def _true_points(X, offset):
    """True grab points and markers (6 each) for box pose X."""
    half = BOX_SIZE[1] / 2
    grab = np.concatenate([X.multiply([0, half, 0]), X.multiply([0, -half, 0])])
    marker = np.concatenate([X.multiply([0, half - offset, 0]),
                             X.multiply([0, -half + offset, 0])])
    return grab, marker


class _MocapRig:
    """A mocap watching a box held at X_WB, its random sources seeded."""

    def __init__(self, config, seed, pads=None):
        plant, box, frames = _box_plant()
        builder = DiagramBuilder()
        self.mocap = builder.AddSystem(Mocap(config, box, frames))
        # The plant's state with the box held at X_WB.
        plant_context = plant.CreateDefaultContext()
        plant.SetFreeBodyPose(plant_context, box, X_WB)
        state = builder.AddSystem(ConstantVectorSource(
            plant.GetPositionsAndVelocities(plant_context)))
        builder.Connect(state.get_output_port(0),
                        self.mocap.GetInputPort("state"))
        if pads is not None:
            src = builder.AddSystem(ConstantVectorSource(np.asarray(pads)))
            builder.Connect(src.get_output_port(0),
                            self.mocap.GetInputPort("pad_positions"))
        # The same RandomSource wiring as add_mocap, without a plant.
        from pydrake.common import RandomDistribution
        from pydrake.systems.primitives import RandomSource
        from drake_handover.systems.mocap import NUM_GAUSSIAN, NUM_UNIFORM
        g = builder.AddSystem(RandomSource(RandomDistribution.kGaussian,
                                           NUM_GAUSSIAN, self.mocap.period()))
        u = builder.AddSystem(RandomSource(RandomDistribution.kUniform,
                                           NUM_UNIFORM, self.mocap.period()))
        builder.Connect(g.get_output_port(0), self.mocap.GetInputPort("noise"))
        builder.Connect(u.get_output_port(0),
                        self.mocap.GetInputPort("uniform"))
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.diagram.SetRandomContext(self.context, RandomGenerator(seed))
        self.simulator = Simulator(self.diagram, self.context)
        self.simulator.Initialize()
        self.mocap_context = self.mocap.GetMyContextFromRoot(self.context)

    def samples(self, n):
        """n consecutive samples: grab (n, 6), markers (n, 6), valid (n, 2)."""
        period = self.mocap.period()
        out = {"grab_points": [], "markers": [], "valid": []}
        for k in range(n):
            self.simulator.AdvanceTo((k + 0.5) * period)
            for name in out:
                out[name].append(self.mocap.GetOutputPort(name).Eval(
                    self.mocap_context).copy())
        return {name: np.array(v) for name, v in out.items()}


def test_noise_mean_and_covariance_match_sigma():
    sigma, n = 0.001, 3000
    config = MocapConfig(noise_std=sigma)
    s = _MocapRig(config, seed=1).samples(n)
    grab, marker = _true_points(X_WB, config.marker_offset)
    assert np.all(s["valid"] == 1.0)
    for measured, truth in ((s["grab_points"], grab), (s["markers"], marker)):
        err = measured - truth
        # Mean: zero within 4 standard errors per axis.
        npt.assert_array_less(np.abs(err.mean(axis=0)), 4 * sigma / np.sqrt(n))
        # Covariance: sigma^2 I over all 6 axes (the two markers independent);
        # the sample variance's relative std is sqrt(2/n) ~ 2.6 %.
        cov = np.cov(err.T)
        npt.assert_allclose(np.diag(cov), sigma**2, rtol=0.12)
        off = cov - np.diag(np.diag(cov))
        npt.assert_array_less(np.abs(off), 0.1 * sigma**2)


def test_grab_points_follow_the_box_pose_without_noise():
    config = MocapConfig(noise_std=0.0)
    s = _MocapRig(config, seed=0).samples(3)
    grab, marker = _true_points(X_WB, config.marker_offset)
    npt.assert_allclose(s["grab_points"], np.tile(grab, (3, 1)), atol=1e-12)
    npt.assert_allclose(s["markers"], np.tile(marker, (3, 1)), atol=1e-12)


def test_orientation_noise_moves_grab_points_across_the_normal_only():
    config = MocapConfig(noise_std=0.0, orientation_noise_std=0.01)
    s = _MocapRig(config, seed=2).samples(1500)
    grab, _ = _true_points(X_WB, config.marker_offset)
    err = (s["grab_points"] - grab)[:, :3]
    normal = X_WB.rotation().matrix()[:, 1]
    along = err @ normal
    across = err - np.outer(along, normal)
    # Along the normal the error is second order: offset * theta^2 / 2.
    assert np.max(np.abs(along)) < 0.2 * config.marker_offset * 0.01
    # offset * sigma_r per perpendicular axis: 1.7 mm, two axes.
    rms = np.sqrt(np.mean(np.sum(across**2, axis=1)) / 2)
    npt.assert_allclose(rms, config.marker_offset * 0.01, rtol=0.1)


def test_occlusion_drops_samples_only_near_an_end_effector():
    config = MocapConfig(occlusion_radius=0.25, occlusion_probability=0.5)
    grab, marker = _true_points(X_WB, config.marker_offset)
    normal = X_WB.rotation().matrix()[:, 1]
    # Left pad 0.20 m from the left marker (0.26 m from the right one);
    # right pad far away.
    pads = np.concatenate([marker[:3] + 0.20 * normal,
                           marker[3:] - 1.0 * normal])
    n = 2000
    s = _MocapRig(config, seed=3, pads=pads).samples(n)
    drop = 1.0 - s["valid"].mean(axis=0)
    assert abs(drop[0] - 0.5) < 4 * np.sqrt(0.25 / n)
    assert drop[1] == 0.0
    # A dropped sample holds the previous value.
    bad = np.flatnonzero(s["valid"][1:, 0] == 0.0) + 1
    npt.assert_array_equal(s["grab_points"][bad, :3],
                           s["grab_points"][bad - 1, :3])
    # Far from both markers: nothing drops.
    far = _MocapRig(config, seed=3, pads=pads + np.tile(normal, 2) * 0.1)
    assert np.all(far.samples(500)["valid"] == 1.0)


def test_same_seed_same_samples():
    config = MocapConfig(outlier_probability=0.05)
    a = _MocapRig(config, seed=7).samples(50)
    b = _MocapRig(config, seed=7).samples(50)
    c = _MocapRig(config, seed=8).samples(50)
    npt.assert_array_equal(a["grab_points"], b["grab_points"])
    assert np.all(np.abs(a["grab_points"] - c["grab_points"]).max(axis=1) > 0)
    # Consecutive samples are fresh draws, not repeats.
    assert np.all(np.abs(np.diff(a["markers"], axis=0)).max(axis=1) > 0)


def test_outliers_appear_at_the_configured_rate():
    sigma, rate, magnitude, n = 0.001, 0.1, 0.03, 3000
    config = MocapConfig(noise_std=sigma, outlier_probability=rate,
                         outlier_magnitude=magnitude)
    s = _MocapRig(config, seed=4).samples(n)
    _, marker = _true_points(X_WB, config.marker_offset)
    dist = np.linalg.norm((s["markers"] - marker).reshape(n, 2, 3), axis=2)
    wrong = dist > 10 * sigma
    assert np.all(np.abs(wrong.mean(axis=0) - rate)
                  < 4 * np.sqrt(rate * (1 - rate) / n))
    # A wrong sample is off by about the configured magnitude.
    assert np.all(np.abs(dist[wrong] - magnitude) < 6 * sigma)


def test_occlusion_outliers_only_while_occluded():
    config = MocapConfig(occlusion_probability=0.0,
                         occlusion_outlier_probability=0.3)
    _, marker = _true_points(X_WB, config.marker_offset)
    normal = X_WB.rotation().matrix()[:, 1]
    pads = np.concatenate([marker[:3] + 0.2 * normal,
                           marker[3:] - 1.0 * normal])
    n = 1500
    s = _MocapRig(config, seed=5, pads=pads).samples(n)
    dist = np.linalg.norm((s["markers"] - marker).reshape(n, 2, 3), axis=2)
    wrong = (dist > 0.01).mean(axis=0)
    assert abs(wrong[0] - 0.3) < 4 * np.sqrt(0.21 / n)
    assert wrong[1] == 0.0


def test_latency_delays_whole_samples_and_holds_between_them():
    base = MocapConfig()
    delayed = MocapConfig(latency_s=3 / base.rate_hz)
    a = _MocapRig(base, seed=9)
    b = _MocapRig(delayed, seed=9)
    assert b.mocap.latency_samples() == 3
    sa, sb = a.samples(20), b.samples(20)
    npt.assert_array_equal(sb["grab_points"][3:], sa["grab_points"][:-3])
    assert np.all(sb["valid"][:3] == 0.0) and np.all(sb["valid"][3:] == 1.0)
    # Zero-order hold: constant within a period.
    t = 20.6 * a.mocap.period()
    a.simulator.AdvanceTo(t)
    y0 = a.mocap.GetOutputPort("grab_points").Eval(a.mocap_context).copy()
    a.simulator.AdvanceTo(t + 0.3 * a.mocap.period())
    npt.assert_array_equal(
        a.mocap.GetOutputPort("grab_points").Eval(a.mocap_context), y0)


def test_sample_port_is_the_four_outputs_at_every_sample():
    """The C++ `sample` port carries exactly grab_points, markers, valid
    and all_valid, through the latency's ring and the occlusion drops."""
    config = MocapConfig(latency_s=2 / MocapConfig().rate_hz,
                         occlusion_probability=0.5)
    pads = _true_points(X_WB, config.marker_offset)[1]   # on the markers
    rig = _MocapRig(config, seed=4, pads=pads)
    port = rig.mocap.GetOutputPort("sample")
    names = ("grab_points", "markers", "valid", "all_valid")
    valid = []
    for k in range(12):
        rig.simulator.AdvanceTo((k + 0.5) * rig.mocap.period())
        joined = np.concatenate([rig.mocap.GetOutputPort(name).Eval(
            rig.mocap_context) for name in names])
        npt.assert_array_equal(port.Eval(rig.mocap_context), joined)
        valid.append(joined[12:15].copy())
    valid = np.array(valid)
    # The drops and the latency's invalid start are both in there.
    assert np.any(valid[:, :2] == 0.0) and np.any(valid[:, :2] == 1.0)
    npt.assert_array_equal(valid[:, 2], np.all(valid[:, :2] > 0.5, axis=1))


def test_add_mocap_wires_a_plant():
    """The helper against a real plant: a free box without gravity."""
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.001)
    box = plant.AddRigidBody(
        "box", SpatialInertia.SolidBoxWithMass(1.5, *BOX_SIZE))
    frames = [plant.AddFrame(FixedOffsetFrame(
        name, box.body_frame(),
        RigidTransform(RollPitchYaw(sign * -np.pi / 2, 0, 0),
                       [0, sign * BOX_SIZE[1] / 2, 0])))
        for name, sign in (("grab_left", 1), ("grab_right", -1))]
    plant.mutable_gravity_field().set_gravity_vector([0, 0, 0])
    plant.Finalize()
    plant.SetDefaultFloatingBaseBodyPose(box, X_WB)
    config = MocapConfig(noise_std=0.0)
    mocap = add_mocap(builder, config, plant, box, frames)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.SetRandomContext(context, RandomGenerator(0))
    sim = Simulator(diagram, context)
    sim.AdvanceTo(0.05)
    grab, _ = _true_points(X_WB, config.marker_offset)
    npt.assert_allclose(mocap.GetOutputPort("grab_points").Eval(
        mocap.GetMyContextFromRoot(context)), grab, atol=1e-9)
    npt.assert_array_equal(mocap.GetOutputPort("all_valid").Eval(
        mocap.GetMyContextFromRoot(context)), [1.0])


def test_bad_mocap_fields_name_the_field():
    with pytest.raises(ScenarioError, match=r"mocap\.occlusion_probability"):
        load_scenario(scenario_text="mocap: {occlusion_probability: 1.5}")
    with pytest.raises(ScenarioError, match=r"mocap\.latency_s"):
        load_scenario(scenario_text="mocap: {latency_s: -0.01}")


# ---------------------------------------------------------------------------
# PadForwardKinematics
# ---------------------------------------------------------------------------

def _two_arm_plant():
    """Two 3-joint planar-ish arms (instances left_arm, right_arm), each
    with a pad_contact frame at its tip: enough to check FK and noise."""
    plant = MultibodyPlant(0.0)
    frames = []
    for name, y in (("left_arm", 0.4), ("right_arm", -0.4)):
        inst = plant.AddModelInstance(name)
        parent = plant.world_frame()
        X_PJ = RigidTransform([0.0, y, 0.3])
        for i in range(3):
            link = plant.AddRigidBody(
                f"link_{i}", inst,
                SpatialInertia.SolidCylinderWithMass(1.0, 0.05, 0.3,
                                                     [0, 0, 1]))
            axis = [0, 0, 1] if i == 0 else [0, 1, 0]
            plant.AddJoint(RevoluteJoint(
                f"joint_{i}", plant.AddFrame(FixedOffsetFrame(
                    f"joint_{i}_parent", parent, X_PJ, inst)),
                link.body_frame(), axis))
            parent = link.body_frame()
            X_PJ = RigidTransform([0.0, 0.0, 0.3])
        frames.append(plant.AddFrame(FixedOffsetFrame(
            "pad_contact", parent,
            RigidTransform(RollPitchYaw(0, np.pi / 2, 0), [0, 0, 0.3]),
            inst)))
    plant.Finalize()
    return plant, frames


def _fk_rig(std, seed, q):
    plant, frames = _two_arm_plant()
    builder = DiagramBuilder()
    fk = add_pad_forward_kinematics(builder, plant, frames, std,
                                    period=0.001)
    x = np.concatenate([q, np.zeros_like(q)])
    src = builder.AddSystem(ConstantVectorSource(x))
    builder.Connect(src.get_output_port(0), fk.GetInputPort("robot_state"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.SetRandomContext(context, RandomGenerator(seed))
    return plant, frames, fk, diagram, context


Q = np.array([0.3, 0.5, -0.7, -0.2, 0.4, 0.6])


def test_pad_forward_kinematics_matches_the_plant():
    plant, frames, fk, _, context = _fk_rig(0.0, 0, Q)
    assert not fk.has_noise_port()
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, Q)
    fkc = fk.GetMyContextFromRoot(context)
    expected = np.concatenate(
        [f.CalcPoseInWorld(pc).translation() for f in frames])
    npt.assert_allclose(fk.GetOutputPort("pad_positions").Eval(fkc),
                        expected, atol=1e-12)
    normals = np.concatenate(
        [f.CalcPoseInWorld(pc).rotation().matrix()[:, 2] for f in frames])
    npt.assert_allclose(fk.GetOutputPort("pad_normals").Eval(fkc), normals,
                        atol=1e-12)


def test_encoder_noise_spreads_pads_by_the_jacobian():
    std, n = 0.002, 1500
    plant, frames, fk, diagram, context = _fk_rig(std, 11, Q)
    assert fk.has_noise_port()
    sim = Simulator(diagram, context)
    fkc = fk.GetMyContextFromRoot(context)
    samples = []
    for k in range(n):
        sim.AdvanceTo((k + 0.5) * 0.001)
        samples.append(fk.GetOutputPort("pad_positions").Eval(fkc).copy())
    samples = np.array(samples)
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, Q)
    from pydrake.multibody.tree import JacobianWrtVariable
    J = np.vstack([plant.CalcJacobianTranslationalVelocity(
        pc, JacobianWrtVariable.kQDot, f, [0, 0, 0], plant.world_frame(),
        plant.world_frame()) for f in frames])
    expected_cov = std**2 * J @ J.T
    cov = np.cov(samples.T)
    scale = np.sqrt(np.outer(np.diag(expected_cov), np.diag(expected_cov)))
    npt.assert_allclose(np.diag(cov), np.diag(expected_cov), rtol=0.15)
    npt.assert_array_less(np.abs(cov - expected_cov), 0.15 * scale + 1e-12)


def test_in_the_world_fk_pads_and_mocap_agree_with_the_world_plant():
    """Wired by add_world: the pads' FK from `robot_state` (the arms-only
    control plant) equals the world plant's own pad frames, and the mocap's
    grab points (noise off) equal the world plant's grab frames."""
    from drake_handover.chains.station import add_world
    scenario = load_scenario(scenario_text=(
        "kind: world\nmocap: {noise_std: 0.0}\n"
        "world: {left_arm: {xyz: [0, 0.4, 0], q0: [0.3, 0.4, 0.1, -1.5, "
        "0.2, 0.5, 0.3]}, right_arm: {xyz: [0, -0.4, 0], q0: [-0.3, 0.4, "
        "-0.1, -1.5, -0.2, 0.5, -0.3]}}"))
    builder = DiagramBuilder()
    world = add_world(builder, scenario)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.SetRandomContext(context, RandomGenerator(0))
    sim = Simulator(diagram, context)
    sim.Initialize()
    plant_context = world.plant.GetMyContextFromRoot(context)
    pads = np.concatenate([f.CalcPoseInWorld(plant_context).translation()
                           for f in world.pads])
    fk = world.ports["pad_positions"]
    npt.assert_allclose(fk.Eval(fk.get_system().GetMyContextFromRoot(
        context)), pads, atol=1e-9)
    grabs = np.concatenate([f.CalcPoseInWorld(plant_context).translation()
                            for f in world.grabs])
    mocap_context = world.mocap.GetMyContextFromRoot(context)
    npt.assert_allclose(world.mocap.GetOutputPort("grab_points").Eval(
        mocap_context), grabs, atol=1e-9)
    markers = np.concatenate([
        f.CalcPoseInWorld(plant_context).translation()
        for f in (world.marker_left, world.marker_right)])
    npt.assert_allclose(world.mocap.GetOutputPort("markers").Eval(
        mocap_context), markers, atol=1e-9)
    # The world's ports are C++ splits of the FK's and the mocap's one
    # vector each: the same values as the systems' own ports.
    fk_system = diagram.GetSubsystemByName("pad_forward_kinematics")
    for name, system, port in [
            ("pad_positions", fk_system, "pad_positions"),
            ("pad_normals", fk_system, "pad_normals"),
            ("mocap_grab_points", world.mocap, "grab_points"),
            ("mocap_markers", world.mocap, "markers"),
            ("mocap_valid", world.mocap, "valid"),
            ("mocap_all_valid", world.mocap, "all_valid")]:
        split = world.ports[name]
        npt.assert_array_equal(
            split.Eval(split.get_system().GetMyContextFromRoot(context)),
            system.GetOutputPort(port).Eval(
                system.GetMyContextFromRoot(context)))
