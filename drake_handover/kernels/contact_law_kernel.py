"""`contact_law.contact_law` as one compiled call (contact_law_kernel.cpp,
C++ through pybind11): the same quantities, the same factorisations
(Householder QR with LAPACK's signs, the upper-triangular inverse, LU with
partial pivoting, Cholesky), as loops over the 6 x 6 .. 14 x 14 operands,
with no Python or numpy call inside.  The two-pad layout [G^T | G^+ | Z]
is contact_law's (passed in, not copied).

  contact_law(M, H, J_blk, Jdot_v, r, inertia_W, mass, v, posture, v_d,
              a_d, x_err, K, D, internal_damping) -> ContactLaw
      the drop-in of contact_law.contact_law (its arguments, result and
      LinAlgError); fresh arrays each call.  The values agree with the
      numpy/LAPACK form to rounding (tests/test_contact_law_kernel.py:
      1e-12 of each quantity's largest entry).

Layer: numerics.  numpy and the extension.
"""

from __future__ import annotations

import numpy as np

from drake_handover.control import contact_law as _law
try:
    from drake_handover.kernels import _contact_law_kernel
except ImportError as e:                     # an install from before it
    raise ImportError(
        "drake_handover's compiled kernels are not built (" + str(e) + "): "
        "install the package again (pip install -e . in the checkout), "
        "which compiles drake_handover/kernels/*.cpp") from None

_G_Z = float(_law.GRAVITY[2])
_MESSAGES = {1: "A = Z^T blkdiag(J) is rank deficient (singular posture)",
             2: "P M_aug + I - P is singular",
             3: "Lambda_c^-1 not positive definite"}


def contact_law(M, H, J_blk, Jdot_v, r, inertia_W, mass, v, posture, v_d,
                a_d, x_err, K, D, internal_damping) -> _law.ContactLaw:
    """See the module doc."""
    out, info = _contact_law_kernel.contact_law(
        M, H, J_blk, Jdot_v, r, inertia_W, float(mass), v, posture, v_d, a_d,
        x_err, K, D, internal_damping, _law._TWO_PAD_TEMPLATE,
        _law._TWO_PAD_POS, _law._TWO_PAD_SRC, _G_Z)
    if info:
        raise np.linalg.LinAlgError(_MESSAGES[info])
    u1u, P, Q, B, c, B_reduced, tau_damp, J = out
    return _law.ContactLaw(u1u=u1u, P=P, basis=Q,
                           model=_law.WrenchModel(B=B, c=c,
                                                  B_reduced=B_reduced),
                           tau_damp=tau_damp, J=J)
