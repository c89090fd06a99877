"""The flat state of one window of eq. (8) (`state_layout`), shared by
`bank.WindowBank` and `scalar.ScalarWindow`.

Layer: numerics.
"""

from __future__ import annotations

import math

from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.control.packing import packed_slices


def state_layout(params: ConfidenceParams) -> dict[str, slice]:
    """The named slices of one window's flat state (the ConfidenceEstimator's
    discrete state): buf (T_k * d, the ring), streak ((ceil(T_k / 2) - 1)
    * d, the gate's rejected samples in a row), sum_x (d), sum_x2, sum_r,
    sum_r2, count, head, since_resum, rejected, gap (updates since the last
    valid sample), held (the last full-window P), last_distance (the
    measured distance), probability, estimate."""
    T, d = params.window, params.dim
    return packed_slices((
        ("buf", T * d), ("streak", (_streak(T) - 1) * d), ("sum_x", d),
        ("sum_x2", 1), ("sum_r", 1), ("sum_r2", 1), ("count", 1),
        ("head", 1), ("since_resum", 1), ("rejected", 1), ("gap", 1),
        ("held", 1), ("last_distance", 1), ("probability", 1),
        ("estimate", 1)))[0]


def _streak(window: int) -> int:
    """ceil(T_k / 2): the median gate's rejections in a row that restart a
    window (from those rejected samples: the evidence that the world
    moved)."""
    return int(math.ceil(window / 2.0))
