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
            self._pads.append((frame.body().index(),
                               frame.GetFixedPoseInBodyFrame(),
                               set(gids)))
        self._box = box_body.index()
        self._box_geometries = set(box_geometries)
        self._results = self.DeclareAbstractInputPort(
            "contact_results", AbstractValue.Make(ContactResults()))
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclareVectorOutputPort("true_wrenches", 12, self._calc)

    def _pad_of(self, gid) -> int:
        for i, (_, _, gids) in enumerate(self._pads):
            if gid in gids:
                return i
        return -1

    def _calc(self, context, output: BasicVector) -> None:
        results: ContactResults = self._results.Eval(context)
        poses = self._poses.Eval(context)
        X_WP = [poses[int(b)].multiply(X_BF) for b, X_BF, _ in self._pads]
        totals = [np.zeros(6) for _ in self._pads]

        def add(i, f_W, p_WC):
            # f_W: force the pad exerts on the box at p_WC; m_W its moment.
            f, m, p = f_W
            p_P = X_WP[i].translation()
            totals[i][:3] += m + np.cross(p_WC - p_P, f)
            totals[i][3:] += f

        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            F = info.F_Ac_W()            # on body A (of id_M) at the centroid
            i_m, i_n = self._pad_of(surface.id_M()), self._pad_of(surface.id_N())
            c = surface.centroid()
            if surface.id_M() not in self._box_geometries and \
                    surface.id_N() not in self._box_geometries:
                continue
            if i_m >= 0:    # A is the pad: the box gets -F
                add(i_m, (-F.translational(), -F.rotational(), None), c)
            elif i_n >= 0:  # B is the pad, A the box: the box gets F
                add(i_n, (F.translational(), F.rotational(), None), c)
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = info.point_pair()
            f_B = info.contact_force()   # on body B at the contact point
            p = info.contact_point()
            i_a, i_b = self._pad_of(pair.id_A), self._pad_of(pair.id_B)
            if i_a >= 0 and pair.id_B in self._box_geometries:
                add(i_a, (f_B, np.zeros(3), None), p)
            elif i_b >= 0 and pair.id_A in self._box_geometries:
                add(i_b, (-f_B, np.zeros(3), None), p)
        out = np.zeros(12)
        for i, X in enumerate(X_WP):
            R = X.rotation().matrix()
            out[6 * i:6 * i + 3] = R.T @ totals[i][:3]
            out[6 * i + 3:6 * i + 6] = R.T @ totals[i][3:]
        output.SetFromVector(out)
