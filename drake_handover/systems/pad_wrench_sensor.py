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
           body_poses       (abstract list of RigidTransform, the plant's)
  outputs  true_wrenches    (12)

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem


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
        self._pads = []
        for frame, gids in zip(pad_frames, pad_geometries):
            self._pads.append((int(frame.body().index()),
                               frame.GetFixedPoseInBodyFrame()))
        # geometry -> pad index, and the box's geometries.
        self._pad_index = {gid: i for i, gids in enumerate(pad_geometries)
                           for gid in gids}
        self._box = box_body.index()
        self._box_geometries = set(box_geometries)
        self._results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclareVectorOutputPort("true_wrenches", 12, self._calc)

    def _pad_of(self, gid) -> int:
        return self._pad_index.get(gid, -1)

    def _calc(self, context, output: BasicVector) -> None:
        """Per pad, on plain floats (it runs at every log sample): the sum
        of the forces f_k the pad exerts on the box and of their moments
        about the world origin, m_k + c_k x f_k; shifted once to the pad's
        origin p_P at the end (sum (m_k + (c_k - p_P) x f_k) = that sum -
        p_P x sum f_k)."""
        results: ContactResults = self._results.Eval(context)
        pad_of, box = self._pad_index.get, self._box_geometries
        # [m_x, m_y, m_z, f_x, f_y, f_z] about the world origin, per pad.
        totals = [[0.0] * 6 for _ in self._pads]

        def add(total, sign, f, m, c):
            fx, fy, fz = f
            cx, cy, cz = c
            fx, fy, fz = sign * fx, sign * fy, sign * fz
            total[0] += sign * m[0] + cy * fz - cz * fy
            total[1] += sign * m[1] + cz * fx - cx * fz
            total[2] += sign * m[2] + cx * fy - cy * fx
            total[3] += fx
            total[4] += fy
            total[5] += fz

        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            id_m, id_n = surface.id_M(), surface.id_N()
            if id_m not in box and id_n not in box:
                continue
            i_m, i_n = pad_of(id_m, -1), pad_of(id_n, -1)
            if i_m < 0 and i_n < 0:
                continue
            # F: on body A (of id_M) at the centroid.  A the pad: the box
            # gets -F; B the pad (A the box): the box gets F.
            F = info.F_Ac_W()
            sign, i = (-1.0, i_m) if i_m >= 0 else (1.0, i_n)
            add(totals[i], sign, F.translational().tolist(),
                F.rotational().tolist(), surface.centroid().tolist())
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = info.point_pair()
            id_a, id_b = pair.id_A, pair.id_B
            i_a, i_b = pad_of(id_a, -1), pad_of(id_b, -1)
            if i_a >= 0 and id_b in box:
                sign, i = 1.0, i_a       # f_B: on body B (the box)
            elif i_b >= 0 and id_a in box:
                sign, i = -1.0, i_b
            else:
                continue
            add(totals[i], sign, info.contact_force().tolist(), _ZERO3,
                info.contact_point().tolist())
        poses = self._poses.Eval(context)
        out = np.empty(12)
        for i, (b, X_BF) in enumerate(self._pads):
            X = poses[b].multiply(X_BF)
            mx, my, mz, fx, fy, fz = totals[i]
            px, py, pz = X.translation().tolist()
            m = np.array([mx - (py * fz - pz * fy), my - (pz * fx - px * fz),
                          mz - (px * fy - py * fx)])
            Rt = X.rotation().matrix().T
            out[6 * i:6 * i + 3] = Rt @ m
            out[6 * i + 3:6 * i + 6] = Rt @ np.array([fx, fy, fz])
        output.SetFromVector(out)


_ZERO3 = (0.0, 0.0, 0.0)
