"""The simulated person's hand path: numerics only (numpy, no Drake).

A minimum-jerk approach (Flash & Hogan, 1985) from the box's start pose into
the hand-over region, time-warped by smooth hesitations, plus a slow sway of
a few centimetres; and, after letting go, a minimum-jerk withdrawal.  The
paper (Section IV) only says that a person hands the box over; this path is
our model of that person, so that the mocap sees a natural, slightly wobbling
motion rather than a straight line.

All seeded variation enters through a vector of i.i.d. U(0, 1) draws
(`HandPath.from_draws`), so that the Drake wrapper can take them from a
random input port seeded by `SetRandomContext`.
"""

from dataclasses import dataclass

import math

import numpy as np

from drake_handover.planning.trajectories import min_jerk

# Number of U(0, 1) draws used for each hesitation slot: active?, where,
# how long, how deep.
DRAWS_PER_HESITATION = 4
# Draws other than hesitations: end point (3), speed (1), sway phase (4),
# sway frequency (4).
BASE_DRAWS = 12


def num_draws(hesitation_count: int) -> int:
    """The length of the draw vector `HandPath.from_draws` consumes."""
    return BASE_DRAWS + DRAWS_PER_HESITATION * hesitation_count


def _bump_integral(t: float, start: float, width: float):
    """The integral over [start, t] of the raised-cosine bump
    0.5 (1 - cos(2 pi u)), u = (t - start) / width on [0, 1] (zero outside),
    and the bump itself at t."""
    u = (t - start) / width
    if u <= 0.0:
        return 0.0, 0.0
    if u >= 1.0:
        return 0.5 * width, 0.0
    return (0.5 * width * (u - math.sin(2.0 * math.pi * u) / (2.0 * math.pi)),
            0.5 * (1.0 - math.cos(2.0 * math.pi * u)))


@dataclass(frozen=True)
class Hesitation:
    """A smooth slowdown of the path: the path's speed drops by `depth`
    (1: a full stop) at the middle of [start_s, start_s + duration_s]."""
    start_s: float
    duration_s: float
    depth: float


