"""The contact law of `drake_handover.control.contact_law`, equation by
equation: the test oracle of the fused `contact_law.contact_law`
(tests/test_grasp.py checks they agree within 1e-12).  Each function is one
equation of the paper, eqs. (19)-(27), as written in contact_law's module
doc; nothing in the package calls these.
"""


from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import lapack as _lapack

from drake_handover.control.contact_law import (GRAVITY, WrenchModel, _eye,
                                                _solve, _UPPER6)

_EYE6 = np.eye(6)


def skew(v: np.ndarray) -> np.ndarray:
    """[v]x, so that skew(a) @ b == cross(a, b)."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def grasp_matrix(p_contacts: np.ndarray, p_object: np.ndarray) -> np.ndarray:
    """G (6 x 6k): object wrench [m; f] about p_object from the k contact
    wrenches [m_i; f_i] applied at the points p_contacts (k x 3), all
    expressed in the same frame.  G_i = [[I, [r_i]x], [0, I]],
    r_i = p_i - p_object."""
    p_contacts = np.asarray(p_contacts, dtype=float).reshape(-1, 3)
    rows = ([], [], [], [], [], [])
    for x, y, z in (p_contacts - p_object).tolist():
        rows[0].extend((1.0, 0.0, 0.0, 0.0, -z, y))
        rows[1].extend((0.0, 1.0, 0.0, z, 0.0, -x))
        rows[2].extend((0.0, 0.0, 1.0, -y, x, 0.0))
        rows[3].extend((0.0, 0.0, 0.0, 1.0, 0.0, 0.0))
        rows[4].extend((0.0, 0.0, 0.0, 0.0, 1.0, 0.0))
        rows[5].extend((0.0, 0.0, 0.0, 0.0, 0.0, 1.0))
    return np.array(rows)


def _pinv(A: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    return np.linalg.pinv(A, rcond=rtol)


def _inv6(A: np.ndarray) -> np.ndarray:
    """A^-1 for a 6 x 6 A (gesv on the identity, as numpy.linalg.inv)."""
    return _solve(A, _EYE6)


def stacked_jacobian(J1: np.ndarray, J2: np.ndarray) -> np.ndarray:
    """blkdiag(J1, J2) of eq. (24), each J_i (6 x n_i) over its own arm's
    joints."""
    J1, J2 = np.atleast_2d(J1), np.atleast_2d(J2)
    out = np.zeros((J1.shape[0] + J2.shape[0], J1.shape[1] + J2.shape[1]))
    out[:J1.shape[0], :J1.shape[1]] = J1
    out[J1.shape[0]:, J1.shape[1]:] = J2
    return out


def constraint_jacobian(G: np.ndarray, J_blk: np.ndarray) -> np.ndarray:
    """J_c = (I - G^+ G) blkdiag(J1, J2), eq. (24)."""
    N_G = np.eye(G.shape[1]) - _pinv(G) @ G
    return N_G @ J_blk


def projector(J_c: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """P = I - J_c^+ J_c, eqs. (19)-(20): symmetric, idempotent, J_c P = 0."""
    n = J_c.shape[1]
    P = np.eye(n) - _pinv(J_c, rtol) @ J_c
    return 0.5 * (P + P.T)


def grasp_pinv(G: np.ndarray) -> np.ndarray:
    """G^+ = G^T (G G^T)^-1 (G has full row rank 6 for two pads)."""
    return G.T @ _inv6(G @ G.T)


@dataclass
class GraspProjection:
    """The grasp's projections (see `grasp_projection`)."""
    G_pinv: np.ndarray      # (12 x 6) G^+
    J_c: np.ndarray         # (12 x n) eq. (24)
    P: np.ndarray           # (n x n) eqs. (19)-(20)
    JcT_pinv: np.ndarray    # (12 x n) (J_c^T)^+ = (J_c^+)^T
    constrained_basis: np.ndarray  # (n x 6) orthonormal basis of range(I - P)


