"""The contact phase's per-step law: projected inverse dynamics, eqs. (19)-(27).

Two arms (n joints in all, here 14) hold one object with two flat pads.
Every wrench here is a 6-vector in Drake's spatial-force order [m; f]
(moment first), and every twist [w; v].

Grasp geometry
  G (6 x 12), the grasp matrix: the object wrench about the reference point
  p_o produced by the two pad wrenches, each applied at its pad contact point
  p_i:  F_o = G [F_1; F_2],  G_i = [[I, [p_i - p_o]x], [0, I]].
  J_c = (I - G^+ G) blkdiag(J_1, J_2)                                   (24)
  (I - G^+ G) projects the pads' stacked twists onto the null space of G:
  the pads' motion relative to each other, which a rigid grasp forbids.
  P = I - J_c^+ J_c, the projector onto the motions the grasp allows  (19, 20)
  M_c = P M + I - P                                                     (22)
  qdd = M_c^-1 P (tau - H)                                              (23)
  tau = P u1u + (I - P) u1c                                             (25)

u1u, the Cartesian impedance of eq. (26)
  u1u = J^T [h_c + Lambda_c xdd_d - D_d (xd - xd_d) - K_d (x - x_d)]     (26)
  with J the OBJECT Jacobian J = (G^T)^+ blkdiag(J_1, J_2) (the object twist
  from the pads' twists).  As printed, Lambda_c = (J M_c^-1 P J_c^T)^-1 is
  not square (6 x 12) and is in fact zero, because P J_c^T = 0 by the
  definition of P.  We read it as the operational-space inertia of the
  constrained system, Lambda_c = (J M_c^-1 P J^T)^-1 (6 x 6), which is the
  only reading under which (26) decouples the object's acceleration:
  xdd = xdd_d - Lambda_c^-1 (D_d ed + K_d e).  h_c is as printed,
  h_c = Lambda_c (J M_c^-1 (P H - Pdot qd) - Jdot qd), except that the
  Pdot qd term is dropped (it is second order in the slow motions of a held
  box, and P is not differentiated analytically here).  K_d and D_d are in
  force units (N/m, N m/rad): (26) does not multiply them by Lambda_c.
  Added (not in the paper): the two arms have 14 - 6 (grasp) - 6 (object)
  = 2 self-motion DOF (the elbows) that (26) leaves undamped; a joint
  posture/damping torque tau_0 is added through the dynamically consistent
  null space N^T = I - J^T Lambda_c J M_c^-1 P, which leaves xdd unchanged.

The object's load.  Eq. (23) treats the grasp as a massless rigid link.  The
box is a known rigid body (mass m_o, inertia I_o, the object model M_o =
blkdiag(I_o, m_o I)) moving with the pads, a_o = J qdd + Jdot_o qd, which
the pads must push with G F = M_o a_o - w_g (w_g = [0; m_o g], gravity).
Eliminating the object part of F, the arms see the augmented model
  M_aug = M + J^T M_o J,   H_aug = H + J^T (M_o Jdot_o qd - w_g)
(the classical augmented-object dynamics), and every M, H below is this
M_aug, H_aug.  Without it, Lambda_c would miss the box's inertia, which
about the grasp axis is ten times the pads' own: the impedance would be
tuned for the wrong plant.

The predicted pad wrenches (`WrenchModel`), affine in the
constrained torque u1c of eq. (25):
  J_c^T lambda = (I - P)(M qdd + H - tau),  qdd from (23),
and since P tau = P u1u does not depend on u1c, qdd does not either:
  F = G^+ (M_o a_o - w_g) - lambda = B u1c + c,
  B = (J_c^+)^T (I - P),   c = G^+ (M_o a_o - w_g) - B (M qdd + H),
with a_o = J qdd + Jdot_o qd the object's predicted acceleration.
The QP of eq. (27) on these wrenches is `grasp_qp.GraspQP`.

`contact_law` is all of the above for two pads about their midpoint, fused
(G, G^+ and a null(G) basis in closed form, `two_pad_matrices`); the
equation-by-equation form is its test oracle, tests/grasp_oracle.py
(tests/test_grasp.py checks they agree).

Layer: numerics.  numpy and scipy's LAPACK only: no MultibodyPlant, no
systems, no solvers.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack as _lapack


#: Gravity (m/s^2), the world frame's; MultibodyPlant's default gravity
#: field, which every plant here keeps.
GRAVITY = np.array([0.0, 0.0, -9.81])
GRAVITY.setflags(write=False)
_UPPER6 = np.triu(np.ones((6, 6)))
_EYES: dict = {}


def _eye(n: int) -> np.ndarray:
    """A shared, read-only n x n identity."""
    eye = _EYES.get(n)
    if eye is None:
        eye = np.eye(n)
        eye.setflags(write=False)
        _EYES[n] = eye
    return eye


def _solve(A: np.ndarray, B: np.ndarray, overwrite_a: bool = False
           ) -> np.ndarray:
    """A^-1 B by LU (LAPACK gesv, as numpy.linalg.solve); `overwrite_a`:
    A is a temporary LAPACK may factor in place (no copy)."""
    _, _, X, info = _lapack.dgesv(A, B, overwrite_a=int(overwrite_a))
    if info != 0:
        raise np.linalg.LinAlgError(f"singular matrix (gesv info {info})")
    return X


def box_inertia(mass: float, size) -> np.ndarray:
    """The rotational inertia (3 x 3, about the centre, box axes) of a solid
    box of the given mass and size [x, y, z]."""
    sx, sy, sz = (float(v) for v in size)
    return mass / 12.0 * np.diag([sy**2 + sz**2, sx**2 + sz**2,
                                  sx**2 + sy**2])


@dataclass
class WrenchModel:
    """The predicted pad-on-object wrenches, affine in u1c: F = B u1c + c
    (12: [m1; f1; m2; f2], world frame, at each pad's contact point).
    `B_reduced`, when known, is B Q for the orthonormal basis Q of
    range(I - P) that comes with it (`contact_law`): the QP's matrix in its
    reduced unknowns."""
    B: np.ndarray
    c: np.ndarray
    B_reduced: np.ndarray | None = None

    def __call__(self, u1c: np.ndarray) -> np.ndarray:
        return self.B.dot(u1c) + self.c


def split_torque(P: np.ndarray, u1u: np.ndarray,
                 u1c: np.ndarray) -> np.ndarray:
    """tau = P u1u + (I - P) u1c, eq. (25)."""
    return P.dot(u1u - u1c) + u1c


def to_pad_frames(F_world: np.ndarray, R_WC) -> np.ndarray:
    """Stacked world wrenches [m; f] per pad -> each in its pad frame
    (R_WC: one 3 x 3 rotation per pad, a list or a k x 3 x 3 array): as
    rows, w_P^T = w_W^T R_WC."""
    k = len(R_WC)
    F = np.asarray(F_world, dtype=float).reshape(k, 2, 3)
    return np.matmul(F, np.asarray(R_WC, dtype=float)).reshape(6 * k)


# [G^T | G^+ | Z] of `two_pad_matrices`, entry by entry: numbers, or
# symbols of r = (x, y, z) with h = 1 / (2 (1 + |r|^2)), a_ij = h (I +
# r r^T)_ij and k_ = h r.
_TWO_PAD_LAYOUT = """
1   0   0   0 0 0   a00 a01 a02 0  0  0    1  0  0   0   0   0
0   1   0   0 0 0   a01 a11 a12 0  0  0    0  1  0   0   0   0
0   0   1   0 0 0   a02 a12 a22 0  0  0    0  0  1   0   0   0
0   z  -y   1 0 0   0   kz  -ky .5 0  0    0  0  0   1   0   0
-z  0   x   0 1 0   -kz 0   kx  0  .5 0    0  0  0   0   1   0
y  -x   0   0 0 1   ky  -kx 0   0  0  .5   0  0  0   0   0   1
1   0   0   0 0 0   a00 a01 a02 0  0  0    -1 0  0   0   2z  -2y
0   1   0   0 0 0   a01 a11 a12 0  0  0    0  -1 0   -2z 0   2x
0   0   1   0 0 0   a02 a12 a22 0  0  0    0  0  -1  2y  -2x 0
0  -z   y   1 0 0   0   -kz ky  .5 0  0    0  0  0   -1  0   0
z   0  -x   0 1 0   kz  0   -kx 0  .5 0    0  0  0   0   -1  0
-y  x   0   0 0 1   -ky kx  0   0  0  .5   0  0  0   0   0   -1
"""
_TWO_PAD_SYMBOLS = ("x", "y", "z", "a00", "a01", "a02", "a11", "a12", "a22",
                    "kx", "ky", "kz", "2x", "2y", "2z")


def _parse_two_pad_layout():
    """(template 12 x 18, flat positions, indices into [w; -w]) where w
    are the values of _TWO_PAD_SYMBOLS."""
    cells = [row.split() for row in _TWO_PAD_LAYOUT.strip().splitlines()]
    template = np.zeros((len(cells), len(cells[0])))
    pos, src = [], []
    nsym = len(_TWO_PAD_SYMBOLS)
    for i, row in enumerate(cells):
        for j, cell in enumerate(row):
            sign, name = (-1, cell[1:]) if cell.startswith("-") else (1, cell)
            if name in _TWO_PAD_SYMBOLS:
                pos.append(i * template.shape[1] + j)
                src.append(_TWO_PAD_SYMBOLS.index(name)
                           + (0 if sign > 0 else nsym))
            else:
                template[i, j] = float(cell)
    template.setflags(write=False)
    return template, np.array(pos), np.array(src)


_TWO_PAD_TEMPLATE, _TWO_PAD_POS, _TWO_PAD_SRC = _parse_two_pad_layout()


def two_pad_matrices(r: np.ndarray) -> np.ndarray:
    """[G^T | G^+ | Z] (12 x 18) of two pads at p_o + r and p_o - r (p_o
    their midpoint), in closed form from r = (p_1 - p_2) / 2:
      G the grasp matrix, with S = [r]x: G = [[I, S, I, -S], [0, I, 0, I]];
      G G^T = blkdiag(2 ((1 + |r|^2) I - r r^T), 2 I), whose inverse is
      blkdiag(h (I + r r^T), I / 2), h = 1 / (2 (1 + |r|^2)) (Sherman-
      Morrison), so G^+ = G^T (G G^T)^-1 = [[A, 0], [-h S, I/2], [A, 0],
      [h S, I/2]] with A = h (I + r r^T) ([r]x r = 0);
      Z = [I; [[-I, -2 S], [0, -I]]], a basis of null(G) (G Z = 0), the
      one of the oracle's `grasp_projection`.
    Filled as a constant template and one scatter of 15 values and their
    negatives (_TWO_PAD_LAYOUT)."""
    x, y, z = (r.tolist() if isinstance(r, np.ndarray)
               else (float(a) for a in r))
    h = 0.5 / (1.0 + x * x + y * y + z * z)
    w = [x, y, z, h * (1.0 + x * x), h * x * y, h * x * z, h * (1.0 + y * y),
         h * y * z, h * (1.0 + z * z), h * x, h * y, h * z, 2.0 * x,
         2.0 * y, 2.0 * z]
    w = np.array(w + [-a for a in w])
    X = _TWO_PAD_TEMPLATE.copy()
    X.ravel()[_TWO_PAD_POS] = w[_TWO_PAD_SRC]
    return X


@functools.lru_cache(maxsize=16)
def _mass_constants(mass: float):
    """(blkdiag(0, m I) 6 x 6, m g (3,)) for the object mass m, read-only,
    made once per mass."""
    diag_mass = np.zeros((6, 6))
    diag_mass[3, 3] = diag_mass[4, 4] = diag_mass[5, 5] = mass
    weight = mass * GRAVITY
    for a in (diag_mass, weight):
        a.setflags(write=False)
    return diag_mass, weight


class ContactLaw:
    """One step of `contact_law`: u1u (n) of eq. (26), P (n x n) of eqs.
    (19)-(20), `basis` (n x 6) an orthonormal basis Q of range(I - P),
    `model` the predicted wrenches F = B u1c + c (a WrenchModel with
    B_reduced = B Q), `tau_damp` (n) the added internal damping torque
    blkdiag(J)^T W_d, and the object Jacobian J (6 x n)."""
    __slots__ = ("u1u", "P", "basis", "model", "tau_damp", "J")

    def __init__(self, u1u, P, basis, model, tau_damp, J):
        self.u1u, self.P, self.basis = u1u, P, basis
        self.model, self.tau_damp, self.J = model, tau_damp, J


def contact_law(M: np.ndarray, H: np.ndarray, J_blk: np.ndarray,
                Jdot_v: np.ndarray, r: np.ndarray, inertia_W: np.ndarray,
                mass: float, v: np.ndarray, posture: np.ndarray,
                v_d: np.ndarray, a_d: np.ndarray, x_err: np.ndarray,
                K: np.ndarray, D: np.ndarray,
                internal_damping: np.ndarray) -> ContactLaw:
    """The per-step law of two pads about their midpoint (the module doc):
    P of eqs. (19)-(20) from J_c of eq. (24), M_c of eq. (22), u1u of eq.
    (26) on the augmented model with the null-space torque tau_0 = H_aug -
    posture, and the predicted pad wrenches F = B u1c + c.

    M, H: the arms' (not augmented); J_blk (12 x n), Jdot_v (12): the pads';
    r = (p_1 - p_2) / 2; inertia_W: the object's about its centre, world
    axes; posture: the null-space spring and damper torque
    k (q - q_ref) + d v (tau_0 = H_aug - posture); v_d, a_d: the desired
    object velocity and acceleration (the desired angular ones zero);
    x_err (6) = x - x_d; K, D (6 x 6) of eq. (26); internal_damping (12):
    D_int of W_d = -(I - G^+ G) D_int blkdiag(J) v."""
    X = two_pad_matrices(r)
    G_pinv, Z = X[:, 6:12], X[:, 12:]
    GpT = G_pinv.T
    J = GpT.dot(J_blk)                                # (G^T)^+ blkdiag(J)
    JT = J.T
    Jdot_o = GpT.dot(Jdot_v)
    # The object's load: M_aug = M + J^T M_o J, H_aug = H + J^T b_o,
    # b_o = M_o Jdot_o v - w_g.
    diag_mass, weight = _mass_constants(mass)
    M_o = diag_mass.copy()
    M_o[:3, :3] = inertia_W
    MoJ = M_o.dot(J)
    b_o = M_o.dot(Jdot_o)
    b_o[3:] -= weight
    M_aug = M + JT.dot(MoJ)
    H_aug = H + JT.dot(b_o)
    # (19)-(20), (24): A = Z^T blkdiag(J), A^T = Q R (see grasp_projection).
    # (LAPACK on the temporaries in place: overwrite, no copies; R^-1 from
    # the upper triangle before dorgqr overwrites it with Q.)
    qr, tau, _, info = _lapack.dgeqrf(Z.T.dot(J_blk).T, overwrite_a=1)
    R_inv, info3 = _lapack.dtrtri(qr[:6])
    Q, _, info2 = _lapack.dorgqr(qr, tau, overwrite_a=1)
    if info or info2 or info3:
        raise np.linalg.LinAlgError("A = Z^T blkdiag(J) is rank deficient "
                                    "(singular posture)")
    n = M.shape[0]
    QQt = Q.dot(Q.T)                                  # I - P (syrk)
    P = _eye(n) - QQt
    B_reduced = Z.dot(R_inv * _UPPER6)                # (J_c^T)^+ Q
    B = B_reduced.dot(Q.T)                              # (J_c^T)^+ (I - P)
    # (22), (26): M_c = P M + I - P; Lambda_c = (J M_c^-1 P J^T)^-1.
    MinvP = _solve(P.dot(M_aug) + QQt, P, overwrite_a=True)
    JMinvP = J.dot(MinvP)
    Jbv = J_blk.dot(v)
    xd_err = GpT.dot(Jbv)
    xd_err[3:] -= v_d
    # u1u = J^T (F - Lambda_c J M_c^-1 P tau_0) + tau_0 with
    # F = h_c + Lambda_c xdd_d - D xd_err - K x_err, h_c = Lambda_c
    # (J M_c^-1 P H_aug - Jdot_o v), and H_aug - tau_0 = posture.
    inner = JMinvP.dot(posture) - Jdot_o
    inner[3:] += a_d
    # Lambda_c inner = (J M_c^-1 P J^T)^-1 inner: one Cholesky solve (the
    # SPD 6 x 6 read from its upper triangle, i.e. symmetrised).
    _, L_inner, info = _lapack.dposv(JMinvP.dot(JT), inner, overwrite_a=1,
                                     overwrite_b=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"Lambda_c^-1 not positive definite "
                                    f"(posv info {info})")
    u1u = JT.dot(L_inner - D.dot(xd_err) - K.dot(x_err)) + (H_aug - posture)
    # Predicted wrenches: qdd = M_c^-1 P (u1u - H_aug), F = G^+ (M_o a_o -
    # w_g) - B (M_aug qdd + H_aug), a_o = J qdd + Jdot_o v.
    qdd = MinvP.dot(u1u - H_aug)
    c = G_pinv.dot(MoJ.dot(qdd) + b_o) - B.dot(M_aug.dot(qdd) + H_aug)
    # W_d = G^+ G y - y, y = D_int blkdiag(J) v.
    y = internal_damping * Jbv
    W_d = G_pinv.dot(X[:, :6].T.dot(y)) - y
    return ContactLaw(u1u=u1u, P=P, basis=Q,
                      model=WrenchModel(B=B, c=c, B_reduced=B_reduced),
                      tau_damp=J_blk.T.dot(W_d), J=J)
