"""hand_path.TakePath: the taking person's seeded path."""

import numpy as np
import numpy.testing as npt
import pytest

from drake_handover.planning.hand_path import TAKE_DRAWS, TakePath

KW = dict(p_grip=[0.6, 0.0, 0.72], reach_from=[0.3, 0.0, 0.1],
          reach_start_s=1.0, reach_start_jitter_s=0.2, reach_duration_s=0.6,
          speed_variation=0.3, grip_delay_s=[0.1, 0.3], lift_m=0.1,
          pull_m=0.2, pull_yaw_deg=30.0, lift_speed=[0.2, 0.4],
          share_ramp_s=0.3, hesitation_probability=0.2,
          hesitation_duration_s=[1.0, 2.0], hesitation_share=[0.05, 0.25])


def test_mid_draws_give_the_nominal_path():
    u = np.full(TAKE_DRAWS, 0.5)
    p = TakePath.from_draws(u, **KW)
    npt.assert_allclose(p.reach_start_s, 1.1)
    npt.assert_allclose(p.t_grip, 1.7)
    npt.assert_allclose(p.lift_start_s, 1.9)
    npt.assert_allclose(p.lift, [0.2, 0.0, 0.1], atol=1e-12)
    npt.assert_allclose(p.lift_duration_s, np.hypot(0.2, 0.1) / 0.3)
    assert not p.hesitating and p.hold_share == 0.0
    npt.assert_allclose(p.reach(1.1), [0.9, 0.0, 0.82])
    npt.assert_allclose(p.reach(1.7), [0.6, 0.0, 0.72])
    o, v = p.offset(1.9)
    npt.assert_allclose(o, 0.0)
    o, v = p.offset(1.9 + p.lift_duration_s)
    npt.assert_allclose(o, p.lift)
    npt.assert_allclose(v, 0.0, atol=1e-12)
    o, v = p.offset(1.9 + 0.5 * p.lift_duration_s)
    npt.assert_allclose(o, 0.5 * p.lift)
    npt.assert_allclose(v, 1.875 * p.lift / p.lift_duration_s)
    assert p.share(1.6) == 0.0 and p.share(1.8) == 0.0
    assert p.share(1.9 + 0.31) == 1.0


def test_hesitation_holds_a_small_share_and_delays_the_lift():
    u = np.full(TAKE_DRAWS, 0.5)
    u[5], u[6], u[7] = 0.1, 0.5, 1.0
    p = TakePath.from_draws(u, **KW)
    assert p.hesitating
    npt.assert_allclose(p.lift_start_s, 1.9 + 1.5)
    npt.assert_allclose(p.hold_share, 0.25)
    assert p.share(1.8) == 0.25 and p.share(3.3) == 0.25
    npt.assert_allclose(p.offset(3.3)[0], 0.0)


def test_pull_direction_and_bad_draws():
    u = np.full(TAKE_DRAWS, 0.5)
    u[4] = 1.0
    p = TakePath.from_draws(u, **KW)
    npt.assert_allclose(np.degrees(np.arctan2(p.lift[1], p.lift[0])), 30.0)
    with pytest.raises(ValueError, match="draws"):
        TakePath.from_draws(u[:-1], **KW)
