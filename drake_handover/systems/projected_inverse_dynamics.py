"""The contact-phase controller u1: projected inverse dynamics, eqs. (19)-(27).

A thin LeafSystem over `drake_handover.grasp`.  Each control period (1 kHz)
it evaluates, on its OWN model of the two arms (the arms-only plant's
context, never the simulated plant's):
  * M(q), H(q, qd) = C(q, qd) qd - tau_g(q), the pads' Jacobians J_1, J_2
    and bias accelerations Jdot qd (pad_contact frames, world);
  * G, J_c (24), P (19)-(20), M_c (22) with the box as the arms' known
    load (augmented M and H: its mass, inertia and weight, see grasp.py);
  * u1u, the object Cartesian impedance of eq. (26) toward the desired
    object trajectory, plus a null-space torque (added): the bias H_aug
    that h_c leaves out of the self-motion space, and a posture spring and
    damping toward the posture at activation;
  * u1c, the QP of eq. (27) on the model-predicted pad wrenches (solved in
    the 6 internal unknowns; Clarabel second-order cone by default);
  * tau = P u1u + (I - P) u1c (25), plus an added damping of the pads'
    relative motion, blkdiag(J)^T W_d with the internal wrench
    W_d = -(I - G^+ G) D_int blkdiag(J) qd (translation and rotation
    gains; it vanishes in a rigid grasp, where blkdiag(J) qd lies in
    range(G^T), and damps the pads' closing onto the box from the
    standoff), clipped at the effort limits.  The QP and the predicted
    wrenches leave this damping out (inside the QP, it would be cancelled to
    keep the squeeze).
The torque is held (zero-order hold) until the next period, like a real
1 kHz joint-torque interface; outputs read the discrete state.

The object pose x is estimated from the pads alone (no force or object
sensor): its position is the midpoint of the two pad_contact origins and its
orientation the mean of the two pads' orientations, each times its offset
latched at activation, so the object frame is world-aligned at activation.  The desired orientation is
the one at activation (the hold job carries the box without turning it).

Activation, either by time or by mode:
  * `contact_mode` input not connected: the controller does nothing
    (outputs zero) before `start_time`; at the first period at or after it,
    it latches the orientation offsets and the posture reference, then runs;
  * `contact_mode` connected (e.g. `HybridSelector`'s `mode`, for the
    end-to-end job): it runs every period; while the mode is free it
    re-latches its references at the current pose each period (so its
    torque is ready on the tick the selector declares contact, which reads
    this output in the same tick); while the mode is contact it holds them,
    and counts QP failures and saturated steps.  Before contact (a standoff gap), the QP's
squeeze closes the pads, slowed by the internal damping; with the box's
inertia in the model, the rotational gains must stay small enough for the
pads' own small inertia about the grasp axis (see GraspConfig).  The hold job forces the switch at t0
with `HybridSelector`; detection is the end-to-end job's.

Ports
  inputs
    robot_state             (28) [q_l, q_r, v_l, v_r]
    desired_object_state    (9)  [p_d, v_d, a_d] of the object's centre, world
    contact_mode            (1)  optional, see Activation
  outputs
    actuation               (14) [tau_l, tau_r], clipped at the effort limits
    predicted_wrenches      (12) per pad, the wrench the pad exerts on the
                                 object in the pad frame at pad_contact,
                                 [m_x, m_y, m_z, f_x, f_y, f_z] (f_z: squeeze)
    qp_status               (4)  [last solve ok (0/1), failures so far,
                                 saturated steps so far, active (0/1)]
    object_pose_error       (6)  [rotation vector; position] x - x_d

Layer: systems.  Imports numerics (grasp.py) and pydrake only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from pydrake.math import RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from drake_handover.rotation import exp_rotation
from drake_handover import grasp
from drake_handover.systems.impedance import plant_effort_limits


@dataclass
class ControllerParams:
    """The numbers of the contact controller (from GraspConfig + world)."""
    # Object mass the controller assumes, kg.
    object_mass: float
    # Object rotational inertia about its centre (3 x 3, object axes).
    object_inertia: np.ndarray
    # One grasp.PadLimits per pad (left, right).
    pad_limits: list
    # "socp" (Clarabel) or "pyramid" (OSQP).
    cone: str = "socp"
    # Object impedance K_d of eq. (26): [rotation (N m/rad) x3, position (N/m) x3].
    stiffness: np.ndarray = field(
        default_factory=lambda: np.array([40.0] * 3 + [1500.0] * 3))
    # Object impedance D_d of eq. (26): [N m s/rad x3, N s/m x3].
    damping: np.ndarray = field(
        default_factory=lambda: np.array([2.0] * 3 + [150.0] * 3))
    # Null-space posture stiffness (N m/rad) and damping (N m s/rad) (added).
    null_stiffness: float = 5.0
    null_damping: float = 3.0
    # Damping of the pads' relative motion (added): N s/m, N m s/rad.
    internal_translational_damping: float = 400.0
    internal_rotational_damping: float = 0.5
    # Weight of the added pad-moment cost in the QP (0: the paper's cost).
    moment_weight: float = 0.0
    # Controller period, s.
    period: float = 0.001
    # Activation time, s.
    start_time: float = 0.0


def _rotation_vector(R: np.ndarray) -> np.ndarray:
    """log(R) as angle * axis.  Closed form (the rotations here stay far
    from pi); within ~0.45 rad of pi, Drake's projection and AngleAxis."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    c = 0.5 * (r00 + r11 + r22 - 1.0)
    if c < -0.9:
        aa = RotationMatrix(
            RotationMatrix.ProjectToRotationMatrix(R)).ToAngleAxis()
        return aa.angle() * aa.axis()
    vx, vy, vz = r21 - r12, r02 - r20, r10 - r01
    s = 0.5 * math.sqrt(vx * vx + vy * vy + vz * vz)
    angle = math.atan2(s, c)
    f = (0.5 * (1.0 + angle * angle / 6.0) if angle < 1e-4
         else 0.5 * angle / s)
    return np.array([f * vx, f * vy, f * vz])


