"""Ground truth for the contact controller: the pads' true wrenches on the box.

Reads the simulated plant's `ContactResults` (hydroelastic contact surfaces,
and point pairs where contact falls back to point contact) and reports, per
pad, the total wrench the pad's geometry exerts on the box, in the world
frame and about the world origin: [m_x, m_y, m_z, f_x, f_y, f_z] (output
`world_wrenches`).  A pad touching nothing reads zero.

The pad-frame view, the one the metrics and `ProjectedInverseDynamics`'s
`predicted_wrenches` use (shifted to the pad's `pad_contact` origin and
expressed in the pad frame; f_z is the squeeze), is `pad_frame_wrenches`
of that output and the pads' poses: a log of the world wrenches is turned
into the pad frames after a run, all samples at once
(`chains.ground_truth`), so the simulation itself only sums the contacts.
This is a simulation-only "sensor": the controller never reads it (the
paper's robots have no force sensor).

Ports
  inputs   contact_results  (abstract ContactResults of the world plant)
  outputs  world_wrenches   (12) [left, right] [m about W_o, f], world

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

# The role of a geometry in `_role`: the box (pads are 0 and 1).
_BOX = -1


class PadWrenchSensor(LeafSystem):
    """Args:
      pad_geometries: (left, right) collections of the pads' geometry ids.
      box_geometries: the box's collision geometry ids.
    """

    def __init__(self, pad_geometries, box_geometries):
        super().__init__()
        # geometry id (its integer value) -> its pad's index, or _BOX.
        self._role = {gid.get_value(): i
                      for i, gids in enumerate(pad_geometries)
                      for gid in gids}
        self._role.update({gid.get_value(): _BOX for gid in box_geometries})
        self._results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self.DeclareVectorOutputPort(
            "world_wrenches", 12, self._calc,
            prerequisites_of_calc={self._results.ticket()})

    def _calc(self, context, output: BasicVector) -> None:
        """Per pad, on plain floats (it runs at every log sample): the sum
        of the forces f_k the pad exerts on the box and of their moments
        about the world origin, m_k + c_k x f_k (c_k: the contact surface's
        centroid, or the point pair's contact point)."""
        results: ContactResults = self._results.Eval(context)
        role = self._role.get
        # [m_x, m_y, m_z, f_x, f_y, f_z] about the world origin, per pad
        # (None: no contact).
        totals = [None, None]
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            # F: on body A (of id_M) at the centroid.  A the pad: the box
            # gets -F; B the pad (A the box): the box gets F.
            a = role(surface.id_M().get_value())
            b = role(surface.id_N().get_value())
            if a is None or b is None or (a < 0) == (b < 0):
                continue
            i, sign = (a, -1.0) if a >= 0 else (b, 1.0)
            mx, my, mz, fx, fy, fz = info.F_Ac_W().get_coeffs().tolist()
            _accumulate(totals, i, sign, mx, my, mz, fx, fy, fz,
                        *surface.centroid().tolist())
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = info.point_pair()
            a, b = role(pair.id_A.get_value()), role(pair.id_B.get_value())
            if a is None or b is None or (a < 0) == (b < 0):
                continue
            # f_Bc_W: on body B.  A the pad: the box (B) gets it.
            i, sign = (a, 1.0) if a >= 0 else (b, -1.0)
            _accumulate(totals, i, sign, 0.0, 0.0, 0.0,
                        *info.contact_force().tolist(),
                        *info.contact_point().tolist())
        left, right = totals
        if left is None and right is None:
            output.SetFromVector(_ZERO12)
        else:
            output.SetFromVector((left or _ZERO6) + (right or _ZERO6))


_ZERO6 = [0.0] * 6
_ZERO12 = np.zeros(12)


def _accumulate(totals, i, sign, mx, my, mz, fx, fy, fz, cx, cy, cz):
    """totals[i] += [sign m + c x sign f, sign f] (a new total from zero)."""
    total = totals[i]
    if total is None:
        total = totals[i] = [0.0] * 6
    fx, fy, fz = sign * fx, sign * fy, sign * fz
    total[0] += sign * mx + cy * fz - cz * fy
    total[1] += sign * my + cz * fx - cx * fz
    total[2] += sign * mz + cx * fy - cy * fx
    total[3] += fx
    total[4] += fy
    total[5] += fz


def pad_frame_wrenches(world_wrenches: np.ndarray,
                       X_WP: np.ndarray) -> np.ndarray:
    """The pads' wrenches on the box in their own frames, (12, T) [left,
    right] [m about the pad origin, f], from `world_wrenches` (12, T: the
    sensor's output, about the world origin) and the pads' poses X_WP
    (T, 2, 3, 4: [R_WP | p_WP] per sample and pad; read only where that
    pad's wrench is nonzero): m_P = R^T (m - p x f), f_P = R^T f (about
    p: sum (m_k + (c_k - p) x f_k) = m - p x sum f_k).  A pad touching
    nothing (a zero wrench) reads zero.  Every sample is the same floating
    point arithmetic as the transform of that one sample alone, on the
    3 x 4 matrix of its RigidTransform (`GetAsMatrix34()`)."""
    W = np.asarray(world_wrenches, dtype=float)
    X = np.asarray(X_WP, dtype=float)
    out = np.zeros_like(W)
    for i in range(2):
        w = W[6 * i:6 * i + 6]
        on = np.flatnonzero(np.any(w != 0.0, axis=0))
        if not on.size:
            continue
        mx, my, mz, fx, fy, fz = w[:, on]
        Xi = X[on, i]                               # (n, 3, 4) [R | p]
        px, py, pz = Xi[:, 0, 3], Xi[:, 1, 3], Xi[:, 2, 3]
        m = np.stack([mx - (py * fz - pz * fy), my - (pz * fx - px * fz),
                      mz - (px * fy - py * fx)], axis=1)
        f = np.ascontiguousarray(w[3:, on].T)
        # Each R^T C-contiguous (n, 3, 3), the layout of one sample's R^T
        # from RigidTransform.GetAsMatrix34() (a column-major [R | p]), so
        # that BLAS sums in the same order.
        Rt = np.ascontiguousarray(Xi[:, :, :3].transpose(0, 2, 1))
        # (n, 3, 3) @ (n, 3, 1): one matrix-vector product per sample.
        out[6 * i:6 * i + 3, on] = (Rt @ m[:, :, None])[:, :, 0].T
        out[6 * i + 3:6 * i + 6, on] = (Rt @ f[:, :, None])[:, :, 0].T
    return out
