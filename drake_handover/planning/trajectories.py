"""Reference trajectories shared by the jobs (numpy only, no Drake).

  min_jerk(tau) -> (s, ds/dtau, d2s/dtau2) of s = 10 tau^3 - 15 tau^4 + 6 tau^5
      on tau clipped to [0, 1] (Flash & Hogan, 1985): rest to rest;
  ObjectTimeline: the one desired object timeline of the contact phase
      (eq. 26's x_d): hold at `start`, lift by `lift` (m) at `lift_start_s`
      over `lift_duration_s` (`lift_steps` such steps back to back, each
      rest to rest: the hand-over's lift until the load is carried), carry at `carry_start_s` over
      `carry_duration_s` to above `place_xy` at the lifted height, then
      lower over `lower_duration_s` to `place_z`, and stay.  Times in s on
      the caller's clock (the hold job: the simulation's; the hand-over:
      since the switch), positions in m, world frame;
  object_trajectory(timeline, t) -> (p, v, a) (3 each) of the timeline with
      minimum-jerk segments (the hand-over's supervisor);
      object_state(timeline, t) -> the same as one list [p, v, a] of 9
      Python floats (it runs every control step: no numpy on 3-vectors);
  ObjectTimeline.knots(t_end) -> (breaks, samples) of the same waypoints,
      for a rest-to-rest cubic Hermite spline (the hold job).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


def min_jerk(tau: float) -> tuple[float, float, float]:
    """(s, ds/dtau, d2s/dtau2) of 10 tau^3 - 15 tau^4 + 6 tau^5, tau clipped
    to [0, 1]."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    return (tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau)),
            30.0 * tau * tau * (1.0 - tau) * (1.0 - tau),
            60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau))


@dataclass(frozen=True, eq=False)
class ObjectTimeline:
    """Hold, lift, carry, lower (see the module doc)."""
    start: np.ndarray
    lift: float
    place_xy: tuple
    place_z: float
    lift_start_s: float
    lift_duration_s: float
    carry_start_s: float
    carry_duration_s: float
    lower_duration_s: float
    lift_steps: int = 1

    def waypoints(self):
        """(start, lifted, above the target, placed), each (3,)."""
        start = np.asarray(self.start, float)
        lifted = start + [0.0, 0.0, self.lift * self.lift_steps]
        above = np.array([self.place_xy[0], self.place_xy[1], lifted[2]])
        placed = np.array([self.place_xy[0], self.place_xy[1], self.place_z])
        return start, lifted, above, placed

    @property
    def lower_start_s(self) -> float:
        return self.carry_start_s + self.carry_duration_s

    @property
    def end_s(self) -> float:
        """When the lowering ends."""
        return self.lower_start_s + self.lower_duration_s

    def segments(self):
        """((start time, duration, from, to), ...) of the moves: the lift
        steps, the carry, the lowering."""
        start, lifted, above, placed = self.waypoints()
        step = np.array([0.0, 0.0, self.lift])
        lifts = tuple((self.lift_start_s + k * self.lift_duration_s,
                       self.lift_duration_s, start + k * step,
                       start + (k + 1) * step)
                      for k in range(self.lift_steps))
        return lifts + (
                (self.carry_start_s, self.carry_duration_s, lifted, above),
                (self.lower_start_s, self.lower_duration_s, above, placed))

    @cached_property
    def _moves(self):
        """segments() with each move's start and displacement as lists of
        Python floats, built once (the timeline is frozen;
        object_state runs every control step)."""
        return tuple((t0, T, a.tolist(), (b - a).tolist())
                     for t0, T, a, b in self.segments())

    @cached_property
    def _start(self) -> list:
        return np.asarray(self.start, float).tolist()

    def knots(self, t_end: float):
        """(breaks (7), samples (3 x 7)): the waypoints at the moves' ends,
        held from 0 and until t_end."""
        start, lifted, above, placed = self.waypoints()
        t_lift = self.lift_start_s
        breaks = [0.0, t_lift,
                  t_lift + self.lift_steps * self.lift_duration_s,
                  self.carry_start_s, self.lower_start_s, self.end_s, t_end]
        samples = np.column_stack([start, start, lifted, lifted, above,
                                   placed, placed])
        return breaks, samples


def object_trajectory(timeline: ObjectTimeline, t: float):
    """(p, v, a) of the desired object centre at time t: the timeline's
    moves as minimum-jerk segments."""
    x = np.array(object_state(timeline, t))
    return x[0:3], x[3:6], x[6:9]


def object_state(timeline: ObjectTimeline, t: float) -> list:
    """`object_trajectory` as one list [p, v, a] of 9 Python floats."""
    current = None                    # the last move that has started
    for move in timeline._moves:
        if t < move[0]:
            break
        current = move
    if current is None:
        return timeline._start + [0.0] * 6
    start, duration, a, (mx, my, mz) = current
    s, ds, dds = min_jerk((t - start) / duration)
    dv, da = ds / duration, dds / duration ** 2
    return [a[0] + s * mx, a[1] + s * my, a[2] + s * mz,
            dv * mx, dv * my, dv * mz, da * mx, da * my, da * mz]
