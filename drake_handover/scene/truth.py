"""The ground truth of reach, hold and hand-over: one vocabulary of metrics
computed from the simulated plant (never from the controllers' view).

From logged states (robot (28, T) = [q_l, q_r, v_l, v_r], box (13, T) =
[quat wxyz, p, w, v]) on the arms-only plant of the scenario:

  true_geometry      pads, their +z, grab points, face normals, and the box
                     centre in each pad's frame, (T, 2, 3) each
  touching, gaps     a pad touches when its true contact force exceeds
                     metrics.touch_force_n; its gap is its distance to its
                     face along the face normal (0 while touching)
  slip               |p_B^P(t) - p_B^P(t_ref)| maximised over BOTH pads, and
                     slip_m its maximum over [t_ref, t_end]: t_ref is
                     metrics.slip_reference_delay_s after the person lets
                     go, t_end the end of the lowering
  dropped            the slip exceeds metrics.drop_slip_m in a window
  on_table           the final centre within metrics.rest_tolerance_m of
                     the resting height
  place_error        |p_xy(final) - place_target_xy|
  false_entries      the selector's entries into contact (transitions
                     {"time_s", "to": 1}) while either pad's true gap
                     exceeds metrics.false_gap_m
  false_exits        its exits from contact ("to": 0) while both pads truly
                     touch and no release was commanded: an exit is the
                     release when the robots' release (t_release) follows
                     within `slack` (the supervisor answers an exit once the
                     box is lowered by the release, one of its periods
                     later); false_transitions = false entries + exits
  hand_contacts      contact events of any robot geometry with the
                     person's hands (clearance <= 0 on consecutive
                     samples), the least clearance and the first contact

Live, on a plant context during a run: `ReachProbe` (pads against their
standoff points, arm-arm distance, joint-limit violation).  Units SI.

Layer: numerics.  Imports scene and the bottom layer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drake_handover.scene.plant import JOINT_NAMES, make_arms_plant


@dataclass
class TrueGeometry:
    """Per log sample (T): the pads' origins and +z axes, the grab points
    and outward face normals, the box centre in each pad's frame."""
    pads: np.ndarray        # (T, 2, 3)
    pad_z: np.ndarray       # (T, 2, 3)
    grabs: np.ndarray       # (T, 2, 3)
    grab_z: np.ndarray      # (T, 2, 3)
    box_in_pads: np.ndarray  # (T, 2, 3)


def true_geometry(scenario, robot: np.ndarray, box: np.ndarray
                  ) -> TrueGeometry:
    """The true geometry (TrueGeometry) of logged robot and box states, on
    the arms plant of `scenario` (the same mounts as the world's)."""
    arms = make_arms_plant(scenario)
    plant, ctx = arms.plant, arms.plant.CreateDefaultContext()
    nq = plant.num_positions()
    T = robot.shape[1]
    g = TrueGeometry(*(np.zeros((T, 2, 3)) for _ in range(5)))
    half = 0.5 * float(scenario.world.box_size[1])
    frames = tuple(enumerate(arms.pads))
    for k in range(T):
        plant.SetPositions(ctx, robot[:nq, k])
        # The face normals: +-R_B's y column (the entries of
        # rotation.quaternion_to_rotation, the same floating-point
        # operations).
        q = box[:4, k]
        w, x, y, z = q / np.linalg.norm(q)
        axis = np.array([2 * (x * y - z * w), 1 - 2 * (x * x + z * z),
                         2 * (y * z + x * w)])
        p_B = box[4:7, k]
        g.grab_z[k, 0] = axis
        g.grab_z[k, 1] = -axis
        g.grabs[k, 0] = p_B + half * axis
        g.grabs[k, 1] = p_B + half * -axis
        for i, frame in frames:
            X = frame.CalcPoseInWorld(ctx)
            Rp = X.GetAsMatrix34()                     # [R | p]
            g.pads[k, i] = Rp[:, 3]
            g.pad_z[k, i] = Rp[:, 2]
            g.box_in_pads[k, i] = X.inverse().multiply(p_B)
    return g


def touching(true_wrenches: np.ndarray, touch_force_n: float) -> np.ndarray:
    """(T, 2) bool: each pad's true contact force (true_wrenches (12, T),
    [torque, force] per pad) exceeds touch_force_n."""
    force = np.linalg.norm(true_wrenches.reshape(2, 6, -1)[:, 3:], axis=1).T
    return force > touch_force_n


def gaps(geometry: TrueGeometry, touch: np.ndarray) -> np.ndarray:
    """(T, 2): each pad's gap to its face along the face normal, >= 0, and
    0 where the pad touches."""
    gap = np.einsum("tij,tij->ti", geometry.pads - geometry.grabs,
                    geometry.grab_z)
    return np.where(touch, 0.0, np.maximum(gap, 0.0))


def slip_series(t: np.ndarray, box_in_pads: np.ndarray, t_ref: float
                ) -> np.ndarray:
    """(T,): the box's displacement relative to the pads since the sample at
    t_ref, maximised over both pads."""
    k_ref = min(int(np.searchsorted(t, t_ref)), len(t) - 1)
    return np.linalg.norm(box_in_pads - box_in_pads[k_ref],
                          axis=2).max(axis=1)


