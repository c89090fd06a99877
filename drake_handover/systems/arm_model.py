"""`ArmModel`: the arms-only plant's dynamics and pad kinematics at a state
x, computed once per state for every block that reads them.

The contact controller (`ProjectedInverseDynamics`) and the grip-load
observer (`PadWrenchObserver`) both evaluate, every 1 kHz tick, the arms'
M(q), Drake's bias term C(q, v) v, the gravity torque and the pads'
Jacobians at the same robot state (each on its own model of the arms, never
the simulated plant).  One `ArmModel` shared by both computes them on its
own context of the plant and returns the stored arrays while x is
unchanged (the key is x's bytes, so either block may ask first and a
changed state is never served stale).  Callers must not modify the
returned arrays.

  terms(x)               ArmTerms: M, bias = C v, gravity = tau_g (Drake's
                         sign: the torque gravity exerts), H = C v - tau_g,
                         J_blk = blkdiag(J_1, J_2) (12 x n, the pads'
                         pad_contact frames, world), Jdot_v (12, their bias
                         spatial accelerations [alpha; a]), R_WC (2 x 3 x
                         3) and p_pads (2 x 3) the pads' poses
  coriolis_transpose(x)  C(q, v)^T v by support.coriolis_transpose_term
                         (M one step eps = 1e-6 / |v| along v ahead, on a
                         second context; 0 at rest)

Two backends compute the same terms (to ~1e-14, tests/test_arm_model.py):
`backend="pinocchio"` (the default: control/arm_model.py's PinocchioArms,
the plant's bodies rebuilt in Pinocchio, ~3x fewer microseconds a state,
docs/speed.md) and `backend="drake"` (the plant's own Calc* calls on a
context).

Not a LeafSystem: a numerics cache the systems hold (no ports, no state).

Layer: systems.  Imports support.py and arm_model.py (numerics) and
pydrake only.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from drake_handover.control import support
from drake_handover.control.arm_model import PinocchioArms


class ArmTerms:
    """The arms' terms at one state (see the module doc)."""
    __slots__ = ("M", "bias", "gravity", "H", "J_blk", "Jdot_v", "R_WC",
                 "p_pads")

    def __init__(self, M, bias, gravity, J_blk, Jdot_v, R_WC, p_pads):
        self.M, self.bias, self.gravity = M, bias, gravity
        self.H = bias - gravity
        self.J_blk, self.Jdot_v = J_blk, Jdot_v
        self.R_WC, self.p_pads = R_WC, p_pads


class ArmModel:
    """See the module doc.  `plant`: the arms-only plant (nq == nv,
    finalized); `pad_frames`: its two pad_contact frames; `backend`:
    "pinocchio" or "drake"."""

    BACKENDS = ("pinocchio", "drake")

    def __init__(self, plant: MultibodyPlant, pad_frames,
                 backend: str = "pinocchio"):
        if backend not in self.BACKENDS:
            raise ValueError(f"ArmModel: backend = {backend!r}; allowed: "
                             f"{', '.join(self.BACKENDS)}")
        self.plant = plant
        self.pads = tuple(pad_frames)
        self.n = plant.num_velocities()
        self.backend = backend
        self._pin = (PinocchioArms(plant, self.pads)
                     if backend == "pinocchio" else None)
        self._ctx = plant.CreateDefaultContext()
        self._ahead = plant.CreateDefaultContext()
        self._world = plant.world_frame()
        self._zero3 = np.zeros(3)
        self._key = None
        self._terms = None
        self._ct_key = None
        self._ct = None

    def terms(self, x: np.ndarray) -> ArmTerms:
        key = np.asarray(x, dtype=float).tobytes()
        if key == self._key:
            return self._terms
        return self._compute(key, x)

    def _compute(self, key: bytes, x: np.ndarray) -> ArmTerms:
        """The terms at x (key: x's bytes), stored."""
        n = self.n
        if self._pin is not None:
            x = np.asarray(x, dtype=float)
            M, bias, gravity, J_blk, Jdot_v, X = self._pin.terms(x[:n],
                                                                 x[n:])
            terms = ArmTerms(M, bias, gravity, J_blk, Jdot_v, X[:, :, :3],
                             X[:, :, 3])
            self._key, self._terms = key, terms
            return terms
        plant, ctx = self.plant, self._ctx
        plant.SetPositionsAndVelocities(ctx, x)
        world, zero3, kV = self._world, self._zero3, JacobianWrtVariable.kV
        left, right = self.pads
        # Each pad's block written in place (C order, as the law's
        # products expect).
        J_blk = np.empty((12, n))
        J_blk[:6] = plant.CalcJacobianSpatialVelocity(
            ctx, kV, left, zero3, world, world)
        J_blk[6:] = plant.CalcJacobianSpatialVelocity(
            ctx, kV, right, zero3, world, world)
        Jdot_v = np.empty(12)
        # [alpha; a] and [R | p]: one conversion each.
        Jdot_v[:6] = plant.CalcBiasSpatialAcceleration(
            ctx, kV, left, zero3, world, world).get_coeffs()
        Jdot_v[6:] = plant.CalcBiasSpatialAcceleration(
            ctx, kV, right, zero3, world, world).get_coeffs()
        # The poses [R | p] (2 x 3 x 4); R_WC and p_pads are views of it.
        X = np.empty((2, 3, 4))
        X[0] = left.CalcPoseInWorld(ctx).GetAsMatrix34()
        X[1] = right.CalcPoseInWorld(ctx).GetAsMatrix34()
        terms = ArmTerms(plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx),
                         plant.CalcGravityGeneralizedForces(ctx), J_blk,
                         Jdot_v, X[:, :, :3], X[:, :, 3])
        self._key, self._terms = key, terms
        return terms

    def coriolis_transpose(self, x: np.ndarray) -> np.ndarray:
        key = np.asarray(x, dtype=float).tobytes()
        if key == self._ct_key:
            return self._ct
        n = self.n
        terms = self._terms if key == self._key else self._compute(key, x)
        v = x[n:]
        speed = math.sqrt(float(v.dot(v)))
        if speed > 1e-9:
            eps = 1e-6 / speed
            q_ahead = x[:n] + eps * v
            if self._pin is not None:
                M_ahead = self._pin.mass_matrix(q_ahead)
            else:
                self.plant.SetPositions(self._ahead, q_ahead)
                M_ahead = self.plant.CalcMassMatrix(self._ahead)
            ct = support.coriolis_transpose_term(terms.M, M_ahead, eps, v,
                                                 terms.bias)
        else:
            ct = np.zeros(n)
        self._ct_key, self._ct = key, ct
        return ct


def observer_model(owner: str, plant, pad_frames, gain: float,
                   period: float, arm_model: "ArmModel | None") -> "ArmModel":
    """The ArmModel a momentum observer `owner` runs on: `arm_model` when
    it is of `plant` and `pad_frames` (to share one evaluation per tick),
    a new one when None.  Raises ValueError unless 0 < gain * period < 1
    (the discrete observer's stability) or for another plant's model."""
    if not 0.0 < gain * period < 1.0:
        raise ValueError(f"{owner}: gain * period = {gain * period}; "
                         "allowed: in (0, 1)")
    pad_frames = tuple(pad_frames)
    if arm_model is None:
        return ArmModel(plant, pad_frames)
    if arm_model.plant is not plant or arm_model.pads != pad_frames:
        raise ValueError(f"{owner}: arm_model is of another plant or other "
                         "pad frames")
    return arm_model
