"""The virtual-object planner (Appendix A, eqs. 14-16) as a LeafSystem.

A thin wrapper over `drake_handover.planning.virtual_object_dynamics` (its docstring has our
reading of the circular eqs. 15/16) and `drake_handover.planning.object_filter`.
Each period (`planner.period_s`, from `planner.offset_s`) it

1. filters the mocap: a new valid sample of the grab points (the held mocap
   output changed) updates the `ObjectFilter` of the box centre x^e (both
   points valid: their midpoint; one valid: that point minus the grab axis
   times half the width), which otherwise only predicts; the grab axis
   (right -> left grab point) is low-passed per sample (0.8 / 0.2);
2. measures both pads (position and velocity) from `robot_state` by forward
   kinematics on its own context of the arms plant;
3. steps the virtual object x^v (eq. 14 with the coupling U_i of eq. 15)
   with gamma(x^e - x_IC) and the pads' errors: `planner.substeps` steps
   of period_s / substeps, each after a filter prediction, the pads moving
   on along their measured velocities (the hand-over: 2 steps of 1.25 ms
   every 2.5 ms, which still sees every 240 Hz sample; substeps keep
   eq. (14)'s step near 1 ms);
4. outputs each arm's desired pad state: position x_i^v (the grab point
   pushed out along the grab axis by half the width, the standoff and an
   opening that closes, smoothstep over `opening_distance`, as the virtual
   object meets the object), velocity xd^v (plus the opening's rate), and
   the desired outward pad normal (anti-parallel to the grab face's outward
   normal: the pad faces its grab point); each pad pushed out along the
   grab axis while the box comes in to its side of the virtual object
   (`planning.pad_clearance`, `planner.face_clearance`).

Before the first mocap sample the outputs hold the pads where they are.
All outputs come from the discrete state (no direct feedthrough).  The
optional input `enabled` gates the update: while it is connected and
< 0.5 a tick does nothing and the state (and so every output) holds (the
hand-over: once the phase supervisor has left the approach and the
closing, which never come back, nothing reads the planner).

Discrete state: one internal vector (read and written once a tick) of
filter_mean (9: rows p, v, a), filter_covariance (9), filter_since_sample
(1, s), filter_rejections (1), filter_initialised (1),
virtual_object_velocity (3), virtual_object_acceleration (3), last_sample
(6), grab_axis (3), started (1), virtual_object (3, world, m), gamma (1)
(the outputs of those two names read it); and one group per state
output: desired_pad_positions, desired_pad_velocities,
desired_pad_normals (6 each; the normals are written only when the grab
axis changes).  Before the filter has a sample only the internal vector
is written, and the FK is skipped.

Layer: systems.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from drake_handover.control.grasp_ik import solve_grasp
from drake_handover.planning.intercept import InterceptEstimator, InterceptParams
from drake_handover.control.packing import packed_slices
from drake_handover.planning.object_filter import ObjectFilter
from drake_handover.planning.pad_clearance import face_clearance
from drake_handover.planning.virtual_object_dynamics import VirtualObject, VirtualObjectParams

# The internal discrete state, one vector (one read and one write a tick):
# the places of its fields.
_SLICES, _INTERNAL_SIZE = packed_slices((
    ("filter_mean", 9), ("filter_covariance", 9),
    ("filter_since_sample", 1), ("filter_rejections", 1),
    ("filter_initialised", 1), ("virtual_object_velocity", 3),
    ("virtual_object_acceleration", 3), ("last_sample", 6),
    ("grab_axis", 3), ("started", 1), ("virtual_object", 3), ("gamma", 1),
    ("intercept", InterceptEstimator.STATE_SIZE)))
# The state-output groups: (name, size).
_OUTPUTS = (("desired_pad_positions", 6), ("desired_pad_velocities", 6),
            ("desired_pad_normals", 6))
_S_MEAN, _S_COV = _SLICES["filter_mean"], _SLICES["filter_covariance"]
_I_SINCE = _SLICES["filter_since_sample"].start
_I_REJ = _SLICES["filter_rejections"].start
_I_INIT = _SLICES["filter_initialised"].start
_S_VEL = _SLICES["virtual_object_velocity"]
_S_ACC = _SLICES["virtual_object_acceleration"]
_S_LAST, _S_AXIS = _SLICES["last_sample"], _SLICES["grab_axis"]
_I_STARTED = _SLICES["started"].start
_S_VO = _SLICES["virtual_object"]
_I_GAMMA = _SLICES["gamma"].start
_S_IC = _SLICES["intercept"]


def _smoothstep(s: float) -> float:
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)     # clip to [0, 1]
    return s * s * (3.0 - 2.0 * s)


class VirtualObjectPlanner(LeafSystem):
    """Desired pad motions of both arms from the mocap and the arms' state.

    Inputs:
      grab_points   (6)  mocap's measured [grab_left xyz, grab_right xyz]
      valid         (2)  1 where that grab point's latest sample is valid
      robot_state   (28) [q_l, q_r, v_l, v_r]
      enabled       (1)  optional: < 0.5 holds the state (module doc)
    Outputs (from state):
      desired_pad_positions      (6)  x_i^v (standoff and opening included)
      desired_pad_velocities     (6)  xd_i^v = xd^v
      desired_pad_normals        (6)  desired +z of each pad_contact
      gamma                      (1)  the coordination parameter
      virtual_object             (3)  x^v in the world
      object_estimate            (6)  filtered [x^e, xd^e] in the world
      box_pose                   (6)  [x^e, grab axis] while enabled and
                                      the box has been seen, else NaN

    Args:
      plant, pad_frames: the arms plant (state [q, v]) and its two pad
        frames (left, right), e.g. `world.make_arms_plant(s)`'s.
      params: VirtualObjectParams.  intercept: x_IC (3).
      half_width: half the distance between the grab faces (m).
      standoff: the pads' standoff (m).  noise_std: mocap sigma (m).
      opening, opening_distance: extra lateral clearance (m) while the
        virtual object is farther than opening_distance from the object.
      filter_kwargs: ObjectFilter keyword arguments.  period: (s); the
        filter and eq. (14) are stepped by it.  offset: the first update's
        time (s).
    """

    def __init__(self, plant, pad_frames, params: VirtualObjectParams,
                 intercept, half_width: float, standoff: float,
                 noise_std: float, opening: float = 0.0,
                 opening_distance: float = 0.15, filter_kwargs=None,
                 period: float = 0.001, offset: float = 0.0,
                 substeps: int = 1, intercept_params=None,
                 face_clearance: float = 0.0, box_radius: float = 0.0):
        super().__init__()
        self._plant = plant
        self._pads = list(pad_frames)
        self._pctx = plant.CreateDefaultContext()
        self._world = plant.world_frame()
        self._zero3 = np.zeros(3)
        self._nq = plant.num_positions()
        self._vo = VirtualObject(params, intercept)
        self._filter = ObjectFilter(noise_std, **(filter_kwargs or {}))
        self._half = float(half_width)
        self._standoff = float(standoff)
        self._opening = float(opening)
        self._opening_distance = float(opening_distance)
        self._clearance = float(face_clearance)
        self._radius = float(box_radius)
        self._dt = float(period)
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps = {substeps}; allowed: an integer "
                             ">= 1")
        self._substeps = int(substeps)
        self._h = self._dt / self._substeps
        # x_IC: fixed at `intercept` (the estimator's layout, never
        # stepped), or estimated (intercept_params); an unreachable box
        # sends the arms to the pads' midpoint at the default posture.
        home = plant.CreateDefaultContext()
        self._q_home = plant.GetPositions(home)
        # The reach check's IK guesses: the start posture, then the grasp
        # at the prior (the IK is local; module doc of control/grasp_ik).
        at_prior = solve_grasp(plant, self._pads[0], self._pads[1],
                               intercept, [0.0, 1.0, 0.0], self._half,
                               self._standoff, self._q_home)
        self._guesses = (self._q_home if at_prior is None
                         else np.vstack([self._q_home, at_prior]))
        self._estimator = None if intercept_params is None else \
            InterceptEstimator(intercept_params, np.mean(
                [f.CalcPoseInWorld(home).translation() for f in self._pads],
                axis=0))
        self._intercept0 = (self._estimator or InterceptEstimator(
            InterceptParams(tuple(intercept)), intercept)).initial_state()

        self._grab_in = self.DeclareVectorInputPort("grab_points", 6)
        self._valid_in = self.DeclareVectorInputPort("valid", 2)
        self._state_in = self.DeclareVectorInputPort(
            "robot_state", plant.num_multibody_states())
        self._enabled_in = self.DeclareVectorInputPort("enabled", 1)
        self._internal = self.DeclareDiscreteState(_INTERNAL_SIZE)
        self._groups = {name: self.DeclareDiscreteState(size)
                        for name, size in _OUTPUTS}
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, float(offset),
                                                self._update)
        for name, _ in _OUTPUTS:
            self.DeclareStateOutputPort(name, self._groups[name])
        internal = {self.discrete_state_ticket(self._internal)}
        self.DeclareVectorOutputPort(
            "gamma", 1, lambda c, o: o.SetAtIndex(0, c.get_discrete_state(
                self._internal).GetAtIndex(_I_GAMMA)),
            prerequisites_of_calc=internal)
        self.DeclareVectorOutputPort(
            "virtual_object", 3, lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._internal).get_value()[_S_VO]),
            prerequisites_of_calc=internal)
        self.DeclareVectorOutputPort(
            "object_estimate", 6, self._calc_object_estimate,
            prerequisites_of_calc={self.discrete_state_ticket(
                self._internal)})
        self.DeclareVectorOutputPort(
            "box_pose", 6, self._calc_box_pose,
            prerequisites_of_calc={self.discrete_state_ticket(
                self._internal), self._enabled_in.ticket()})
        self.DeclareVectorOutputPort(
            "intercept", 3, lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._internal).get_value()[_S_IC][:3]),
            prerequisites_of_calc=internal)
        self.DeclareVectorOutputPort(
            "out_of_reach", 1, lambda c, o: o.SetAtIndex(0, float(
                InterceptEstimator.out_of_reach(c.get_discrete_state(
                    self._internal).get_value()[_S_IC]))),
            prerequisites_of_calc=internal)

    # -- helpers -------------------------------------------------------
    def reachable(self, centre, axis) -> bool:
        """Whether both pads can reach their grab points (at the standoff)
        of a box centred at `centre` with grab axis `axis` (the IK)."""
        return solve_grasp(self._plant, self._pads[0], self._pads[1],
                           centre, axis, self._half, self._standoff,
                           self._guesses) is not None

    def _calc_object_estimate(self, context, output) -> None:
        x = context.get_discrete_state(self._internal).get_value()
        output.SetFromVector(x[0:6])          # filter rows p, v

    def _calc_box_pose(self, context, output) -> None:
        """[x^e, grab axis] while the planner runs and has seen the box;
        NaN otherwise (the IK's obstacle is then parked)."""
        x = context.get_discrete_state(self._internal).get_value()
        enabled = self._enabled_in
        if x[_I_INIT] < 0.5 or (enabled.HasValue(context)
                                and enabled.Eval(context)[0] < 0.5):
            output.SetFromVector(np.full(6, np.nan))
            return
        output.SetFromVector(np.concatenate([x[0:3], x[_S_AXIS]]))

    def pad_states(self, robot_state, with_normals: bool = True):
        """(positions (2, 3), velocities (2, 3), +z normals (2, 3); None
        unless with_normals)."""
        x = np.asarray(robot_state)
        plant, ctx, W = self._plant, self._pctx, self._world
        plant.SetPositionsAndVelocities(ctx, x)
        pos, vel = np.empty((2, 3)), np.empty((2, 3))
        z = np.empty((2, 3)) if with_normals else None
        v = x[self._nq:]
        for i, frame in enumerate(self._pads):
            X = frame.CalcPoseInWorld(ctx)
            J = plant.CalcJacobianTranslationalVelocity(
                ctx, JacobianWrtVariable.kV, frame, self._zero3, W, W)
            pos[i] = X.translation()
            vel[i] = J @ v
            if with_normals:
                z[i] = X.rotation().matrix()[:, 2]
        return pos, vel, z

    def _load(self, x):
        """The filter and the virtual object's velocity and acceleration
        from the internal state vector x (the position: the caller)."""
        f = self._filter
        f.s = x[_S_MEAN].reshape(3, 3)        # replaced, never written into
        f.P = x[_S_COV].reshape(3, 3)
        f.since_sample = x[_I_SINCE]
        f.rejections = int(x[_I_REJ])
        f.initialised = bool(x[_I_INIT] > 0.5)
        self._vo.vl = x[_S_VEL].tolist()
        self._vo.al = x[_S_ACC].tolist()

    def _pack(self, last, axis, started, position, gamma, ic) -> list:
        """The internal state vector of the filter and the virtual object
        (its position x^v in the world: `position`), as one list in
        `_SLICES`' order (one conversion, no slices)."""
        f, vo = self._filter, self._vo
        return [*f.s.flat, *f.P.flat, f.since_sample, float(f.rejections),
                1.0 if f.initialised else 0.0, *vo.vl, *vo.al, *last, *axis,
                started, *position, gamma, *ic]

    # -- events --------------------------------------------------------
    def _initialize(self, context, discrete_state):
        pads, _, z = self.pad_states(self._state_in.Eval(context))
        self._filter.reset()
        self._vo.reset(pads.mean(axis=0))
        groups = self._groups
        discrete_state.set_value(self._internal, self._pack(
            np.full(6, np.nan), np.array([0.0, 1.0, 0.0]), 0.0,
            self._vo.position, 0.0, self._intercept0))
        discrete_state.set_value(groups["desired_pad_positions"],
                                 pads.reshape(-1))
        discrete_state.set_value(groups["desired_pad_velocities"],
                                 np.zeros(6))
        discrete_state.set_value(groups["desired_pad_normals"],
                                 z.reshape(-1))

    def _update(self, context, discrete_state):
        enabled = self._enabled_in
        if enabled.HasValue(context) and enabled.Eval(context)[0] < 0.5:
            return                    # (the update starts from the state)
        x = context.get_discrete_state(self._internal).get_value()
        self._load(x)
        g = self._grab_in.Eval(context)
        valid = self._valid_in.Eval(context)
        f, vo = self._filter, self._vo
        axis = x[_S_AXIS]
        last = x[_S_LAST]
        new_axis = False
        h = self._h

        # 1. The mocap filter (a new sample: at the first substep).
        f.predict(h)
        valid_l, valid_r = valid[0] > 0.5, valid[1] > 0.5
        # (A NaN in the held sample: never equal, a new sample.)
        if (valid_l or valid_r) and not (g == last).all():
            last = g
            gl, gr = g[:3], g[3:]
            if valid_l and valid_r:
                meas_axis = gl - gr
                n = math.sqrt(float(meas_axis @ meas_axis))
                if n > 1e-6:
                    axis = 0.8 * axis + 0.2 * meas_axis / n
                    axis = axis / math.sqrt(float(axis @ axis))
                    new_axis = True
                centre = 0.5 * (gl + gr)
            elif valid_l:
                centre = gl - self._half * axis
            else:
                centre = gr + self._half * axis
            f.update(centre)

        if not f.initialised:
            # Only the sample bookkeeping has changed (the discrete update
            # starts from the current state; later substeps would only
            # predict an uninitialised filter, which does nothing).
            discrete_state.set_value(self._internal, self._pack(
                last, axis, 0.0, x[_S_VO], x[_I_GAMMA], x[_S_IC]))
            return
        pads, pad_vels, _ = self.pad_states(self._state_in.Eval(context),
                                            with_normals=False)
        starting = x[_I_STARTED] < 0.5
        if starting:
            vo.reset(pads.mean(axis=0))
        else:
            vo.xl = x[_S_VO].tolist()
        ic = x[_S_IC].tolist()
        estimator = self._estimator
        if estimator is not None and estimator.needs_check(
                ic, context.get_time()):
            ic = estimator.record_check(
                ic, f.s[0], self.reachable(f.s[0], axis))

        # 2.-3. The virtual object, eq. (14), `substeps` steps of h; within
        # the update the pads move on along their measured velocities.
        ax = axis.tolist()
        P, V = pads.tolist(), pad_vels.tolist()
        for j in range(self._substeps):
            if j:
                f.predict(h)
                (p, q), (w, u) = P, V     # (no comprehension frames)
                P = [[p[0] + h * w[0], p[1] + h * w[1], p[2] + h * w[2]],
                     [q[0] + h * u[0], q[1] + h * u[1], q[2] + h * u[2]]]
            (xe, xd, xa), xv, vv = f.s.tolist(), vo.xl, vo.vl
            if estimator is not None:
                # x_IC (intercept.py), from the filtered box.
                ic, icdd = estimator.step(ic, h, context.get_time() + j * h,
                                          xe, xd, math.sqrt(f.P[1, 1]))
                vo.set_intercept(ic[0:3], ic[3:6], icdd)
            # The opening and its rate, analytically: d extra / dt =
            # opening smoothstep'(s) d gap/dt / D, with d gap/dt from the
            # filtered object velocity and the virtual object's (a finite
            # difference would differentiate each mocap sample's step).
            d = (xe[0] - xv[0], xe[1] - xv[1], xe[2] - xv[2])
            gap = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            s_open = gap / self._opening_distance
            f_open = _smoothstep(s_open)
            extra = self._opening * f_open
            if 0.0 < s_open < 1.0:
                gap_rate = (d[0] * (xd[0] - vv[0]) + d[1] * (xd[1] - vv[1])
                            + d[2] * (xd[2] - vv[2])) / gap
                f_rate = 6.0 * s_open * (1.0 - s_open) * gap_rate \
                    / self._opening_distance
            else:
                f_rate = 0.0
            extra_rate = self._opening * f_rate
            # Each pad kept outside the incoming box's face (pad_clearance:
            # the pushes along its outward axis and their rates).
            push_l, push_r, rate_l, rate_r = face_clearance(
                d, (xd[0] - vv[0], xd[1] - vv[1], xd[2] - vv[2]), ax,
                f_open, f_rate, self._opening, self._clearance,
                self._radius, self._opening_distance)
            # grab_offsets(...) of the points +-axis, without
            # re-normalising.
            reach = self._half + extra + self._standoff
            reach_l, reach_r = reach + push_l, reach + push_r
            offsets = [[reach_l * ax[0], reach_l * ax[1], reach_l * ax[2]],
                       [-reach_r * ax[0], -reach_r * ax[1], -reach_r * ax[2]]]
            vo.step_floats(h, xe, xd, xa, offsets, P, V)

        # 4. The arms' references (eq. 16): the grab points x^v + o_i and
        # their velocity xd^v; the opening moves each along the grab axis,
        # so its rate is fed forward too (left: +axis, right: -axis).
        # (On Python floats, like the steps.)
        position, v = vo.xl, vo.vl
        rl, rr = extra_rate + rate_l, extra_rate + rate_r
        groups = self._groups
        discrete_state.set_value(self._internal, self._pack(
            last, axis, 1.0, position, vo.gamma, ic))
        (ol, orr), p = offsets, position
        discrete_state.set_value(groups["desired_pad_positions"], [
            p[0] + ol[0], p[1] + ol[1], p[2] + ol[2],
            p[0] + orr[0], p[1] + orr[1], p[2] + orr[2]])
        discrete_state.set_value(groups["desired_pad_velocities"], [
            v[0] + rl * ax[0], v[1] + rl * ax[1], v[2] + rl * ax[2],
            v[0] - rr * ax[0], v[1] - rr * ax[1], v[2] - rr * ax[2]])
        if new_axis or starting:              # (else: unchanged)
            discrete_state.set_value(groups["desired_pad_normals"], [
                -ax[0], -ax[1], -ax[2], ax[0], ax[1], ax[2]])


def make_planner(arms, scenario) -> VirtualObjectPlanner:
    """The planner from a scenario (`arms`: world.make_arms_plant(...))."""
    from drake_handover.planning.virtual_object_dynamics import GammaFunction
    cfg = scenario.planner
    params = VirtualObjectParams(
        a1=(cfg.object_stiffness,) * 3, a2=(cfg.object_damping,) * 3,
        a1r=(cfg.arm_stiffness,) * 3, a2r=(cfg.arm_damping,) * 3,
        coupling=cfg.coupling, max_accel=cfg.max_accel,
        gamma=GammaFunction(cfg.gamma, gain=cfg.gamma_gain,
                            value=cfg.gamma_value, power=cfg.gamma_power))
    intercept = cfg.intercept_xyz if cfg.intercept_xyz is not None else \
        scenario.operator.handover_xyz
    filter_kwargs = dict(jerk_std=cfg.filter_jerk_std,
                         accel_decay_s=cfg.filter_accel_decay_s,
                         velocity_decay_s=cfg.filter_velocity_decay_s,
                         gate=cfg.filter_gate, hold_s=cfg.filter_hold_s)
    intercept_params = InterceptParams(
        prior=tuple(intercept), bandwidth=cfg.intercept_bandwidth,
        rest_speed=cfg.rest_speed, rest_dwell_s=cfg.rest_dwell_s,
        out_of_reach_dwell_s=cfg.out_of_reach_dwell_s,
        recheck_distance=cfg.recheck_distance,
        travel_speed=cfg.intercept_travel_speed,
        travel_dwell_s=cfg.intercept_travel_dwell_s) \
        if cfg.intercept_estimated else None
    return VirtualObjectPlanner(
        arms.plant, arms.pads, params, intercept,
        half_width=0.5 * scenario.world.box_size[1], standoff=cfg.standoff,
        noise_std=scenario.mocap.noise_std, opening=cfg.opening,
        opening_distance=cfg.opening_distance, filter_kwargs=filter_kwargs,
        period=cfg.period_s, offset=cfg.offset_s, substeps=cfg.substeps,
        intercept_params=intercept_params,
        face_clearance=cfg.face_clearance,
        box_radius=math.hypot(0.5 * scenario.world.box_size[0],
                              0.5 * scenario.world.box_size[2]))