@dataclass(frozen=True)
class HandPath:
    """The hand's position p(t) and yaw(t) before letting go.

    p(t) = p0 + (p1 - p0) min_jerk(theta(t) / T) + ramp(t) sway(t), and
    yaw(t) = yaw_end min_jerk(theta(t) / T) + ramp(t) yaw_sway(t), where
    theta(t) = t - t_delay - sum_h depth_h * integral(bump_h) is the path's
    own clock (hesitations slow it smoothly, so velocity stays continuous),
    and ramp(t) = min_jerk(t / sway_ramp_s) fades the sway in so the hand
    starts exactly at the box.
    """
    p0: np.ndarray                      # start position (3,)
    p1: np.ndarray                      # end position (3,)
    start_delay_s: float
    duration_s: float                   # T of the min-jerk segment
    hesitations: tuple                  # of Hesitation
    sway_amplitude: float               # metres, per axis
    sway_frequency_hz: np.ndarray       # (3,) per axis
    sway_phase: np.ndarray              # (3,) radians
    sway_yaw: float                     # radians
    sway_yaw_frequency_hz: float
    sway_yaw_phase: float
    sway_ramp_s: float = 1.0
    yaw_end: float = 0.0                # radians, turned over the approach

    @staticmethod
    def from_draws(draws, p0, centre, half_extent, start_delay_s,
                   duration_s, speed_variation, hesitation_probability,
                   hesitation_duration_s, hesitation_depth, sway_amplitude,
                   sway_frequency_hz, sway_yaw, yaw_end=0.0):
        """Map U(0, 1) draws (length `num_draws(k)`, k hesitation slots) to
        a path: end point uniform in centre +- half_extent; duration
        duration_s * (1 + speed_variation * U(-1, 1)); each slot active with
        hesitation_probability, placed uniformly within the approach, of a
        duration uniform in hesitation_duration_s = [lo, hi] and a depth
        uniform in [depth/2, depth]; sway frequencies within +-30 %."""
        u = np.asarray(draws, dtype=float)
        k = (len(u) - BASE_DRAWS) // DRAWS_PER_HESITATION
        if len(u) != num_draws(k) or k < 0:
            raise ValueError(f"draws has {len(u)} entries; allowed: "
                             f"{BASE_DRAWS} + {DRAWS_PER_HESITATION}*k")
        p0 = np.asarray(p0, dtype=float)
        p1 = (np.asarray(centre, dtype=float)
              + (2.0 * u[0:3] - 1.0) * np.asarray(half_extent, dtype=float))
        duration = duration_s * (1.0 + speed_variation * (2.0 * u[3] - 1.0))
        phase = 2.0 * np.pi * u[4:8]
        freq = sway_frequency_hz * (0.7 + 0.6 * u[8:12])
        lo, hi = hesitation_duration_s
        hes = []
        for i in range(k):
            a, b, c, e = u[BASE_DRAWS + DRAWS_PER_HESITATION * i:
                           BASE_DRAWS + DRAWS_PER_HESITATION * (i + 1)]
            if a >= hesitation_probability:
                continue
            width = lo + (hi - lo) * c
            # Start somewhere in the middle 80 % of the approach.
            start = start_delay_s + duration * (0.1 + 0.8 * b) - 0.5 * width
            hes.append(Hesitation(float(start), float(width),
                                  float(hesitation_depth * (0.5 + 0.5 * e))))
        # Hesitations never overlap (so the path's clock never runs
        # backwards): a later one starts when the previous one ends.
        hes.sort(key=lambda h: h.start_s)
        for i in range(1, len(hes)):
            end = hes[i - 1].start_s + hes[i - 1].duration_s
            if hes[i].start_s < end:
                hes[i] = Hesitation(end, hes[i].duration_s, hes[i].depth)
        return HandPath(p0=p0, p1=p1, start_delay_s=float(start_delay_s),
                        duration_s=float(duration), hesitations=tuple(hes),
                        sway_amplitude=float(sway_amplitude),
                        sway_frequency_hz=freq[:3], sway_phase=phase[:3],
                        sway_yaw=float(sway_yaw),
                        sway_yaw_frequency_hz=float(freq[3]),
                        sway_yaw_phase=float(phase[3]),
                        yaw_end=float(yaw_end))

    def path_clock(self, t: float) -> float:
        """theta(t): time along the min-jerk segment, hesitations removed."""
        return self._clock_and_rate(t)[0]

    def _clock_and_rate(self, t: float):
        theta = t - self.start_delay_s
        rate = 1.0
        for h in self.hesitations:
            if t <= h.start_s:
                break               # this one and the later ones: not yet
            integral, bump = _bump_integral(t, h.start_s, h.duration_s)
            theta -= h.depth * integral
            rate -= h.depth * bump
        return theta, rate

    def arrival_time(self) -> float:
        """When the min-jerk segment ends (the sway goes on): the t with
        theta(t) = T (theta is non-decreasing; bisection to 1e-9 s)."""
        lo = self.start_delay_s + self.duration_s
        hi = lo + sum(0.5 * h.depth * h.duration_s for h in self.hesitations)
        if hi == lo:
            return lo
        while hi - lo > 1e-9:
            mid = 0.5 * (lo + hi)
            if self._clock_and_rate(mid)[0] < self.duration_s:
                lo = mid
            else:
                hi = mid
        return hi

    def __post_init__(self):
        # Plain-float copies for `evaluate`, which runs at every plant step.
        object.__setattr__(self, "_scalars", (
            tuple(float(x) for x in self.p0),
            tuple(float(x) for x in np.asarray(self.p1) - self.p0),
            tuple(2.0 * math.pi * float(f) for f in self.sway_frequency_hz),
            tuple(float(x) for x in self.sway_phase),
            tuple(math.sin(float(x)) for x in self.sway_phase),
            2.0 * math.pi * self.sway_yaw_frequency_hz,
            math.sin(self.sway_yaw_phase)))

    def evaluate(self, t: float):
        """(p, v, yaw, yaw_rate) at time t, analytically: position (3,) and
        velocity (3,) in the world; yaw about world z added to the start
        orientation, and its rate.  The sway is
        A (sin(2 pi f t + phi) - sin(phi)) per axis, faded in by
        min_jerk(t / sway_ramp_s) so that the hand starts at the box."""
        p, v, yaw, yaw_rate = self.evaluate_floats(t)
        return np.array(p), np.array(v), yaw, yaw_rate

    def evaluate_floats(self, t: float):
        """`evaluate` as plain floats: (p as a 3-list, v as a 3-list, yaw,
        yaw_rate), for the per-step force of the Drake wrapper."""
        # `_clock_and_rate`, written out (the hesitations' terms are exact
        # zeros before they start).
        theta, theta_rate = t - self.start_delay_s, 1.0
        for h in self.hesitations:
            if t <= h.start_s:
                break
            integral, bump = _bump_integral(t, h.start_s, h.duration_s)
            theta -= h.depth * integral
            theta_rate -= h.depth * bump
        s, ds, _ = min_jerk(theta / self.duration_s)
        ds *= theta_rate / self.duration_s
        ramp, dramp, _ = min_jerk(t / self.sway_ramp_s)
        dramp /= self.sway_ramp_s
        p0, delta, omega, phase, sin_phase, omega_yaw, sin_phase_yaw = \
            self._scalars
        a = self.sway_amplitude
        p, v = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        for i in range(3):
            arg = omega[i] * t + phase[i]
            sway = a * (math.sin(arg) - sin_phase[i])
            dsway = a * omega[i] * math.cos(arg)
            p[i] = p0[i] + delta[i] * s + ramp * sway
            v[i] = delta[i] * ds + dramp * sway + ramp * dsway
        arg = omega_yaw * t + self.sway_yaw_phase
        yaw_sway = self.sway_yaw * (math.sin(arg) - sin_phase_yaw)
        dyaw_sway = self.sway_yaw * omega_yaw * math.cos(arg)
        return (p, v, self.yaw_end * s + ramp * yaw_sway,
                self.yaw_end * ds + dramp * yaw_sway + ramp * dyaw_sway)

    def position(self, t: float) -> np.ndarray:
        return self.evaluate(t)[0]

    def velocity(self, t: float) -> np.ndarray:
        return self.evaluate(t)[1]

    def yaw(self, t: float) -> float:
        return self.evaluate(t)[2]

    def yaw_rate(self, t: float) -> float:
        return self.evaluate(t)[3]


