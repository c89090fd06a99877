"""The virtual-object planner (Appendix A, eqs. 14-16) as a LeafSystem.

A thin wrapper over `drake_handover.virtual_object` (read its docstring for
our reading of the circular eqs. 15/16).  Each period (1 ms) it

1. filters the mocap: a new valid sample of the grab points updates a
   constant-acceleration Kalman filter of the box centre x^e (both points
   valid: their midpoint; one valid: that point minus its last known
   offset), which otherwise only predicts, so a dropout never makes the
   reference jump; the grab axis (right -> left grab point) is low-passed
   per sample.  A sample is "new" when the held mocap output changes;
2. measures both pads (position and velocity) from `robot_state` by forward
   kinematics on its own context of the arms plant;
3. steps the virtual object x^v (eq. 14 with the coupling U_i of eq. 15)
   with gamma(x^e - x_IC) and the pads' errors;
4. outputs each arm's desired pad state: position x_i^v (the grab point
   pushed out along the face normal by the standoff, plus an opening that
   closes as the virtual object meets the object), velocity xd^v, the
   reference acceleration of eq. (16), and the desired outward pad normal
   (anti-parallel to the grab face's outward normal: the pad faces its
   grab point).

Before the first mocap sample the outputs hold the pads where they are.
All outputs come from the discrete state (no direct feedthrough).

Layer: systems.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from drake_handover.virtual_object import (
    ObjectFilter, VirtualObject, VirtualObjectParams)

# State layout.
_F_S, _F_P, _F_MISC = 0, 9, 18          # filter state, covariance, misc (3)
_VO = 21                                # x, v, a (9)
_LAST = 30                              # last sample (6)
_AXIS = 36                              # grab axis (3)
_STARTED = 39                           # 1 once the virtual object runs
_OUT = 40                               # p (6), v (6), a (6), n (6), gamma
_EXTRA = _OUT + 25                      # the current opening (m)
_SIZE = _EXTRA + 1


def _smoothstep(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


class VirtualObjectPlanner(LeafSystem):
    """Desired pad motions of both arms from the mocap and the arms' state.

    Inputs:
      grab_points   (6)  mocap's measured [grab_left xyz, grab_right xyz]
      valid         (2)  1 where that grab point's latest sample is valid
      robot_state   (28) [q_l, q_r, v_l, v_r]
    Outputs (from state):
      desired_pad_positions      (6)  x_i^v (standoff and opening included)
      desired_pad_velocities     (6)  xd_i^v = xd^v
      desired_pad_accelerations  (6)  xdd_i^d of eq. (16)
      desired_pad_normals        (6)  desired +z of each pad_contact
      gamma                      (1)  the coordination parameter
      virtual_object             (3)  x^v in the world
      object_estimate            (6)  filtered [x^e, xd^e] in the world

    Args:
      plant, pad_frames: the arms plant (state [q, v]) and its two pad
        frames (left, right), e.g. `world.make_arms_plant(s)`'s.
      params: VirtualObjectParams.  intercept: x_IC (3).
      half_width: half the distance between the grab faces (m).
      standoff: the pads' standoff (m).  noise_std: mocap sigma (m).
      opening, opening_distance: extra lateral clearance (m) while the
        virtual object is farther than opening_distance from the object.
      filter_kwargs: ObjectFilter keyword arguments.  period: (s).
    """

    def __init__(self, plant, pad_frames, params: VirtualObjectParams,
                 intercept, half_width: float, standoff: float,
                 noise_std: float, opening: float = 0.0,
                 opening_distance: float = 0.15, filter_kwargs=None,
                 period: float = 0.001):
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
        self._dt = float(period)

        self._grab_in = self.DeclareVectorInputPort("grab_points", 6)
        self._valid_in = self.DeclareVectorInputPort("valid", 2)
        self._state_in = self.DeclareVectorInputPort(
            "robot_state", plant.num_multibody_states())
        x0 = np.zeros(_SIZE)
        x0[_AXIS:_AXIS + 3] = [0.0, 1.0, 0.0]
        self._state = self.DeclareDiscreteState(x0)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)
        dep = {self.discrete_state_ticket(self._state)}

        def out(name, start, size):
            self.DeclareVectorOutputPort(
                name, size,
                lambda c, o: o.SetFromVector(self._x(c)[start:start + size]),
                prerequisites_of_calc=dep)

        out("desired_pad_positions", _OUT, 6)
        out("desired_pad_velocities", _OUT + 6, 6)
        out("desired_pad_accelerations", _OUT + 12, 6)
        out("desired_pad_normals", _OUT + 18, 6)
        out("gamma", _OUT + 24, 1)
        out("virtual_object", _VO, 3)
        self.DeclareVectorOutputPort(
            "object_estimate", 6, self._calc_object_estimate,
            prerequisites_of_calc=dep)

    # -- helpers -------------------------------------------------------
    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).value()

    def _calc_object_estimate(self, context, output) -> None:
        s = self._x(context)[_F_S:_F_S + 9].reshape(3, 3)
        output.SetFromVector(np.concatenate([s[0], s[1]]))

    def pad_states(self, robot_state):
        """(positions (2, 3), velocities (2, 3), +z normals (2, 3))."""
        x = np.asarray(robot_state)
        self._plant.SetPositionsAndVelocities(self._pctx, x)
        pos, vel, z = [], [], []
        W = self._world
        v = x[self._nq:]
        for frame in self._pads:
            X = frame.CalcPoseInWorld(self._pctx)
            J = self._plant.CalcJacobianTranslationalVelocity(
                self._pctx, JacobianWrtVariable.kV, frame, self._zero3, W, W)
            pos.append(X.translation())
            vel.append(J @ v)
            z.append(X.rotation().matrix()[:, 2])
        return np.array(pos), np.array(vel), np.array(z)

    def _load(self, x):
        f = self._filter
        f.s = x[_F_S:_F_S + 9].reshape(3, 3).copy()
        f.P = x[_F_P:_F_P + 9].reshape(3, 3).copy()
        f.since_sample, rej, init = x[_F_MISC:_F_MISC + 3]
        f.rejections = int(rej)
        f.initialised = bool(init > 0.5)
        self._vo.x = x[_VO:_VO + 3] - self._vo.intercept
        self._vo.v = x[_VO + 3:_VO + 6].copy()
        self._vo.a = x[_VO + 6:_VO + 9].copy()

    def _store(self, x):
        f = self._filter
        x[_F_S:_F_S + 9] = f.s.reshape(-1)
        x[_F_P:_F_P + 9] = f.P.reshape(-1)
        x[_F_MISC:_F_MISC + 3] = [f.since_sample, f.rejections,
                                  1.0 if f.initialised else 0.0]
        x[_VO:_VO + 3] = self._vo.position
        x[_VO + 3:_VO + 6] = self._vo.v
        x[_VO + 6:_VO + 9] = self._vo.a

    # -- events --------------------------------------------------------
    def _initialize(self, context, discrete_state):
        pads, _, z = self.pad_states(self._state_in.Eval(context))
        x = np.zeros(_SIZE)
        x[_AXIS:_AXIS + 3] = [0.0, 1.0, 0.0]
        x[_LAST:_LAST + 6] = np.nan
        self._filter.reset()
        self._vo.reset(pads.mean(axis=0))
        self._store(x)
        x[_OUT:_OUT + 6] = pads.reshape(-1)
        x[_OUT + 18:_OUT + 24] = z.reshape(-1)
        discrete_state.get_mutable_vector(self._state).SetFromVector(x)

    def _update(self, context, discrete_state):
        x = np.array(self._x(context))
        self._load(x)
        g = np.asarray(self._grab_in.Eval(context), float)
        valid = np.asarray(self._valid_in.Eval(context)) > 0.5
        pads, pad_vels, z = self.pad_states(self._state_in.Eval(context))
        f, vo = self._filter, self._vo
        axis = x[_AXIS:_AXIS + 3]

        # 1. The mocap filter.
        f.predict(self._dt)
        new = np.any(valid) and not np.array_equal(g, x[_LAST:_LAST + 6])
        if new:
            x[_LAST:_LAST + 6] = g
            gl, gr = g[:3], g[3:]
            if valid[0] and valid[1]:
                meas_axis = gl - gr
                n = np.linalg.norm(meas_axis)
                if n > 1e-6:
                    axis = 0.8 * axis + 0.2 * meas_axis / n
                    axis = axis / np.linalg.norm(axis)
                centre = 0.5 * (gl + gr)
            elif valid[0]:
                centre = gl - self._half * axis
            else:
                centre = gr + self._half * axis
            f.update(centre)
        x[_AXIS:_AXIS + 3] = axis

        if not f.initialised:
            discrete_state.get_mutable_vector(self._state).SetFromVector(x)
            return
        if x[_STARTED] < 0.5:
            x[_STARTED] = 1.0
            vo.reset(pads.mean(axis=0))

        # 2.-3. The virtual object.
        # The opening and its rate, analytically: d extra / dt =
        # opening smoothstep'(s) d gap/dt / D, with d gap/dt from the
        # filtered object velocity and the virtual object's.  (A finite
        # difference of the opening at 1 kHz differentiates each 240 Hz
        # mocap sample's step: spikes of ~1.5 m/s in the pads' feed-forward
        # velocity, which the IK turned into torque saturation.)
        d = f.s[0] - vo.position
        gap = math.sqrt(float(d @ d))
        s_open = gap / self._opening_distance
        extra = self._opening * _smoothstep(s_open)
        if 0.0 < s_open < 1.0:
            gap_rate = float(d @ (f.s[1] - vo.v)) / gap
            extra_rate = self._opening * 6.0 * s_open * (1.0 - s_open) * \
                gap_rate / self._opening_distance
        else:
            extra_rate = 0.0
        x[_STARTED] = 2.0
        x[_EXTRA] = extra
        # grab_offsets(...) of the points +-axis, without re-normalising.
        reach = self._half + extra + self._standoff
        offsets = np.array([reach * axis, -reach * axis])
        vo.step(self._dt, f.position, f.velocity, f.acceleration, offsets,
                pads, pad_vels)

        # 4. The arms' references (eq. 16).
        out = np.zeros(25)
        for i in range(2):
            p, v, a = vo.arm_reference(offsets[i], pads[i], pad_vels[i])
            # The opening moves the grab point along the grab axis: feed
            # its rate forward too (left: +axis, right: -axis).
            v = v + (1.0 if i == 0 else -1.0) * extra_rate * axis
            out[3 * i:3 * i + 3] = p
            out[6 + 3 * i:9 + 3 * i] = v
            out[12 + 3 * i:15 + 3 * i] = a
        out[18:21] = -axis
        out[21:24] = axis
        out[24] = vo.gamma
        self._store(x)
        x[_OUT:_OUT + 25] = out
        discrete_state.get_mutable_vector(self._state).SetFromVector(x)


def make_planner(arms, scenario) -> VirtualObjectPlanner:
    """The planner from a scenario (`arms`: world.make_arms_plant(...))."""
    from drake_handover.virtual_object import GammaFunction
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
                         gate=cfg.filter_gate)
    return VirtualObjectPlanner(
        arms.plant, arms.pads, params, intercept,
        half_width=0.5 * scenario.world.box_size[1], standoff=cfg.standoff,
        noise_std=scenario.mocap.noise_std, opening=cfg.opening,
        opening_distance=cfg.opening_distance, filter_kwargs=filter_kwargs,
        period=cfg.period_s)
