"""The person's hands (person_hands.py, systems/person_hands.py): where
they sit on the box, and the block on its own context (FixValue): they
follow the box while the person holds it, then move with the person's hand
target from where they let go."""

import numpy as np
import pytest

from pydrake.geometry import SceneGraph
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_handover.scene.hands import hand_offsets, hands_frame
from drake_handover.systems.person_hands import PersonHands

BOX = [0.3, 0.4, 0.3]
HAND = [0.18, 0.09, 0.03]


def _corners(X, size):
    half = 0.5 * np.asarray(size)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                      for sz in (-1, 1)])
    return (X[:3, :3] @ (signs * half).T).T + X[:3, 3]


def test_default_palms_are_under_the_box_clear_of_the_grab_faces():
    offsets = hand_offsets(BOX, "-z", HAND, 0.2)
    assert len(offsets) == 2
    for X in offsets:
        c = _corners(X, HAND)
        # Flat under the bottom, touching it, 3 cm thick.
        assert c[:, 2].max() == pytest.approx(-0.15)
        assert c[:, 2].min() == pytest.approx(-0.18)
        # Inside the bottom's footprint across y: the +-y faces (the pads')
        # stay free; the wrists at the person's +x edge.
        assert np.abs(c[:, 1]).max() < 0.2 - 0.05
        assert c[:, 0].max() == pytest.approx(0.15)
        assert np.allclose(X[:3, :3] @ X[:3, :3].T, np.eye(3))
        assert np.linalg.det(X[:3, :3]) == pytest.approx(1.0)
    assert [X[1, 3] for X in offsets] == pytest.approx([0.1, -0.1])


def test_hands_on_a_grab_face_lie_on_it():
    for X in hand_offsets(BOX, "+y", HAND, 0.0):
        c = _corners(X, HAND)
        assert c[:, 1].min() == pytest.approx(0.2)
        assert c[:, 1].max() == pytest.approx(0.23)
    with pytest.raises(ValueError, match="allowed"):
        hand_offsets(BOX, "y", HAND, 0.1)


def test_hands_frame_follows_the_box_then_the_target_from_the_release():
    R = RotationMatrix(RollPitchYaw(0.0, 0.0, 0.2)).matrix()
    p_box, target = np.array([0.6, 0.0, 0.7]), np.array([0.6, 0.0, 0.69])
    R_F, p_F, latch = hands_frame(True, R, p_box, None, None)
    assert np.array_equal(p_F, p_box) and np.array_equal(R_F, R)
    # Let go: the box's pose then, moving with the target afterwards, even
    # as the robots turn and carry the box away.
    R_F, p_F, latch = hands_frame(False, R, p_box, target, latch)
    assert np.allclose(p_F, p_box)
    R_F, p_F, latch = hands_frame(False, np.eye(3), p_box + [0, 0, 0.2],
                                  target + [0.3, 0, 0], latch)
    assert np.allclose(p_F, p_box + [0.3, 0, 0]) and np.allclose(R_F, R)
    # Never held (a take-back's reach): at the target.
    _, p_F, _ = hands_frame(False, R, p_box, target + [0.3, 0, 0.1], None)
    assert np.allclose(p_F, target + [0.3, 0, 0.1])


def _box_state(p, yaw=0.0):
    return np.concatenate([[np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)], p,
                           np.zeros(6)])


def test_block_samples_the_box_and_withdraws_with_the_target():
    scene_graph = SceneGraph()
    hands = PersonHands(scene_graph, hand_offsets(BOX, "-z", HAND, 0.2),
                        HAND, period=0.01)
    assert len(hands.geometry_ids) == 2
    # Illustration (Meshcat) and proximity (the clearance query) roles.
    inspector = scene_graph.model_inspector()
    for gid in hands.geometry_ids:
        assert inspector.GetIllustrationProperties(gid) is not None
        assert inspector.GetProximityProperties(gid) is not None
    ctx = hands.CreateDefaultContext()
    box, target, holding = (hands.GetInputPort(n) for n in
                            ("box_state", "hand_target", "holding"))
    frame = hands.GetOutputPort("frame")

    def step(p_box, p_target, held, yaw=0.0):
        box.FixValue(ctx, _box_state(p_box, yaw))
        target.FixValue(ctx, p_target)
        holding.FixValue(ctx, [1.0 if held else 0.0])
        ctx.SetDiscreteState(hands.EvalUniquePeriodicDiscreteUpdate(ctx))
        f = frame.Eval(ctx)
        return f[:3], f[3:].reshape(3, 3)

    p, R = step([0.6, 0.0, 0.7], [0.6, 0.0, 0.69], True, yaw=0.1)
    assert p == pytest.approx([0.6, 0.0, 0.7])
    assert R == pytest.approx(RotationMatrix.MakeZRotation(0.1).matrix())
    # The pose SceneGraph reads is the sampled frame.
    poses = hands.GetOutputPort("geometry_pose").Eval(ctx)
    X = poses.value(poses.ids()[0])
    assert X.translation() == pytest.approx([0.6, 0.0, 0.7])
    # Released: the box's last pose, then moving with the target only.
    p, _ = step([0.6, 0.0, 0.71], [0.6, 0.0, 0.69], False)
    assert p == pytest.approx([0.6, 0.0, 0.71])
    p, R = step([0.3, 0.3, 0.9], [0.9, 0.0, 0.69], False)
    assert p == pytest.approx([0.9, 0.0, 0.71])
    assert R == pytest.approx(RotationMatrix.MakeZRotation(0.0).matrix())
