"""The contact controller's per-step law, fused: eqs. (19)-(26) and the
predicted pad wrenches of `grasp` for two pads about their midpoint
(`contact_law`), with G, G^+ and a null(G) basis in closed form
(`two_pad_matrices`), in as few numpy/LAPACK calls as it takes.  The
equation-by-equation functions of `grasp` are its reference
(tests/test_grasp.py checks they agree).

Layer: numerics.  numpy and scipy's LAPACK only.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.linalg import lapack as _lapack

from drake_handover.control.grasp import (GRAVITY, WrenchModel, _UPPER6, _eye,
                                  _solve)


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
      G = `grasp_matrix`, with S = [r]x: G = [[I, S, I, -S], [0, I, 0, I]];
      G G^T = blkdiag(2 ((1 + |r|^2) I - r r^T), 2 I), whose inverse is
      blkdiag(h (I + r r^T), I / 2), h = 1 / (2 (1 + |r|^2)) (Sherman-
      Morrison), so G^+ = G^T (G G^T)^-1 = [[A, 0], [-h S, I/2], [A, 0],
      [h S, I/2]] with A = h (I + r r^T) ([r]x r = 0);
      Z = [I; [[-I, -2 S], [0, -I]]], a basis of null(G) (G Z = 0), the
      one of `grasp_projection`.
    A constant template and one scatter of 15 values and their negatives
    (_TWO_PAD_LAYOUT), ~2 us instead of ~10 numpy calls."""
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
    """The per-step law of two pads about their midpoint, fused: the same
    quantities as `grasp_projection`, `object_model`, `constrained_inertia`,
    `cartesian_impedance` (tau_0 = H_aug - posture) and
    `predicted_wrench_model` composed (tests check it), in ~50 numpy and
    LAPACK calls instead of ~150.

    M, H: the arms' (not augmented); J_blk (12 x n), Jdot_v (12): the pads';
    r = (p_1 - p_2) / 2; inertia_W: the object's about its centre, world
    axes; posture: the null-space spring and damper torque
    k (q - q_ref) + d v (tau_0 = H_aug - posture); v_d, a_d: the desired
    object velocity and acceleration (the desired angular ones zero);
    x_err (6) = x - x_d; K, D (6 x 6) of eq. (26); internal_damping (12):
    D_int of W_d = -(I - G^+ G) D_int blkdiag(J) v.

    Products are ndarray.dot, not @: on these 3 x 3 .. 14 x 14 operands @
    goes through numpy's matmul gufunc and iterator set-up, about twice
    dot's per-call cost (same BLAS, same values)."""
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