class ProjectedInverseDynamics(LeafSystem):
    """u1 of eq. (25) with the eq. (26) impedance and the eq. (27) QP.

    Args:
      plant: the arms-only MultibodyPlant (nq == nv == 14, finalized).
      pad_frames: (left, right) pad_contact frames of `plant`.
      params: ControllerParams.
      effort_limits: 14 clip limits; None takes the actuators' limits.
    """

    def __init__(self, plant: MultibodyPlant, pad_frames: tuple,
                 params: ControllerParams, effort_limits=None):
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("ProjectedInverseDynamics: the plant must be "
                             "finalized")
        self._plant = plant
        self._n = n = plant.num_velocities()
        if plant.num_positions() != n or plant.num_actuated_dofs() != n:
            raise ValueError("ProjectedInverseDynamics needs nq == nv == nu")
        self._pads: tuple[Frame, Frame] = tuple(pad_frames)
        self._params = params
        self._limits = (plant_effort_limits(plant) if effort_limits is None
                        else np.asarray(effort_limits, float))
        self._neg_limits = -self._limits
        self._B_T = plant.MakeActuationMatrix().T
        self._B_is_identity = bool(np.array_equal(self._B_T, np.eye(n)))
        self._context = plant.CreateDefaultContext()
        # The last kinematics (_kinematics is memoised on the state).
        self._kin_x = None
        self._kin = None
        # Constants of the per-step law.
        self._zero3 = np.zeros(3)
        self._world = plant.world_frame()
        self._K, self._D = (
            np.diag(g) if np.ndim(g) == 1 else np.asarray(g, dtype=float)
            for g in (np.asarray(params.stiffness, dtype=float),
                      np.asarray(params.damping, dtype=float)))
        d = np.array([params.internal_rotational_damping] * 3
                     + [params.internal_translational_damping] * 3)
        self._d_int = np.concatenate([d, d])
        self._qp = grasp.GraspQP(n, params.pad_limits, params.cone,
                                 moment_weight=params.moment_weight,
                                 reduced=6)
        # Wall time of the last QP solve and of the last whole step (s).
        self.last_solve_time_s = math.nan
        self.last_step_time_s = math.nan
        self.solve_times: list[float] = []
        self.step_times: list[float] = []
        self.record_timing = False

        self._x_in = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._xd_in = self.DeclareVectorInputPort("desired_object_state", 9)
        # Optional: when connected, the controller runs every period and is
        # active (counts failures/saturation, holds its references) while
        # contact_mode > 0.5; start_time is then ignored.
        self._mode_in = self.DeclareVectorInputPort("contact_mode", 1)
        # Discrete state groups.
        self._tau_state = self.DeclareDiscreteState(n)
        self._wrench_state = self.DeclareDiscreteState(12)
        # [ok, failures, saturated_steps, active]
        self._status_state = self.DeclareDiscreteState(4)
        self._error_state = self.DeclareDiscreteState(6)
        # Latched at activation: R_LO (9), R_RO (9), q_ref (n); then the
        # last feasible u1c (n).
        self._latch_state = self.DeclareDiscreteState(18 + 2 * n)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0,
                                                self._update)
        self.DeclareStateOutputPort("actuation", self._tau_state)
        self.DeclareStateOutputPort("predicted_wrenches", self._wrench_state)
        self.DeclareStateOutputPort("qp_status", self._status_state)
        self.DeclareStateOutputPort("object_pose_error", self._error_state)

    # -- the law, on plain vectors ---------------------------------------
    def _kinematics(self, x: np.ndarray):
        """M, H, blkdiag(J), the pads' Jdot v and poses at state x.  Memoised
        on x (the re-latch and the law of one tick share it); callers must
        not modify the returned arrays."""
        key = np.asarray(x, dtype=float).tobytes()
        if key == self._kin_x:
            return self._kin
        plant, ctx, n = self._plant, self._context, self._n
        plant.SetPositionsAndVelocities(ctx, x)
        M = plant.CalcMassMatrix(ctx)
        H = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
        world = self._world
        J_blk = np.empty((12, n))                      # blkdiag(J1, J2)
        bias = np.empty(12)
        poses = []
        for i, frame in enumerate(self._pads):
            J_blk[6 * i:6 * i + 6] = plant.CalcJacobianSpatialVelocity(
                ctx, JacobianWrtVariable.kV, frame, self._zero3, world,
                world)
            a = plant.CalcBiasSpatialAcceleration(
                ctx, JacobianWrtVariable.kV, frame, self._zero3, world, world)
            bias[6 * i:6 * i + 3] = a.rotational()
            bias[6 * i + 3:6 * i + 6] = a.translational()
            poses.append(plant.CalcRelativeTransform(ctx, world, frame))
        self._kin_x = key
        self._kin = (M, H, J_blk, bias, poses)
        return self._kin

    def compute(self, x: np.ndarray, xd: np.ndarray, latch: np.ndarray):
        """One step of the law on plain vectors.  Returns (tau unclipped,
        QpSolution, pose error (6))."""
        n, p = self._n, self._params
        q, v = x[:n], x[n:]
        M, H, J_blk, Jdot_v, poses = self._kinematics(x)
        R_WC = [X.rotation().matrix() for X in poses]
        p_pads = np.array([X.translation() for X in poses])
        p_o = 0.5 * (p_pads[0] + p_pads[1])
        G = grasp.grasp_matrix(p_pads, p_o)
        proj = grasp.grasp_projection(G, J_blk)
        P = proj.P
        p_d, v_d, a_d = xd[:3], xd[3:6], xd[6:9]
        # The object orientation: the mean of the two pads' (each times its
        # offset latched at activation), consistent with J's mean rotation.
        R_a = R_WC[0] @ latch[:9].reshape(3, 3)
        R_b = R_WC[1] @ latch[9:18].reshape(3, 3)
        half = 0.5 * _rotation_vector(R_a.T @ R_b)
        R_WO = R_a @ exp_rotation(half)
        q_ref = latch[18:18 + n]
        Jdot_v_o = proj.G_pinv.T @ Jdot_v
        obj = grasp.object_model(G, J_blk, p.object_mass,
                                 R_WO @ p.object_inertia @ R_WO.T, Jdot_v_o,
                                 proj.G_pinv)
        J = obj.J
        M_aug, H_aug = M + obj.M_add, H + obj.H_add
        M_c = grasp.constrained_inertia(P, M_aug)
        x_err = np.empty(6)
        x_err[:3] = _rotation_vector(R_WO)
        x_err[3:] = p_o - p_d
        xd_err = J @ v
        xd_err[3:] -= v_d
        xdd_d = np.zeros(6)
        xdd_d[3:] = a_d
        # The null-space torque carries the gravity/bias H_aug too: h_c of
        # eq. (26) compensates only the task part of P H (J^T h_c = H -
        # N^T H), and without N^T H the two elbows would sag.
        tau_0 = H_aug - p.null_stiffness * (q - q_ref) - p.null_damping * v
        imp = grasp.cartesian_impedance(J, M_c, P, H_aug, Jdot_v_o, xdd_d,
                                        xd_err, x_err, self._K, self._D,
                                        tau_0=tau_0)
        # (J_c itself is not needed: proj carries (J_c^T)^+.)
        model = grasp.predicted_wrench_model(M_aug, H_aug, P, M_c, None, G,
                                             imp.u1u, obj, proj, imp.MinvP)
        sol = self._qp.solve(P, model, R_WC, proj.constrained_basis)
        # The damping of the pads' relative motion, added after the QP:
        # W_d = -(I - G^+ G) D_int blkdiag(J) v.
        y = self._d_int * (J_blk @ v)
        W_d = proj.G_pinv @ (G @ y) - y
        tau = grasp.split_torque(P, imp.u1u, sol.u1c) + J_blk.T @ W_d
        return tau, sol, x_err

    # -- events -----------------------------------------------------------
    def _activate(self, x: np.ndarray) -> np.ndarray:
        n = self._n
        _, _, _, _, poses = self._kinematics(x)
        latch = np.zeros(18 + 2 * n)
        # R_LO, R_RO such that the object frame is world-aligned now.
        latch[:9] = poses[0].rotation().matrix().T.reshape(-1)
        latch[9:18] = poses[1].rotation().matrix().T.reshape(-1)
        latch[18:18 + n] = x[:n]
        return latch

    def _update(self, context, discrete_state) -> None:
        if self._mode_in.HasValue(context):
            active = float(self._mode_in.Eval(context)[0]) > 0.5
        elif context.get_time() < self._params.start_time - 1e-12:
            return
        else:
            active = True
        start = time.perf_counter()
        n = self._n
        x = self._x_in.Eval(context)
        xd = self._xd_in.Eval(context)
        status = context.get_discrete_state(self._status_state).CopyToVector()
        latch = context.get_discrete_state(self._latch_state).CopyToVector()
        if not active or status[3] < 0.5:
            # (Re)latch the references at the current pose: on the first
            # active tick, and on every tick while `contact_mode` says free
            # (so the law is ready on the tick contact is declared).
            last_u1c = latch[18 + n:].copy()
            latch = self._activate(x)
            latch[18 + n:] = last_u1c
        self._qp.reset(latch[18 + n:])
        self._qp.failures = int(status[1])
        tau, sol, x_err = self.compute(x, xd, latch)
        u = tau if self._B_is_identity else self._B_T @ tau
        if not np.isfinite(u).all():
            u = context.get_discrete_state(self._tau_state).CopyToVector()
        clipped = np.minimum(np.maximum(u, self._neg_limits), self._limits)
        status[0] = 1.0 if sol.success else 0.0
        if active:
            status[1] = float(self._qp.failures)
            status[2] += 1.0 if (np.abs(u) > self._limits).any() else 0.0
        status[3] = 1.0 if active else 0.0
        latch[18 + n:] = sol.u1c
        discrete_state.set_value(self._tau_state, clipped)
        discrete_state.set_value(self._wrench_state, sol.wrenches_local)
        discrete_state.set_value(self._status_state, status)
        discrete_state.set_value(self._error_state, x_err)
        discrete_state.set_value(self._latch_state, latch)
        self.last_solve_time_s = sol.solve_time_s
        self.last_step_time_s = time.perf_counter() - start
        if self.record_timing:
            self.solve_times.append(self.last_solve_time_s)
            self.step_times.append(self.last_step_time_s)