def grasp_projection(G: np.ndarray, J_blk: np.ndarray) -> GraspProjection:
    """J_c, P and (J_c^T)^+ without a 12 x 14 SVD.  With Z (12 x 6) a basis
    of null(G) (the internal wrenches; Z = [I; -G_2^-1 G_1], G Z = 0),
    A = Z^T blkdiag(J) (6 x n, full row rank away from singular postures)
    and its thin QR A^T = Q R (Q: n x 6 orthonormal):
      J_c = Z (Z^T Z)^-1 A,   I - P = A^T (A A^T)^-1 A = Q Q^T,
      (J_c^T)^+ = Z (A A^T)^-1 A = Z R^-1 Q^T,
    each independent of the choice of the basis Z.  The same matrices as
    `constraint_jacobian`, `projector` and a pseudo-inverse (tests check
    it), one 14 x 6 QR and 6 x 6 solves (LAPACK, direct).  G is a
    `grasp_matrix` (blocks [[I, [r_i]x], [0, I]])."""
    k = G.shape[1] // 2
    n = J_blk.shape[1]
    Z = np.empty((2 * k, k))
    Z[:k] = _eye(k)
    if k == 6:
        # G_i = [[I, S_i], [0, I]] (`grasp_matrix`), so G_2^-1 G_1 =
        # [[I, S_1 - S_2], [0, I]] without a solve.
        Z[k:] = -_EYE6
        Z[6:9, 3:6] = G[:3, 9:12] - G[:3, 3:6]
    else:
        Z[k:] = -_solve(G[:, k:], G[:, :k])           # G Z = 0
    A = Z.T @ J_blk
    # Householder QR of A^T (Fortran-ordered view: no copy).
    qr, tau, _, info = _lapack.dgeqrf(A.T)
    if info != 0:
        raise np.linalg.LinAlgError(f"geqrf info {info}")
    Q, _, info = _lapack.dorgqr(qr, tau)
    # R^-1 (dtrtri reads and writes the upper triangle only; below it are
    # the Householder vectors).
    R_inv, info2 = _lapack.dtrtri(qr[:k])
    R_inv = R_inv * _UPPER6 if k == 6 else np.triu(R_inv)
    if info != 0 or info2 != 0:
        raise np.linalg.LinAlgError("A = Z^T blkdiag(J) is rank deficient "
                                    "(singular posture)")
    P = _eye(n) - Q @ Q.T     # Q Q^T is a BLAS syrk: exactly symmetric
    return GraspProjection(G_pinv=grasp_pinv(G),
                           J_c=Z @ _solve(Z.T @ Z, A), P=P,
                           JcT_pinv=(Z @ R_inv) @ Q.T,
                           constrained_basis=Q)


def constrained_inertia(P: np.ndarray, M: np.ndarray) -> np.ndarray:
    """M_c = P M + I - P, eq. (22) (full rank when M is)."""
    return P @ M + _eye(M.shape[0]) - P


def constrained_acceleration(M_c: np.ndarray, P: np.ndarray,
                             tau: np.ndarray, H: np.ndarray) -> np.ndarray:
    """qdd = M_c^-1 P (tau - H), eq. (23)."""
    return _solve(M_c, P @ (tau - H))


def object_jacobian(G: np.ndarray, J_blk: np.ndarray,
                    G_pinv: np.ndarray | None = None) -> np.ndarray:
    """J (6 x n): the object twist [w; v] at G's reference point from the
    pads' twists, (G^T)^+ blkdiag(J1, J2) = (G^+)^T blkdiag(J1, J2).  Its
    transpose maps an object wrench F_o to the joint torques of the pad
    wrenches G^+ F_o."""
    G_pinv = _pinv(G) if G_pinv is None else G_pinv
    return G_pinv.T @ J_blk


@dataclass
class ObjectModel:
    """The held object as the arms' load (see the module doc)."""
    J: np.ndarray            # (6 x n) object Jacobian (G^T)^+ blkdiag(J)
    M_o: np.ndarray          # (6 x 6) blkdiag(I_o, m_o I), world frame
    w_g: np.ndarray          # (6) gravity wrench on the object [0; m_o g]
    Jdot_qdot: np.ndarray    # (6) Jdot_o qd
    M_add: np.ndarray        # (n x n) J^T M_o J
    H_add: np.ndarray        # (n) J^T (M_o Jdot_o qd - w_g)

    def required_wrench(self, qdd: np.ndarray) -> np.ndarray:
        """The object wrench the pads must exert, M_o a_o - w_g."""
        return self.M_o @ (self.J @ qdd + self.Jdot_qdot) - self.w_g


def _object_constants(mass: float):
    """(M_o with a zero inertia block, w_g) for this mass."""
    M_o = np.zeros((6, 6))
    M_o[3:, 3:] = mass * np.eye(3)
    w_g = np.zeros(6)
    w_g[3:] = mass * GRAVITY
    return M_o, w_g


