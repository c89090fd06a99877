"""The contact-phase controller u1: projected inverse dynamics, eqs. (19)-(27).

A thin LeafSystem over `drake_handover.control.contact_law`.  Each control period (1 kHz)
it evaluates, on its OWN model of the two arms (an ArmModel on the
arms-only plant, never the simulated plant's; `arm_model` shares it, e.g.
with the PadWrenchObserver, so the terms are computed once per state), the
per-step law fused in `contact_law.contact_law` (run as one compiled call,
kernels/contact_law_kernel.py):
  * M(q), H(q, qd) = C(q, qd) qd - tau_g(q), the pads' Jacobians J_1, J_2
    and bias accelerations Jdot qd (pad_contact frames, world);
  * G, J_c (24), P (19)-(20), M_c (22) with the box as the arms' known
    load (augmented M and H: its mass, inertia and weight, see contact_law.py);
  * u1u, the object Cartesian impedance of eq. (26) toward the desired
    object trajectory, plus a null-space torque (added): the bias H_aug
    that h_c leaves out of the self-motion space, and a posture spring and
    damping toward the posture at activation;
  * u1c, the QP of eq. (27) on the model-predicted pad wrenches (solved in
    the 6 internal unknowns; Clarabel second-order cone by default), every
    `qp_period` (rounded up to whole periods; between solves the last u1c is
    held, and (25) projects it with each step's I - P; the predicted
    wrenches are the model's at that held u1c);
  * with `friction_floor` (an unknown friction): each pad's f_min of the
    QP is the squeeze that holds the object's weight (its mass: the
    measured one with `object_mass` connected) at that friction, capped at
    `floor_cap` f_max;
  * with `load_limits` (grip-load coupling, grip_load.py): the unmodelled
    pad wrenches d = F_obs - F_f of grip_load eq. (2), the observed ones
    (input `observed_pad_wrenches`, the momentum observer's) minus the
    model's at the applied u1c through the observer's filter (its eq.
    (1)), through the peak hold with ramp-down of its eq. (4), make a
    second load case of the QP (F + d_hat inside the cones at the load
    limits, its eq. (3));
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
    and counts QP failures and saturated steps;
  * `armed` input (only with armed_input=True; connect `contact_mode`
    too): while neither armed (> 0.5, or one of `armed_values` when
    given, e.g. the supervisor's closing and contact phases) nor in
    contact nor active, the
    update is skipped and the torque is zero (the idle QP of a long
    free-space approach costs most of a run's wall time); once armed it
    is the law above exactly.  A contact declared before the arming gets
    its first torque one period late.

Ports
  inputs
    robot_state             (28) [q_l, q_r, v_l, v_r]
    desired_object_state    (9)  [p_d, v_d, a_d] of the object's centre, world
    contact_mode            (1)  optional, see Activation
    armed                   (1)  only with armed_input=True, see Activation
    observed_pad_wrenches   (12) only with load_limits, optional: the pads'
                                 wrenches on the box, world [m; f] per pad
                                 (NaN or unconnected: none), e.g.
                                 PadWrenchObserver's
    object_mass             (1)  only with mass_input=True, optional: the
                                 object mass the law uses, kg (the
                                 measured one, CarriedLoadEstimator's;
                                 unconnected: params.object_mass); the
                                 object inertia scales with it
  outputs
    actuation               (14) [tau_l, tau_r], clipped at the effort limits
    predicted_wrenches      (12) per pad, the wrench the pad exerts on the
                                 object in the pad frame at pad_contact,
                                 [m_x, m_y, m_z, f_x, f_y, f_z] (f_z: squeeze)
    qp_status               (4)  [last solve ok (0/1), failures so far,
                                 saturated steps so far, active (0/1)]
    object_pose_error       (6)  [rotation vector; position] x - x_d
  discrete state (one group each): actuation (14), predicted_wrenches (12),
    qp_status (4, its places QP_STATUS), object_pose_error (6); and the
    memory, one group read and written once per tick: latched at
    activation R_LO, R_RO (9 each, row-major, pad -> object), q_ref (14);
    last_u1c (14, the last feasible QP torque, `last_u1c()`),
    last_qp_time (1, s); with load_limits load_filter (12, F_f of
    grip_load eq. (1)), load_envelope (12, d_hat of its eq. (4))

Layer: systems.  Imports numerics (contact_law.py, grasp_qp.py,
grip_load.py, packing.py, rotation.py, kernels/contact_law_kernel.py),
arm_model.py (its M, H, J, poses) and pydrake only.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import LeafSystem

from drake_handover.control.rotation import exp_rotation, rotation_log_floats
from drake_handover.control import grasp_qp
from drake_handover.control import grip_load
from drake_handover.control.contact_law import GRAVITY, split_torque
from drake_handover.control.contact_params import (  # noqa: F401 (its API)
    ControllerParams, assumed_object_mass, contact_friction,
    controller_params)
from drake_handover.control.packing import packed_indices, packed_slices
from drake_handover.kernels.contact_law_kernel import contact_law
from drake_handover.systems.impedance import plant_effort_limits
from drake_handover.systems.arm_model import ArmModel


#: `observed_pad_wrenches` unconnected: no observation (the model's case).
_NO_LOAD = np.full(12, np.nan)


def _finite(a: np.ndarray) -> bool:
    """All entries finite (a NaN or inf makes the sum non-finite)."""
    return math.isfinite(float(a.sum()))

#: The places in the `qp_status` state and output: the last solve ok
#: (0/1), the failures so far, the steps saturated so far, active (0/1).
QP_STATUS, QP_STATUS_SIZE = packed_indices(
    ("ok", "failures", "saturated_steps", "active"))


class ProjectedInverseDynamics(LeafSystem):
    """u1 of eq. (25) with the eq. (26) impedance and the eq. (27) QP.

    Args:
      plant: the arms-only MultibodyPlant (nq == nv == 14, finalized).
      pad_frames: (left, right) pad_contact frames of `plant`.
      params: ControllerParams.
      effort_limits: 14 clip limits; None takes the actuators' limits.
      armed_input: declare the input `armed` (see the module doc).
      armed_values: the `armed` values that arm it (None: any > 0.5).
      mass_input: declare the input `object_mass` (see Ports).
    """

    def __init__(self, plant: MultibodyPlant, pad_frames: tuple,
                 params: ControllerParams, effort_limits=None,
                 armed_input: bool = False, armed_values=None,
                 mass_input: bool = False):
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
        self._arm_model = ArmModel(plant, self._pads)
        self._K, self._D = (
            np.diag(g) if np.ndim(g) == 1 else np.asarray(g, dtype=float)
            for g in (np.asarray(params.stiffness, dtype=float),
                      np.asarray(params.damping, dtype=float)))
        d = np.array([params.internal_rotational_damping] * 3
                     + [params.internal_translational_damping] * 3)
        self._d_int = np.concatenate([d, d])
        self._qp = grasp_qp.GraspQP(n, params.pad_limits, params.cone,
                                 moment_weight=params.moment_weight,
                                 reduced=6, load_limits=params.load_limits)
        self._x_in = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._xd_in = self.DeclareVectorInputPort("desired_object_state", 9)
        # Optional: when connected, the controller runs every period and is
        # active (counts failures/saturation, holds its references) while
        # contact_mode > 0.5; start_time is then ignored.
        self._mode_in = self.DeclareVectorInputPort("contact_mode", 1)
        self._armed_in = (self.DeclareVectorInputPort("armed", 1)
                          if armed_input else None)
        self._load_in = (None if params.load_limits is None else
                         self.DeclareVectorInputPort("observed_pad_wrenches",
                                                     12))
        self._mass_in = (self.DeclareVectorInputPort("object_mass", 1)
                         if mass_input else None)
        self._armed_values = (None if armed_values is None else
                              tuple(float(a) for a in np.ravel(armed_values)))
        # Solve the QP when at least this long (s) after the last solve.
        self._qp_due = max(params.qp_period_s, params.period) - 1e-9
        # Discrete state groups.
        self._tau_state = self.DeclareDiscreteState(n)
        self._wrench_state = self.DeclareDiscreteState(12)
        self._status_state = self.DeclareDiscreteState(QP_STATUS_SIZE)
        self._error_state = self.DeclareDiscreteState(6)
        # The controller's memory, one group (read and written once per
        # tick): latched at activation R_LO, R_RO, q_ref; the last QP's u1c
        # and time; with load_limits F_f and d_hat (grip_load.py).
        sizes = [("R_LO", 9), ("R_RO", 9), ("q_ref", n), ("last_u1c", n),
                 ("last_qp_time", 1)]
        if self._load_in is not None:
            sizes += [("load_filter", 12), ("load_envelope", 12)]
        self._mem, size = packed_slices(sizes)
        # The slices read or written every tick, as attributes (no dict
        # lookups per tick).
        at = self._mem
        self._at_R_LO, self._at_R_RO, self._at_q_ref = (
            at["R_LO"], at["R_RO"], at["q_ref"])
        self._at_u1c = at["last_u1c"]
        self._at_qp_time = at["last_qp_time"].start
        if self._load_in is not None:
            self._at_filter, self._at_envelope = (at["load_filter"],
                                                  at["load_envelope"])
        memory = np.zeros(size)
        memory[self._mem["last_qp_time"]] = -1.0e9
        self._memory_state = self.DeclareDiscreteState(memory)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0,
                                                self._update)
        self.DeclareStateOutputPort("actuation", self._tau_state)
        self.DeclareStateOutputPort("predicted_wrenches", self._wrench_state)
        self.DeclareStateOutputPort("qp_status", self._status_state)
        self.DeclareStateOutputPort("object_pose_error", self._error_state)

    # -- the law, on plain vectors ---------------------------------------
    @property
    def arm_model(self) -> ArmModel:
        """The ArmModel this controller evaluates its arms on (share it with
        blocks that need the same terms at the same state, e.g. the
        PadWrenchObserver)."""
        return self._arm_model

    def _kinematics(self, x: np.ndarray):
        """M, H, blkdiag(J), the pads' Jdot v, rotations R_WC (2, 3 x 3)
        and positions (2 x 3) at state x (ArmModel's, memoised on x: the
        re-latch and the law of one tick share it, and so do the blocks
        sharing the model); callers must not modify the returned arrays."""
        t = self._arm_model.terms(x)
        return t.M, t.H, t.J_blk, t.Jdot_v, t.R_WC, t.p_pads

    def compute(self, x: np.ndarray, xd: np.ndarray, R_LO: np.ndarray,
                R_RO: np.ndarray, q_ref: np.ndarray, solve_qp: bool = True,
                load=None, mass: float | None = None):
        """One step of the law on plain vectors (R_LO, R_RO: 9, row-major;
        q_ref: n, latched at activation).  `solve_qp` False holds the QP's
        last u1c.  `load` (with load_limits): (F_observed, F_f, d_hat), 12
        each, F_f and d_hat updated in place (grip_load eqs. (1), (4)).
        `mass`: the object mass, kg (None: params.object_mass; the
        inertia scales with it).  Returns (tau unclipped, QpSolution, pose error (6))."""
        n, p = self._n, self._params
        q, v = x[:n], x[n:]
        terms = self._arm_model.terms(x)
        R_WC = terms.R_WC
        # The object's centre p_o, the pads' midpoint, and r = (p_1 - p_2)
        # / 2, on floats.
        (x1, y1, z1), (x2, y2, z2) = terms.p_pads.tolist()
        ox, oy, oz = 0.5 * (x1 + x2), 0.5 * (y1 + y2), 0.5 * (z1 + z2)
        r = (x1 - ox, y1 - oy, z1 - oz)
        # The object orientation: the mean of the two pads' (each times its
        # offset latched at activation), consistent with J's mean rotation.
        R_a = R_WC[0].dot(R_LO.reshape(3, 3))
        R_b = R_WC[1].dot(R_RO.reshape(3, 3))
        wx, wy, wz = rotation_log_floats(R_a.T.dot(R_b))
        R_WO = R_a.dot(exp_rotation((0.5 * wx, 0.5 * wy, 0.5 * wz)))
        x_d, y_d, z_d = xd[:3].tolist()
        x_err = np.array(rotation_log_floats(R_WO)
                         + (ox - x_d, oy - y_d, oz - z_d))
        # The null-space torque carries the gravity/bias H_aug too: h_c of
        # eq. (26) compensates only the task part of P H (J^T h_c = H -
        # N^T H), and without N^T H the two elbows would sag:
        # tau_0 = H_aug - (k (q - q_ref) + d v).
        posture = p.null_stiffness * (q - q_ref) + p.null_damping * v
        inertia = R_WO.dot(p.object_inertia).dot(R_WO.T)
        if mass is None or mass == p.object_mass:
            mass = p.object_mass
        else:
            inertia *= mass / p.object_mass
        law = contact_law(
            terms.M, terms.H, terms.J_blk, terms.Jdot_v, r, inertia,
            mass, v, posture, xd[3:6], xd[6:9], x_err, self._K,
            self._D, self._d_int)
        model = law.model
        finite_obs = False
        if load is not None:
            F_obs, F_f, d_hat = load
            finite_obs = _finite(F_obs)
            if not finite_obs:
                F_f[:] = 0.0
            d_hat[:] = grip_load.envelope_step(
                d_hat, grip_load.unmodelled_wrenches(F_obs, F_f), p.period,
                p.load_ramp_down_s)
        if solve_qp:
            if p.friction_floor is not None:
                self._qp.set_min_normal_force(
                    min(-mass * GRAVITY[2] / (2.0 * p.friction_floor),
                        p.floor_cap * p.pad_limits[0].f_max))
            sol = self._qp.solve(law.P, model, R_WC, law.basis,
                                 load_offset=None if load is None else d_hat)
            F_pred = model(sol.u1c) if finite_obs else None
        else:
            # Between solves: the held u1c and the model's wrenches at it
            # (the prediction filter's input too).
            F_pred = model(self._qp.last_u1c)
            sol = self._qp.hold_at(F_pred, R_WC)
        if finite_obs:
            F_f[:] = grip_load.prediction_filter_step(
                F_f, F_pred, p.load_observer_gain, p.period)
        # The damping of the pads' relative motion (law.tau_damp), added
        # after the QP.
        tau = split_torque(law.P, law.u1u, sol.u1c) + law.tau_damp
        return tau, sol, x_err

    # -- events -----------------------------------------------------------
    def _activate(self, x: np.ndarray):
        """(R_LO, R_RO, q_ref) such that the object frame is world-aligned
        now and the posture reference is the current one."""
        R_WC = self._kinematics(x)[4]
        return (R_WC[0].T.reshape(-1), R_WC[1].T.reshape(-1),
                np.array(x[:self._n]))

    def _value(self, context, index) -> np.ndarray:
        return context.get_discrete_state(index).CopyToVector()

    def _idle(self, context) -> bool:
        """With the `armed` input: neither armed nor in contact nor active."""
        if self._armed_in is None:
            return False
        # Plain floats: this runs every period of a long approach.
        value = float(self._armed_in.Eval(context)[0])
        armed = (value > 0.5 if self._armed_values is None
                 else value in self._armed_values)
        if armed or float(self._mode_in.Eval(context)[0]) > 0.5:
            return False
        return not context.get_discrete_state(
            self._status_state).GetAtIndex(QP_STATUS["active"]) > 0.5

    def _update(self, context, discrete_state) -> None:
        if self._idle(context):
            if context.get_discrete_state(
                    self._tau_state).get_value().any():
                discrete_state.set_value(self._tau_state, np.zeros(self._n))
            return
        if self._mode_in.HasValue(context):
            active = float(self._mode_in.Eval(context)[0]) > 0.5
        elif context.get_time() < self._params.start_time - 1e-12:
            return
        else:
            active = True
        x = self._x_in.Eval(context)
        xd = self._xd_in.Eval(context)
        # `discrete_state` starts as a copy of the current state: only the
        # groups that change are written.  The context's values are read
        # as views (compute and the QP copy what they keep).
        state = context.get_discrete_state
        status = state(self._status_state).get_value().tolist()
        ok, failures, saturated, was_active = (
            status[QP_STATUS["ok"]], status[QP_STATUS["failures"]],
            status[QP_STATUS["saturated_steps"]], status[QP_STATUS["active"]])
        # The memory group, as a view (compute and the QP copy what they
        # keep).
        mem = state(self._memory_state).get_value()
        relatch = not active or was_active < 0.5
        if relatch:
            # (Re)latch the references at the current pose: on the first
            # active tick, and on every tick while `contact_mode` says free
            # (so the law is ready on the tick contact is declared).
            R_LO, R_RO, q_ref = self._activate(x)
        else:
            R_LO, R_RO, q_ref = (mem[self._at_R_LO], mem[self._at_R_RO],
                                 mem[self._at_q_ref])
        qp = self._qp
        qp.reset(mem[self._at_u1c])
        qp.failures = int(failures)
        t = context.get_time()
        # A new solve when due, and on the first active tick.
        solve_qp = (t - float(mem[self._at_qp_time]) >= self._qp_due
                    or (active and was_active < 0.5))
        # The next memory, a copy: compute updates its load filter and
        # envelope in place.
        new_mem = mem.copy()
        load = None
        if self._load_in is not None:
            F_obs = (self._load_in.Eval(context)
                     if self._load_in.HasValue(context) else _NO_LOAD)
            load = (F_obs, new_mem[self._at_filter],
                    new_mem[self._at_envelope])
        mass = (float(self._mass_in.Eval(context)[0])
                if self._mass_in is not None
                and self._mass_in.HasValue(context) else None)
        tau, sol, x_err = self.compute(x, xd, R_LO, R_RO, q_ref, solve_qp,
                                       load, mass)
        u = tau if self._B_is_identity else self._B_T @ tau
        if not _finite(u):
            u = self._value(context, self._tau_state)
        clipped = np.minimum(np.maximum(u, self._neg_limits), self._limits)
        if solve_qp:
            ok = 1.0 if sol.success else 0.0
            new_mem[self._at_qp_time] = t
            new_mem[self._at_u1c] = sol.u1c
        if active:
            failures = float(qp.failures)
            if (clipped != u).any():                  # |u| > limits
                saturated += 1.0
        new_status = [0.0] * QP_STATUS_SIZE
        new_status[QP_STATUS["ok"]] = ok
        new_status[QP_STATUS["failures"]] = failures
        new_status[QP_STATUS["saturated_steps"]] = saturated
        new_status[QP_STATUS["active"]] = 1.0 if active else 0.0
        if new_status != status:                      # mostly unchanged
            discrete_state.set_value(self._status_state, new_status)
        discrete_state.set_value(self._tau_state, clipped)
        discrete_state.set_value(self._wrench_state, sol.wrenches_local)
        discrete_state.set_value(self._error_state, x_err)
        if relatch:
            new_mem[self._at_R_LO] = R_LO
            new_mem[self._at_R_RO] = R_RO
            new_mem[self._at_q_ref] = q_ref
        discrete_state.set_value(self._memory_state, new_mem)

    def last_u1c(self, context) -> np.ndarray:
        """The last feasible QP torque u1c in `context` (a copy)."""
        return context.get_discrete_state(self._memory_state).get_value()[
            self._mem["last_u1c"]].copy()
