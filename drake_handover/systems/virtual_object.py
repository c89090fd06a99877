"""The virtual-object planner (Appendix A, eqs. 14-16) as a LeafSystem.

A thin wrapper over `drake_handover.virtual_object` (its docstring has our
reading of the circular eqs. 15/16) and `drake_handover.object_filter`.
Each period (`planner.period_s`, from `planner.offset_s`) it

1. filters the mocap: a new valid sample of the grab points (the held mocap
   output changed) updates the `ObjectFilter` of the box centre x^e (both
   points valid: their midpoint; one valid: that point minus the grab axis
   times half the width), which otherwise only predicts; the grab axis
   (right -> left grab point) is low-passed per sample (0.8 / 0.2);
2. measures both pads (position and velocity) from `robot_state` by forward
   kinematics on its own context of the arms plant;
3. steps the virtual object x^v (eq. 14 with the coupling U_i of eq. 15)
   with gamma(x^e - x_IC) and the pads' errors;
4. outputs each arm's desired pad state: position x_i^v (the grab point
   pushed out along the grab axis by half the width, the standoff and an
   opening that closes, smoothstep over `opening_distance`, as the virtual
   object meets the object), velocity xd^v (plus the opening's rate), and
   the desired outward pad normal (anti-parallel to the grab face's outward
   normal: the pad faces its grab point).

Before the first mocap sample the outputs hold the pads where they are.
All outputs come from the discrete state (no direct feedthrough).

Discrete state (one group each): filter_mean (9: rows p, v, a),
filter_covariance (9), filter_since_sample (1, s), filter_rejections (1),
filter_initialised (1), virtual_object (3, world, m),
virtual_object_velocity (3), virtual_object_acceleration (3), last_sample
(6), grab_axis (3), started (1), and the outputs desired_pad_positions,
desired_pad_velocities, desired_pad_normals (6 each), gamma (1).

Layer: systems.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem

from drake_handover.object_filter import ObjectFilter
from drake_handover.virtual_object import VirtualObject, VirtualObjectParams

# Named discrete-state groups: (name, size).
_GROUPS = (("filter_mean", 9), ("filter_covariance", 9),
           ("filter_since_sample", 1), ("filter_rejections", 1),
           ("filter_initialised", 1), ("virtual_object", 3),
           ("virtual_object_velocity", 3),
           ("virtual_object_acceleration", 3), ("last_sample", 6),
           ("grab_axis", 3), ("started", 1), ("desired_pad_positions", 6),
           ("desired_pad_velocities", 6), ("desired_pad_normals", 6),
           ("gamma", 1))
_OUTPUTS = ("desired_pad_positions", "desired_pad_velocities",
            "desired_pad_normals", "gamma", "virtual_object")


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
      filter_kwargs: ObjectFilter keyword arguments.  period: (s); the
        filter and eq. (14) are stepped by it.  offset: the first update's
        time (s).
    """

    def __init__(self, plant, pad_frames, params: VirtualObjectParams,
                 intercept, half_width: float, standoff: float,
                 noise_std: float, opening: float = 0.0,
                 opening_distance: float = 0.15, filter_kwargs=None,
                 period: float = 0.001, offset: float = 0.0):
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
        self._groups = {name: self.DeclareDiscreteState(size)
                        for name, size in _GROUPS}
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, float(offset),
                                                self._update)
        for name in _OUTPUTS:
            self.DeclareStateOutputPort(name, self._groups[name])
        self.DeclareVectorOutputPort(
            "object_estimate", 6, self._calc_object_estimate,
            prerequisites_of_calc={self.discrete_state_ticket(
                self._groups["filter_mean"])})

    # -- helpers -------------------------------------------------------
    def _get(self, context, name) -> np.ndarray:
        return context.get_discrete_state(self._groups[name]).value()

    def _calc_object_estimate(self, context, output) -> None:
        s = self._get(context, "filter_mean").reshape(3, 3)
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

    def _load(self, context):
        """The filter and the virtual object from the state."""
        get = lambda name: self._get(context, name)  # noqa: E731
        f = self._filter
        f.s = get("filter_mean").reshape(3, 3).copy()
        f.P = get("filter_covariance").reshape(3, 3).copy()
        f.since_sample = get("filter_since_sample")[0]
        f.rejections = int(get("filter_rejections")[0])
        f.initialised = bool(get("filter_initialised")[0] > 0.5)
        self._vo.x = get("virtual_object") - self._vo.intercept
        self._vo.v = get("virtual_object_velocity").copy()
        self._vo.a = get("virtual_object_acceleration").copy()

    def _store(self, discrete_state, **values):
        """The filter, the virtual object and the given groups."""
        f, vo = self._filter, self._vo
        values.update(
            filter_mean=f.s.reshape(-1), filter_covariance=f.P.reshape(-1),
            filter_since_sample=[f.since_sample],
            filter_rejections=[f.rejections],
            filter_initialised=[1.0 if f.initialised else 0.0],
            virtual_object=vo.position, virtual_object_velocity=vo.v,
            virtual_object_acceleration=vo.a)
        for name, value in values.items():
            discrete_state.set_value(self._groups[name], value)

    # -- events --------------------------------------------------------
    def _initialize(self, context, discrete_state):
        pads, _, z = self.pad_states(self._state_in.Eval(context))
        self._filter.reset()
        self._vo.reset(pads.mean(axis=0))
        zeros = {name: np.zeros(size) for name, size in _GROUPS}
        zeros.update(grab_axis=[0.0, 1.0, 0.0],
                     last_sample=np.full(6, np.nan),
                     desired_pad_positions=pads.reshape(-1),
                     desired_pad_normals=z.reshape(-1))
        self._store(discrete_state, **zeros)

    def _update(self, context, discrete_state):
        self._load(context)
        g = np.asarray(self._grab_in.Eval(context), float)
        valid = np.asarray(self._valid_in.Eval(context)) > 0.5
        pads, pad_vels, z = self.pad_states(self._state_in.Eval(context))
        f, vo = self._filter, self._vo
        axis = np.array(self._get(context, "grab_axis"))
        last = self._get(context, "last_sample")

        # 1. The mocap filter.
        f.predict(self._dt)
        new = np.any(valid) and not np.array_equal(g, last)
        if new:
            last = g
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

        if not f.initialised:
            # Nothing else has changed (the discrete update starts from the
            # current state).
            discrete_state.set_value(self._groups["grab_axis"], axis)
            discrete_state.set_value(self._groups["last_sample"], last)
            return
        if self._get(context, "started")[0] < 0.5:
            vo.reset(pads.mean(axis=0))

        # 2.-3. The virtual object.
        # The opening and its rate, analytically: d extra / dt =
        # opening smoothstep'(s) d gap/dt / D, with d gap/dt from the
        # filtered object velocity and the virtual object's (a finite
        # difference would differentiate each mocap sample's step).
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
        # grab_offsets(...) of the points +-axis, without re-normalising.
        reach = self._half + extra + self._standoff
        offsets = np.array([reach * axis, -reach * axis])
        vo.step(self._dt, f.position, f.velocity, f.acceleration, offsets,
                pads, pad_vels)

        # 4. The arms' references (eq. 16).
        positions, velocities = np.zeros(6), np.zeros(6)
        for i in range(2):
            p, v, _ = vo.arm_reference(offsets[i], pads[i], pad_vels[i])
            # The opening moves the grab point along the grab axis: feed
            # its rate forward too (left: +axis, right: -axis).
            v = v + (1.0 if i == 0 else -1.0) * extra_rate * axis
            positions[3 * i:3 * i + 3] = p
            velocities[3 * i:3 * i + 3] = v
        self._store(discrete_state, grab_axis=axis, last_sample=last,
                    started=[1.0], desired_pad_positions=positions,
                    desired_pad_velocities=velocities,
                    desired_pad_normals=np.concatenate([-axis, axis]),
                    gamma=[vo.gamma])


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
                         gate=cfg.filter_gate, hold_s=cfg.filter_hold_s)
    return VirtualObjectPlanner(
        arms.plant, arms.pads, params, intercept,
        half_width=0.5 * scenario.world.box_size[1], standoff=cfg.standoff,
        noise_std=scenario.mocap.noise_std, opening=cfg.opening,
        opening_distance=cfg.opening_distance, filter_kwargs=filter_kwargs,
        period=cfg.period_s, offset=cfg.offset_s)