def controller_params(grasp_config, world_config, period: float = 0.001,
                      start_time: float = 0.0) -> ControllerParams:
    """ControllerParams from the scenario's `grasp` and `world` sections."""
    g = grasp_config
    mu = g.friction
    if mu is None:
        a, b = world_config.pad_friction, world_config.box_friction
        mu = 2 * a * b / (a + b)          # Drake's combination rule
    lim = grasp.PadLimits(mu=g.friction_margin * mu,
                          gamma=g.torsion_coefficient,
                          dx=g.cop_limits[0], dy=g.cop_limits[1],
                          f_min=g.min_normal_force, f_max=g.max_normal_force)
    mass = (world_config.box_mass if g.object_mass is None
            else g.object_mass)
    return ControllerParams(
        object_mass=mass,
        object_inertia=grasp.box_inertia(mass, world_config.box_size),
        pad_limits=[lim, lim], cone=g.cone,
        stiffness=np.array([g.rotational_stiffness] * 3
                           + [g.translational_stiffness] * 3),
        damping=np.array([g.rotational_damping] * 3
                         + [g.translational_damping] * 3),
        null_stiffness=g.null_stiffness, null_damping=g.null_damping,
        moment_weight=g.moment_weight,
        internal_translational_damping=g.internal_translational_damping,
        internal_rotational_damping=g.internal_rotational_damping,
        period=period,
        start_time=start_time)
