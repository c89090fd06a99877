"""The person's hands on the box: numerics only (numpy, no Drake).

HandoverSim (Chao et al., ICRA 2022) counts any robot contact with the
person's hand as a failure; our person (systems/operator.py) is a force on
the box, so its hands are added as geometry: two hand-sized boxes lying flat
on one face of the box (`operator.hand_face`; the robots' pads grab the +-y
faces).

  hand_offsets(box_size, face, hand_size, spacing)
      X_BH (4 x 4) of each hand in the box frame: the palm flat on the face
      (its thickness along the face normal, just outside the face), the two
      hands `spacing` apart across the face (along y, or along x on the
      +-y faces), the fingers along the remaining axis; when the fingers lie
      along x (the +-z faces) the wrists are at the person's +x edge.
  hands_frame(holding, X_box, p_target, latch)
      the frame F the hands are posed in (X_WH = X_WF X_BH) and the latch:
      while the person holds the box F is the box's frame; from the first
      sample they do not, F keeps the box's rotation and offset from the
      person's hand target at that sample and moves with the target (the
      operator's withdrawal after the release); never held yet (a
      take-back's reach before the grip), F is at the target in the box's
      rotation.

Units SI.  Layer: numerics.
"""

from __future__ import annotations

import numpy as np

#: The faces `hand_face` may name, in the box's frame.
FACES = ("+x", "-x", "+y", "-y", "+z", "-z")


def hand_offsets(box_size, face: str, hand_size, spacing: float
                 ) -> list[np.ndarray]:
    """The two hands' poses X_BH (4 x 4) in the box frame (module doc).
    The hand frame: x along the fingers, y across the hand, z the palm's
    normal pointing out of the box."""
    if face not in FACES:
        raise ValueError(f"face {face!r}; allowed: {', '.join(FACES)}")
    half = 0.5 * np.asarray(box_size, dtype=float)
    length, width, thickness = (float(v) for v in hand_size)
    normal_axis = "xyz".index(face[1])
    sign = 1.0 if face[0] == "+" else -1.0
    spread_axis = 1 if normal_axis != 1 else 0
    finger_axis = 3 - normal_axis - spread_axis
    eye = np.eye(3)
    n, across, fingers = (sign * eye[normal_axis], eye[spread_axis],
                          eye[finger_axis])
    # x along the fingers, z out of the box, y completing a right-handed
    # frame.
    R = np.column_stack([fingers, np.cross(n, fingers), n])
    centre = n * (half[normal_axis] + 0.5 * thickness)
    if finger_axis == 0:
        # Palms under (or on top of) the box reach in from the person's
        # side: the wrists at the +x edge.
        centre = centre + fingers * (half[0] - 0.5 * length)
    offsets = []
    for side in (1.0, -1.0):
        X = np.eye(4)
        X[:3, :3] = R
        X[:3, 3] = centre + side * 0.5 * spacing * across
        offsets.append(X)
    return offsets


def hands_frame(holding: bool, R_box, p_box, p_target, latch):
    """(R_WF, p_WF, latch) at one sample (module doc); None for R_WF and
    p_WF: unchanged since the last sample.

    R_box (3 x 3), p_box (3): the box's pose; p_target (3): the person's
    hand target (where their hand puts the box's origin), only read while
    not holding.  latch: None before the first sample, else (was_holding,
    R_l, d): the rotation and the offset from the target latched at the
    last change from holding to not."""
    if holding:
        return R_box, p_box, (True, None, None)
    if latch is None:
        # Not holding from the start (a take-back's reach): the hands are
        # at the target, in the box's rotation now.
        latch = (False, np.asarray(R_box, float), np.zeros(3))
    elif latch[0]:
        # The first sample after letting go: keep the box's rotation and
        # its offset from the target now.
        latch = (False, np.asarray(R_box, float),
                 np.asarray(p_box, float) - p_target)
    _, R_l, d = latch
    return R_l, p_target + d, latch