def withdrawal(p_release, direction, distance, duration_s, t_since):
    """The hand's position t_since seconds after letting go: a minimum-jerk
    retreat of `distance` along the unit `direction`, and its velocity."""
    shape, rate = min_jerk(t_since / duration_s)[:2]
    d = np.asarray(direction, dtype=float)
    return (np.asarray(p_release, dtype=float) + distance * shape * d,
            (distance * rate / duration_s) * d)


# ---------------------------------------------------------------------------
# The take-back: the person reaches in, takes hold, lifts away.
# ---------------------------------------------------------------------------

#: U(0, 1) draws `TakePath.from_draws` consumes: start delay, reach speed,
#: grip delay, lift speed, pull direction, hesitation?, its duration, its
#: share.
TAKE_DRAWS = 8


@dataclass(frozen=True)
class TakePath:
    """The taking person's hand, relative to where it takes hold.

    * reach: a minimum-jerk path from `p_start` to `p_grip` over
      [reach_start_s, t_grip]; no force (the hand is not on the box yet);
    * at t_grip the grip engages (the Drake wrapper latches the box's pose
      there as the anchor); until lift_start_s the hand stays at the anchor
      and carries `hold_share` of the weight (a hesitating person: a share
      in [0, 0.3) for a while, never lifting);
    * from lift_start_s a minimum-jerk displacement `lift` (3, up and away)
      over lift_duration_s, while the carried share ramps from hold_share
      to 1 over share_ramp_s (min-jerk).
    """
    p_start: np.ndarray
    p_grip: np.ndarray
    reach_start_s: float
    t_grip: float
    lift_start_s: float
    lift_duration_s: float
    lift: np.ndarray
    hold_share: float
    share_ramp_s: float
    hesitating: bool

    @staticmethod
    def from_draws(draws, p_grip, reach_from, reach_start_s,
                   reach_start_jitter_s, reach_duration_s, speed_variation,
                   grip_delay_s, lift_m, pull_m, pull_yaw_deg,
                   lift_speed, share_ramp_s, hesitation_probability,
                   hesitation_duration_s, hesitation_share):
        """Map TAKE_DRAWS U(0, 1) draws to a path: start delay
        reach_start_s + U(0, jitter); reach duration scaled by
        1 + speed_variation U(-1, 1); grip delay U(grip_delay_s); pull
        direction at U(-pull_yaw_deg, pull_yaw_deg) about +z from +x; lift
        speed U(lift_speed) (mean speed of the min-jerk lift); a
        hesitation with hesitation_probability, lasting
        U(hesitation_duration_s), carrying U(hesitation_share)."""
        u = np.asarray(draws, dtype=float)
        if len(u) != TAKE_DRAWS:
            raise ValueError(f"draws has {len(u)} entries; allowed: "
                             f"{TAKE_DRAWS}")
        p_grip = np.asarray(p_grip, dtype=float)
        start = reach_start_s + reach_start_jitter_s * u[0]
        reach = reach_duration_s * (1.0 + speed_variation * (2 * u[1] - 1))
        t_grip = start + reach
        lo, hi = grip_delay_s
        lift_start = t_grip + lo + (hi - lo) * u[2]
        lo, hi = lift_speed
        speed = lo + (hi - lo) * u[3]
        yaw = math.radians(pull_yaw_deg) * (2 * u[4] - 1)
        lift = np.array([pull_m * math.cos(yaw), pull_m * math.sin(yaw),
                         lift_m])
        hesitating = bool(u[5] < hesitation_probability)
        share = 0.0
        if hesitating:
            lo, hi = hesitation_duration_s
            lift_start += lo + (hi - lo) * u[6]
            lo, hi = hesitation_share
            share = lo + (hi - lo) * u[7]
        return TakePath(
            p_start=p_grip + np.asarray(reach_from, dtype=float),
            p_grip=p_grip, reach_start_s=float(start), t_grip=float(t_grip),
            lift_start_s=float(lift_start),
            lift_duration_s=float(np.linalg.norm(lift) / speed),
            lift=lift, hold_share=float(share),
            share_ramp_s=float(share_ramp_s), hesitating=hesitating)

    def reach(self, t: float) -> np.ndarray:
        """The hand's position before the grip (min-jerk reach)."""
        span = self.t_grip - self.reach_start_s
        s = min_jerk((t - self.reach_start_s) / span)[0] if span > 0 else 1.0
        return self.p_start + s * (self.p_grip - self.p_start)

    def offset(self, t: float):
        """(offset (3), velocity (3)) of the hand from its anchor after the
        grip: zero until lift_start_s, then the min-jerk lift."""
        s, ds = min_jerk((t - self.lift_start_s) / self.lift_duration_s)[:2]
        return s * self.lift, (ds / self.lift_duration_s) * self.lift

    def share(self, t: float) -> float:
        """The fraction of the weight the person carries by feed-forward
        (0 before the grip)."""
        if t < self.t_grip:
            return 0.0
        s = min_jerk((t - self.lift_start_s) / self.share_ramp_s)[0]
        return self.hold_share + (1.0 - self.hold_share) * s