def object_model(G: np.ndarray, J_blk: np.ndarray, mass: float,
                 inertia_W: np.ndarray, Jdot_qdot_o: np.ndarray,
                 G_pinv: np.ndarray | None = None) -> ObjectModel:
    """The object's load on the arms: M_aug = M + M_add, H_aug = H + H_add."""
    J = object_jacobian(G, J_blk, G_pinv)
    M_o, w_g = _object_constants(float(mass))
    M_o = M_o.copy()
    M_o[:3, :3] = inertia_W
    Jdot_qdot_o = np.asarray(Jdot_qdot_o, dtype=float)
    return ObjectModel(J=J, M_o=M_o, w_g=w_g, Jdot_qdot=Jdot_qdot_o,
                       M_add=J.T @ M_o @ J,
                       H_add=J.T @ (M_o @ Jdot_qdot_o - w_g))


@dataclass
class ImpedanceResult:
    """What eq. (26) produced."""
    u1u: np.ndarray          # (n) joint torque, before the projection P
    Lambda_c: np.ndarray     # (6 x 6) constrained Cartesian inertia
    h_c: np.ndarray          # (6) Cartesian bias force
    F: np.ndarray            # (6) the commanded object wrench
    # (n x n) M_c^-1 P, for reuse by `predicted_wrench_model`.
    MinvP: np.ndarray | None = None


def cartesian_impedance(J: np.ndarray, M_c: np.ndarray, P: np.ndarray,
                        H: np.ndarray, Jdot_qdot: np.ndarray,
                        xdd_d: np.ndarray, xd_err: np.ndarray,
                        x_err: np.ndarray, K: np.ndarray, D: np.ndarray,
                        tau_0: np.ndarray | None = None) -> ImpedanceResult:
    """u1u of eq. (26) with Lambda_c = (J M_c^-1 P J^T)^-1 (our reading, see
    the module doc) and h_c = Lambda_c (J M_c^-1 P H - Jdot qd).

    x_err = x - x_d and xd_err = xd - xd_d are 6-vectors [rotation; position]
    (rotation as a world-frame rotation vector); K and D are 6-vectors or
    6 x 6.  tau_0, if given, is a joint torque applied in the dynamically
    consistent null space of the object task (leaves xdd unchanged)."""
    K = np.diag(K) if np.ndim(K) == 1 else np.asarray(K)
    D = np.diag(D) if np.ndim(D) == 1 else np.asarray(D)
    MinvP = _solve(M_c, P)                               # M_c^-1 P
    JMinvP = J @ MinvP
    Lambda_inv = JMinvP @ J.T
    Lambda_c = _inv6(0.5 * (Lambda_inv + Lambda_inv.T))
    h_c = Lambda_c @ (JMinvP @ H - Jdot_qdot)
    F = h_c + Lambda_c @ xdd_d - D @ xd_err - K @ x_err
    if tau_0 is None:
        u1u = J.T @ F
    else:
        u1u = J.T @ (F - Lambda_c @ (JMinvP @ tau_0)) + tau_0
    return ImpedanceResult(u1u=u1u, Lambda_c=Lambda_c, h_c=h_c, F=F,
                           MinvP=MinvP)


def predicted_wrench_model(M: np.ndarray, H: np.ndarray, P: np.ndarray,
                           M_c: np.ndarray, J_c: np.ndarray, G: np.ndarray,
                           u1u: np.ndarray,
                           obj: ObjectModel | None = None,
                           proj: GraspProjection | None = None,
                           MinvP: np.ndarray | None = None
                           ) -> WrenchModel:
    """The contact wrenches predicted from the model as affine functions of
    u1c (docs/paper_reading.md): J_c^T lambda = (I - P)(M qdd + H - tau), qdd from eq.
    (23).  M, H (and M_c) are the augmented ones when `obj` is given.
    Returns the wrenches the pads exert on the object:
    G^+ (M_o a_o - w_g) - lambda.  `MinvP` (M_c^-1 P, e.g. from
    `cartesian_impedance`) saves a solve: qdd = M_c^-1 P (P u1u - H)."""
    n = M.shape[0]
    I_P = _eye(n) - P
    if MinvP is None:
        qdd = _solve(M_c, P @ (P @ u1u - H))         # P tau = P u1u
    else:
        qdd = MinvP @ (u1u - H)                      # P P = P
    if proj is None:
        JcT_pinv, G_pinv = _pinv(J_c).T, _pinv(G)
    else:
        JcT_pinv, G_pinv = proj.JcT_pinv, proj.G_pinv
    B = JcT_pinv @ I_P                                # (J_c^T)^+ (I - P)
    external = (np.zeros(6) if obj is None else obj.required_wrench(qdd))
    c = G_pinv @ external - B @ (M @ qdd + H)
    return WrenchModel(B=B, c=c)
