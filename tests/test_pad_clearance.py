"""The waiting pads' clearance from the incoming box (planning/pad_clearance):
a box coming in to one side of the virtual object pushes the pad on that
side out of its face, a far box pushes nothing, the push is gone where the
virtual object meets the box, and its rates are its time derivatives."""

import math

import numpy as np
import pytest

from drake_handover.planning.pad_clearance import face_clearance

A = (0.0, 1.0, 0.0)                 # grab axis: +y (the left pad's side)
H, S, OPENING, C = 0.2, 0.006, 0.08, 0.02
R, L = math.hypot(0.15, 0.15), 0.15


def pushes(d, d_rate=(0.0, 0.0, 0.0), f=1.0, f_rate=0.0, clearance=C):
    return face_clearance(d, d_rate, A, f, f_rate, OPENING, clearance, R, L)


def lateral(d, push_l, push_r, f=1.0):
    """Each pad's place outside the box's own face along its outward axis
    (e = d . a, d = x^e - x^v)."""
    e = d[1]
    reach = H + S + OPENING * f
    return reach + push_l - e, reach + push_r + e


@pytest.mark.parametrize("e", [0.07, 0.12, 0.17])
def test_a_box_to_one_side_pushes_that_pad_out_of_its_face(e):
    d = (0.05, e, -0.03)            # near: across the axis within R
    pl, pr, _, _ = pushes(d)
    s_l, s_r = lateral(d, pl, pr)
    assert s_l >= H + S + C - 1e-12          # the left pad clears the face
    assert pr == 0.0 and s_r > H + S + C     # the right one was clear
    # and the box on the other side pushes the other pad, mirrored
    pl2, pr2, _, _ = pushes((0.05, -e, -0.03))
    assert pl2 == 0.0 and pr2 == pytest.approx(pl)


def test_a_box_still_far_across_the_axis_pushes_nothing():
    # 0.5 m ahead of the virtual object, its offset along a turned axis
    # (the lag of a turned box) pushes no pad out.
    assert pushes((-0.5, 0.2, 0.0)) == (0.0, 0.0, 0.0, 0.0)
    # and the push fades in between R and R + L
    near = pushes((-(R - 0.01), 0.2, 0.0))[0]
    mid = pushes((-(R + 0.5 * L), 0.2, 0.0))[0]
    assert near > mid > 0.0


def test_no_push_where_the_virtual_object_meets_the_box_or_when_off():
    assert pushes((0.0, 0.0, 0.0), f=0.0) == (0.0, 0.0, 0.0, 0.0)
    assert pushes((0.0, 0.04, 0.0), f=1.0) == (0.0, 0.0, 0.0, 0.0)
    assert pushes((0.0, 0.2, 0.0), clearance=0.0) == (0.0, 0.0, 0.0, 0.0)


def test_the_rates_are_the_pushes_time_derivatives():
    def d_of(t):
        return (-0.3 + 0.4 * t, 0.05 + 0.1 * t, 0.02 * math.sin(3 * t))

    def rate_of(t):
        return (0.4, 0.1, 0.06 * math.cos(3 * t))

    def f_of(t):
        return 0.9 - 0.5 * t

    h = 1e-6
    for t in np.linspace(0.0, 1.0, 21):
        pl, pr, rl, rr = pushes(d_of(t), rate_of(t), f_of(t), -0.5)
        pl1, pr1, _, _ = pushes(d_of(t + h), rate_of(t + h), f_of(t + h))
        pl0, pr0, _, _ = pushes(d_of(t - h), rate_of(t - h), f_of(t - h))
        if min(pl1, pl0) > 0.0 or max(pl1, pl0) == 0.0:   # (not at a kink)
            assert rl == pytest.approx((pl1 - pl0) / (2 * h), abs=1e-6)
        if min(pr1, pr0) > 0.0 or max(pr1, pr0) == 0.0:
            assert rr == pytest.approx((pr1 - pr0) / (2 * h), abs=1e-6)
