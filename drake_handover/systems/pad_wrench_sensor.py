"""Ground truth for the contact controller: the pads' true wrenches on the box.

Reads the simulated plant's `ContactResults` (hydroelastic contact surfaces,
and point pairs where contact falls back to point contact) and reports, per
pad, the total wrench the pad's geometry exerts on the box, shifted to the
pad's `pad_contact` origin and expressed in the pad frame:
[m_x, m_y, m_z, f_x, f_y, f_z] (f_z is the squeeze).  The same convention as
`ProjectedInverseDynamics`'s `predicted_wrenches`, so the two can be logged
side by side.  This is a simulation-only "sensor": the controller never
reads it (the paper's robots have no force sensor).

Ports
  inputs   contact_results  (abstract ContactResults of the world plant)
           geometry_poses   (abstract FramePoseVector, the plant's
                            geometry_pose output: the pads' bodies' poses)
  outputs  true_wrenches    (12)

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.geometry import FramePoseVector
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

# The role of a geometry in `_role`: the box (pads are 0 and 1).
_BOX = -1


class PadWrenchSensor(LeafSystem):
    """Args:
      plant: the world MultibodyPlant (finalized, with a SceneGraph).
      pad_frames: (left, right) pad_contact frames of `plant`.
      pad_geometries: (left, right) collections of the pads' geometry ids.
      box_body: the box's body.
      box_geometries: the box's collision geometry ids.
    """

    def __init__(self, plant, pad_frames, pad_geometries, box_body,
                 box_geometries):
        super().__init__()
        # Per pad: its body's geometry frame (whose pose in the plant's
        # geometry_pose output is the body's pose) and the pad frame in it.
        self._pads = [(plant.GetBodyFrameIdOrThrow(frame.body().index()),
                       frame.GetFixedPoseInBodyFrame())
                      for frame in pad_frames]
        # geometry -> its pad's index, or _BOX.
        self._role = {gid: i for i, gids in enumerate(pad_geometries)
                      for gid in gids}
        self._role.update({gid: _BOX for gid in box_geometries})
        self._results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._poses = self.DeclareAbstractInputPort(
            "geometry_poses", AbstractValue.Make(FramePoseVector()))
        self.DeclareVectorOutputPort(
            "true_wrenches", 12, self._calc, prerequisites_of_calc={
                self._results.ticket(), self._poses.ticket()})

    def _calc(self, context, output: BasicVector) -> None:
        """Per pad, on plain floats (it runs at every log sample): the sum
        of the forces f_k the pad exerts on the box and of their moments
        about the world origin, m_k + c_k x f_k; shifted once to the pad's
        origin p_P at the end (sum (m_k + (c_k - p_P) x f_k) = that sum -
        p_P x sum f_k).  A pad touching nothing reads zero."""
        results: ContactResults = self._results.Eval(context)
        role = self._role.get
        # [m_x, m_y, m_z, f_x, f_y, f_z] about the world origin, per pad
        # (None: no contact).
        totals = [None, None]
        terms = []            # (pad, sign, [tau, f] (6), point (3))
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            # F: on body A (of id_M) at the centroid.  A the pad: the box
            # gets -F; B the pad (A the box): the box gets F.
            a, b = role(surface.id_M()), role(surface.id_N())
            if a is None or b is None or (a < 0) == (b < 0):
                continue
            terms.append((a, -1.0) if a >= 0 else (b, 1.0))
            terms.append((info.F_Ac_W().get_coeffs().tolist(),
                          surface.centroid().tolist()))
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = info.point_pair()
            a, b = role(pair.id_A), role(pair.id_B)
            if a is None or b is None or (a < 0) == (b < 0):
                continue
            # f_Bc_W: on body B.  A the pad: the box (B) gets it.
            terms.append((a, 1.0) if a >= 0 else (b, -1.0))
            terms.append(([0.0, 0.0, 0.0, *info.contact_force().tolist()],
                          info.contact_point().tolist()))
        out = np.zeros(12)
        if not terms:
            output.SetFromVector(out)
            return
        for n in range(0, len(terms), 2):
            (i, sign), ((mx, my, mz, fx, fy, fz), (cx, cy, cz)) = \
                terms[n], terms[n + 1]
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
        poses = self._poses.Eval(context)
        for i, total in enumerate(totals):
            if total is None:
                continue
            fid, X_BF = self._pads[i]
            X = (poses.value(fid) @ X_BF).GetAsMatrix34()      # [R | p]
            mx, my, mz, fx, fy, fz = total
            px, py, pz = X[:, 3].tolist()
            m = np.array([mx - (py * fz - pz * fy), my - (pz * fx - px * fz),
                          mz - (px * fy - py * fx)])
            Rt = X[:, :3].T
            out[6 * i:6 * i + 3] = Rt @ m
            out[6 * i + 3:6 * i + 6] = Rt @ np.array([fx, fy, fz])
        output.SetFromVector(out)
