"""The take-back job's section (kind: takeback, jobs/takeback.py): the
taking person's seeded path (the presentation is the hold job's start,
`hold.switch_time_s`, `lift_*`), the support estimator
(support.py), the release rule and the opening (takeback_phases.py).
Each field's doc comment states what its `spec` allows.  Layer: bottom.
"""

import typing
from dataclasses import dataclass

from drake_handover.scenario.fields import spec

RELEASE_RULES = ("confidence", "timer", "raw_threshold")


@dataclass
class TakebackConfig:
    """The take-back."""
    # The taking person starts reaching at this time, s (>= 0) ...
    reach_start_s: float = spec(1.5, ge=0)
    # ... plus a seeded U(0, this), s (>= 0).
    reach_start_jitter_s: float = spec(0.3, ge=0)
    # Where the hand starts, relative to the box [x, y, z], m.
    reach_from: typing.List[float] = spec([0.35, 0.05, 0.1], length=3)
    # Nominal duration of the minimum-jerk reach, s (> 0).
    reach_duration_s: float = spec(0.6, gt=0)
    # Seeded speed variation of the reach: its duration is scaled by 1 + U(-v, v); in [0, 0.9].
    speed_variation: float = spec(0.3, ge=0, le=0.9)
    # After taking hold the person waits U(lo, hi) before lifting, s (each >= 0).
    grip_delay_s: typing.List[float] = spec([0.1, 0.4], length=2, ge=0)
    # The person lifts the box this much, m (in [0, 0.5]) ...
    take_lift_m: float = spec(0.1, ge=0, le=0.5)
    # ... and pulls it this far horizontally, m (in [0, 1]) ...
    pull_m: float = spec(0.2, ge=0, le=1)
    # ... along +x turned by U(-a, a) about z, degrees (in [0, 90]) ...
    pull_yaw_deg: float = spec(30.0, ge=0, le=90)
    # ... at a seeded mean speed U(lo, hi), m/s (each > 0).
    lift_speed: typing.List[float] = spec([0.15, 0.35], length=2, gt=0)
    # The person's feed-forward share of the weight ramps to 1 over this, from the lift's start, s (> 0).
    share_ramp_s: float = spec(0.3, gt=0)
    # Probability that the person takes hold and hesitates before lifting, in [0, 1].
    hesitation_probability: float = spec(0.2, ge=0, le=1)
    # The hesitation lasts U(lo, hi), s (each > 0).
    hesitation_duration_s: typing.List[float] = spec([1.0, 2.0], length=2,
                                                     gt=0)
    # While hesitating the person carries U(lo, hi) of the weight, in [0, 1].
    hesitation_share: typing.List[float] = spec([0.05, 0.25], length=2,
                                                ge=0, le=1)
    # Bandwidth K of the momentum observer (support.py eq. 1), 1/s (> 0).
    observer_gain: float = spec(60.0, gt=0)
    # Per-sample std of the observer's share, calibrated (> 0).
    observer_noise_std: float = spec(0.02, gt=0)
    # Fuse the mocap's share (the box rising against the object impedance): true or false.
    use_mocap: bool = spec(True)
    # The release fraction f: release when the robots' share is below it, in (0, 1).
    fraction: float = spec(0.3, gt=0, lt=1)
    # The support window T_k, samples at 1 kHz (>= 2; at most 10000).
    window: int = spec(20, ge=2, cap=10000,
                      why="the window is a ring buffer in the state")
    # sigma_w of support.py eq. (2): the calibrated std of the window mean (>= 0).
    window_noise_std: float = spec(0.03, ge=0)
    # The release rule: confidence, timer or raw_threshold.
    release_rule: str = spec("confidence", choices=RELEASE_RULES)
    # delta_p of the release rule, in (0, 1).
    entry_threshold: float = spec(0.99, gt=0, lt=1)
    # The timer baseline releases this long after the person takes hold, s (>= 0).
    timer_s: float = spec(0.3, ge=0)
    # The squeeze ramps down over this, s (> 0).
    squeeze_ramp_s: float = spec(0.15, gt=0)
    # The pads open this far along their normals, m (> 0) ...
    open_m: float = spec(0.04, gt=0)
    # ... over this, s (> 0).
    open_duration_s: float = spec(0.3, gt=0)
    # After the exit u2 retreats this much further out, m (>= 0) ...
    retreat_m: float = spec(0.1, ge=0)
    # ... and this much up, m (>= 0) ...
    retreat_lift_m: float = spec(0.05, ge=0)
    # ... over this, s (> 0).
    retreat_duration_s: float = spec(1.0, gt=0)
    # The exit threshold delta_p_exit of the per-pad contact criteria, in [0, 1).
    exit_threshold: float = spec(0.5, ge=0, lt=1)
    # delta_p of the per-pad contact criteria (the contact/free selector), in (0, 1).
    contact_entry_threshold: float = spec(0.99, gt=0, lt=1)
    # delta_p_exit of the release rule's hysteresis, in [0, entry_threshold].
    release_exit_threshold: float = spec(0.5, ge=0, le="entry_threshold")
    # The release rules the Monte Carlo compares (each confidence, timer or raw_threshold; at most 3).
    montecarlo_release_rules: typing.List[str] = spec(
        ["confidence", "timer", "raw_threshold"], choices=RELEASE_RULES,
        max_length=3, why="each one is a simulation per seed")
    # Period of the logs behind the metrics and plots, s (> 0).
    log_period_s: float = spec(0.002, gt=0)