def window_max(t: np.ndarray, values: np.ndarray, t0: float, t1: float):
    """The maximum of values over t0 <= t <= t1 (None when empty)."""
    window = (t >= t0) & (t <= t1)
    return float(values[window].max()) if window.any() else None


def dropped(slip: np.ndarray, mask: np.ndarray, drop_slip_m: float) -> bool:
    """The box left the grasp: its slip exceeds drop_slip_m where mask."""
    return bool(np.any((slip > drop_slip_m) & mask))


def on_table(final_xyz, z_rest: float, rest_tolerance_m: float) -> bool:
    """The box's final centre is at its resting height on the table."""
    return bool(abs(float(final_xyz[2]) - z_rest) < rest_tolerance_m)


def place_error(final_xyz, target_xy) -> float:
    """The horizontal distance of the box's final centre to the target."""
    return float(np.linalg.norm(np.asarray(final_xyz, float)[:2]
                                - np.asarray(target_xy, float)))


def sample_index(t: np.ndarray, time_s: float) -> int:
    """The index of the last log sample at or before time_s (0 before)."""
    return max(0, int(np.searchsorted(t, time_s, side="right")) - 1)


def false_entries(t: np.ndarray, transitions, gap: np.ndarray,
                  false_gap_m: float) -> list:
    """[{"time_s", "gap_m"}]: the entries ("to" == 1) at which either pad's
    true gap (T, 2) exceeds false_gap_m."""
    out = []
    for tr in transitions:
        if tr["to"] != 1:
            continue
        k = sample_index(t, tr["time_s"])
        if np.any(gap[k] > false_gap_m):
            out.append({"time_s": tr["time_s"], "gap_m": gap[k].tolist()})
    return out


def false_exits(t: np.ndarray, transitions, touch: np.ndarray,
                t_release=None, slack: float = 0.0) -> list:
    """[{"time_s"}]: the exits ("to" == 0) at which both pads truly touch
    (touch (T, 2)) and that are not the release (t_release None, or later
    than the exit by more than slack)."""
    out = []
    for tr in transitions:
        if tr["to"] != 0:
            continue
        time_s = tr["time_s"]
        if t_release is not None and time_s >= t_release - slack - 1e-9:
            continue
        if np.all(touch[sample_index(t, time_s)]):
            out.append({"time_s": time_s})
    return out


def hand_contacts(t: np.ndarray, clearance: np.ndarray) -> dict:
    """The robots against the person's hands, from the clearance samples
    (T,) at times t (T,), m: `hand_contacts`, the number of contact events
    (runs of consecutive samples at clearance <= 0), `min_hand_clearance_m`
    (None without samples) and `hand_contact_time_s`, the first contact
    (None if none)."""
    touching = np.asarray(clearance, float) <= 0.0
    starts = touching & ~np.concatenate([[False], touching[:-1]])
    return {"hand_contacts": int(starts.sum()),
            "min_hand_clearance_m": (float(np.min(clearance))
                                     if len(clearance) else None),
            "hand_contact_time_s": first_time(t, touching)}


def first_time(t: np.ndarray, flags: np.ndarray):
    """The first time flags holds (None if never)."""
    return float(t[np.argmax(flags)]) if np.any(flags) else None


class ReachProbe:
    """Live truth on the world plant's context: pads against their standoff
    points, the arm-arm distance and the joint-limit violation."""

    def __init__(self, world, standoff: float):
        self.world = world
        plant = world.plant
        self.standoff = standoff
        self._ids = []
        for inst in (world.left_arm, world.right_arm):
            ids = set()
            for body_index in plant.GetBodyIndices(inst):
                body = plant.get_body(body_index)
                for gid in plant.GetCollisionGeometriesForBody(body):
                    ids.add(gid)
            self._ids.append(ids)
        self._joints = [plant.GetJointByName(name, inst)
                        for inst in (world.left_arm, world.right_arm)
                        for name in JOINT_NAMES]
        self._lo = np.array([j.position_lower_limits()[0]
                             for j in self._joints])
        self._hi = np.array([j.position_upper_limits()[0]
                             for j in self._joints])

    def pad_errors(self, ctx) -> np.ndarray:
        """|pad_i - (grab_i + standoff n_i)| for both arms (2,)."""
        w = self.world
        errs = []
        for pad, grab in zip(w.pads, w.grabs):
            X_P = pad.CalcPoseInWorld(ctx)
            X_G = grab.CalcPoseInWorld(ctx)
            target = X_G.translation() + self.standoff * \
                X_G.rotation().matrix()[:, 2]
            errs.append(np.linalg.norm(X_P.translation() - target))
        return np.array(errs)

    def arm_arm_distance(self, ctx, max_distance=0.5) -> float:
        query = self.world.plant.get_geometry_query_input_port().Eval(ctx)
        best = max_distance
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(
                max_distance):
            a, b = pair.id_A, pair.id_B
            if (a in self._ids[0] and b in self._ids[1]) or \
                    (a in self._ids[1] and b in self._ids[0]):
                best = min(best, pair.distance)
        return float(best)

    def joint_limit_violation(self, ctx) -> float:
        q = np.array([j.get_angle(ctx) for j in self._joints])
        return float(max(0.0, np.max(self._lo - q), np.max(q - self._hi)))
