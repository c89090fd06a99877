"""The simulated person who carries the box in and hands it over.

The paper (Section IV) has a person bring the box to the two arms and let go
once the robots hold it; it does not model the person.  Our model:

* **Carrying.**  The hand holds the box with a stiff spring-damper toward the
  hand's pose (position and orientation) plus the box's weight, applied as an
  `ExternallyAppliedSpatialForce` at the box's centre of mass:
  f = m (-g) + sat(k (p_h - p_b) + d (v_h - v_b)),
  tau = k_r theta_err + d_r (w_h - w_b),
  where sat() clips the spring-damper force to `max_force` (a person's grip
  is finite).
* **The hand's path** (`drake_handover.planning.hand_path`): minimum-jerk approach from
  wherever the box is at initialization into the hand-over region, with
  seeded end point, speed and hesitations and a slow sway.
* **Letting go.**  The person lets go when they *feel* the robots carry the
  box: the vertical component of their own force (`holding_force`) stays
  below `release_fraction` times the box's weight for `release_hold_s`.  The
  robots' mode is never an input.  Afterwards the hand withdraws and applies
  no force.
* **Pushes** (Fig. 4 d-f): constant forces on the box at given times after
  the release; a `direction: random` push takes its horizontal azimuth
  from one more U(0, 1) draw of `path_draws` (same seed, same direction).

Seeded variation: the path's U(0, 1) draws come from the random input port
`path_draws` and are latched at initialization, together with the box's
start pose, so `SetRandomContext(context, RandomGenerator(seed))` on the
diagram fixes the path (use `add_operator`).
"""

import math

import numpy as np

from pydrake.common import RandomDistribution
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import (EventStatus, LeafSystem,
                                       ValueProducer)
from pydrake.systems.primitives import RandomSource

from drake_handover.control.free_body import rotation_of_quaternion
from drake_handover.planning.hand_path import HandPath, num_draws, withdrawal
from drake_handover.control.rotation import rotation_log_floats
from drake_handover.scenario import OperatorConfig

# The state vector: the release [released, t_release, below_since,
# p_release(3), yaw_release], then what is latched at initialization
# [draws (num_draws), p0 (3), R0 row-major (9)].
_RELEASED, _T_RELEASE, _BELOW_SINCE, _P_RELEASE, _YAW_RELEASE = 0, 1, 2, 3, 6
_LATCHED = 7
# The release check's usual answer, made once.
_DID_NOTHING = EventStatus.DidNothing()


class _Latched:
    """What the latched draws and start pose fix: the hand path, the start
    rotation R0 (3 x 3; None: exactly the identity) and each push's azimuth
    (radians; None: a fixed force)."""

    __slots__ = ("path", "R0", "azimuths")

    def __init__(self, path, R0, azimuths):
        self.path, self.R0, self.azimuths = path, R0, azimuths


class Operator(LeafSystem):
    """The person: carries the box, lets go when the robots take its weight.

    Input ports:
      state                   plant.get_state_output_port() (the box's free
                              pose and spatial velocity: its floating
                              positions [quaternion wxyz, p_WB] and
                              velocities [w_WB, v_WB])
      path_draws              (num_draws) U(0, 1) random port; latched at
                              initialization (`add_operator` wires a RandomSource)
    Output ports:
      applied_force           list[ExternallyAppliedSpatialForce] (one entry:
                              the hand's wrench plus any push, at the box's
                              centre of mass) for
                              plant.get_applied_spatial_force_input_port()
      hand_pose               RigidTransform, the hand's target pose
      hand_position           (3) its translation
      holding_force           (1) the vertical component of the person's force
                              on the box, N (0 after letting go)
      released                (1) 0 while holding, 1 once let go
    """

    def __init__(self, config: OperatorConfig, plant, box_body,
                 check_period: float | None = None):
        super().__init__()
        if not box_body.is_floating_base_body():
            raise ValueError(f"body {box_body.name()!r} is not a free body; "
                             "allowed: a floating base body")
        self._config = config
        # The box's [quaternion wxyz, p] and [w_WB, v_WB] in the plant's
        # state [q, v].
        self._q_start = box_body.floating_positions_start()
        self._v_start = (plant.num_positions()
                         + box_body.floating_velocities_start_in_v())
        self._mass = float(box_body.default_mass())
        self._p_BoBcm = np.asarray(box_body.default_com(), dtype=float)
        self._has_com_offset = bool(np.any(self._p_BoBcm != 0.0))
        self._gravity = np.asarray(
            plant.gravity_field().gravity_vector(), dtype=float)
        self._weight = self._mass * float(np.linalg.norm(self._gravity))
        self._weight_floats = tuple(float(g) for g in
                                    self._mass * self._gravity)
        self._up = -self._gravity / np.linalg.norm(self._gravity)
        # Gravity along -z exactly (the usual case): the holding force is
        # the wrench's f_z.
        self._up_is_z = bool(np.all(self._up == [0.0, 0.0, 1.0]))
        # The one force this system outputs: body and point set once, the
        # wrench per evaluation (set_value copies it into the output); and
        # that force at zero (after letting go, between pushes).
        self._zero6 = np.zeros(6)
        self._force, zero = (ExternallyAppliedSpatialForce() for _ in "12")
        for force in (self._force, zero):
            force.body_index = box_body.index()
            force.p_BoBq_B = self._p_BoBcm
            force.F_Bq_W = SpatialForce(self._zero6)
        self._no_force = [zero]
        self._released_wrench = (self._zero6, 0.0)
        # The path's draws, then one azimuth per `direction: random` push.
        self._path_draws = num_draws(config.hesitation_count)
        self._num_draws = self._path_draws + sum(
            p.direction == "random" for p in config.pushes)
        # Each push's azimuth draw (None: a fixed force), and its window
        # [start, end) after the release, s, with its index.
        self._push_windows = tuple((p.time_s, p.time_s + p.duration_s, i)
                                   for i, p in enumerate(config.pushes))
        self._push_slots, slot = [], self._path_draws
        for push in config.pushes:
            if push.direction == "random":
                self._push_slots.append(slot)
                slot += 1
            else:
                self._push_slots.append(None)

        self._state_port = self.DeclareVectorInputPort(
            "state", plant.num_multibody_states())
        self._draws_port = self.DeclareVectorInputPort(
            "path_draws", self._num_draws, RandomDistribution.kUniform)

        # One group read per step: the release, then the draws and
        # the start pose latched at initialization.  What those fix (the
        # path...) is kept in `_latches` by their bytes: a per-step lookup,
        # where a cache entry would be recomputed whenever the release check
        # writes the state (while it counts; a check that does nothing,
        # EventStatus.DidNothing, leaves the state and its caches alone).
        x0 = np.concatenate([np.zeros(_LATCHED), np.full(self._num_draws, 0.5),
                             np.zeros(3), np.eye(3).ravel()])
        x0[_BELOW_SINCE] = -1.0
        self._x0 = x0
        self._state = self.DeclareDiscreteState(x0)
        # The group as a plain int for the per-step reads.
        self._state_i = int(self._state)
        # The released flag again, on its own: the `released` output is
        # this group, in C++ (written with the state vector's flag).
        self._released = self.DeclareDiscreteState(1)
        self._latches = {}
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        # The release check runs at the plant's own step by default, so that
        # both fire at bit-identical times; as an unrestricted update it is
        # handled in the same round as the discrete plant's own (sampled
        # output ports) update, from the same context, so both share the
        # wrench cache below.
        if check_period is None:
            check_period = plant.time_step() if plant.time_step() > 0 else 1e-3
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            check_period, 0.0, self._check_release)
        # The person's wrench [tau, f] (6) and its vertical component, shared
        # by applied_force, holding_force and the release check: computed
        # once per context.
        self._wrench_cache = self.DeclareCacheEntry(
            "hand wrench [tau, f] and holding force", ValueProducer(
                allocate=AbstractValue.Make(self._released_wrench).Clone,
                calc=self._calc_wrench_cache))

        self.DeclareAbstractOutputPort(
            "applied_force",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc_applied_force)
        # The hand's target depends on time and state only (no feedthrough).
        no_inputs = {self.time_ticket(), self.all_state_ticket()}
        self.DeclareAbstractOutputPort(
            "hand_pose", lambda: AbstractValue.Make(RigidTransform()),
            self._calc_hand_pose, prerequisites_of_calc=no_inputs)
        self.DeclareVectorOutputPort("hand_position", 3,
                                     self._calc_hand_position,
                                     prerequisites_of_calc=no_inputs)
        self.DeclareVectorOutputPort("holding_force", 1,
                                     self._calc_holding_force)
        self.DeclareStateOutputPort("released", self._released)

    # ----------------------------------------------------------------- path
    def num_draws(self) -> int:
        """The size of the `path_draws` port."""
        return self._num_draws

    def path(self, context) -> HandPath:
        """The hand path fixed by this context's latched draws."""
        return self._latched(self._read(context)).path

    def let_go(self, context, t: float) -> None:
        """Sets `context` to: the person let go at time t (its hand where
        the path has it then), as the release check does; for tests and
        tools that start a run after the hand-over."""
        x = context.get_discrete_state(self._state).CopyToVector()
        p, _, yaw, _ = self._latched(x).path.evaluate(t)
        x[_RELEASED], x[_T_RELEASE], x[_BELOW_SINCE] = 1.0, t, -1.0
        x[_P_RELEASE:_P_RELEASE + 3] = p
        x[_YAW_RELEASE] = yaw
        context.SetDiscreteState(self._state, x)
        context.SetDiscreteState(self._released, [1.0])

    def _read(self, context) -> np.ndarray:
        """The state vector (module constants), read-only."""
        return context.get_discrete_state(self._state_i).get_value()

    def _latched(self, x) -> _Latched:
        """What the latched part of state vector x fixes."""
        latch = x[_LATCHED:]
        key = latch.tobytes()
        latched = self._latches.get(key)
        if latched is None:
            n = self._num_draws
            draws, p0 = latch[:n], latch[n:n + 3]
            azimuths = tuple(
                None if slot is None else 2.0 * math.pi * draws[slot]
                for slot in self._push_slots)
            R0 = latch[n + 3:].reshape(3, 3).copy()
            latched = _Latched(self._make_path(draws, p0),
                               None if np.all(R0 == np.eye(3)) else R0,
                               azimuths)
            if len(self._latches) > 64:
                self._latches.clear()
            self._latches[key] = latched
        return latched

    def _make_path(self, draws, p0) -> HandPath:
        c = self._config
        return HandPath.from_draws(
            draws[:self._path_draws], p0=p0, centre=c.handover_xyz,
            half_extent=c.handover_half_extent,
            start_delay_s=c.start_delay_s,
            duration_s=c.approach_duration_s,
            speed_variation=c.speed_variation,
            hesitation_probability=c.hesitation_probability,
            hesitation_duration_s=c.hesitation_duration_s,
            hesitation_depth=c.hesitation_depth,
            sway_amplitude=c.sway_amplitude,
            sway_frequency_hz=c.sway_frequency_hz,
            sway_yaw=np.radians(c.sway_yaw_deg),
            yaw_end=np.radians(c.handover_yaw_deg))

    def _hand(self, context):
        """The hand's target: (p, v, R, w) in the world frame."""
        t = context.get_time()
        x = self._read(context)
        latched = self._latched(x)
        path = latched.path
        if x[_RELEASED] > 0.5:
            direction = path.p0 - path.p1
            direction[2] = 0.0
            norm = np.linalg.norm(direction)
            direction = (direction / norm if norm > 1e-9
                         else np.array([1.0, 0.0, 0.0]))
            p, v = withdrawal(x[_P_RELEASE:_P_RELEASE + 3], direction,
                              self._config.withdraw_distance,
                              self._config.withdraw_duration_s,
                              t - x[_T_RELEASE])
            yaw, yaw_rate = x[_YAW_RELEASE], 0.0
        else:
            p, v, yaw, yaw_rate = path.evaluate(t)
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        if latched.R0 is not None:
            R = R @ latched.R0
        w = np.array([0.0, 0.0, yaw_rate])
        return p, v, R, w

    # ---------------------------------------------------------------- force
    def _box_kinematics(self, context):
        """The box's centre of mass position and velocity, its angular
        velocity (3-lists) and rotation R_WB (rows), from one read of the
        plant's state."""
        x = self._state_port.Eval(context).tolist()
        i, j = self._q_start, self._v_start
        R = rotation_of_quaternion(*x[i:i + 4])
        if not self._has_com_offset:
            return x[i + 4:i + 7], x[j + 3:j + 6], x[j:j + 3], R
        w = np.array(x[j:j + 3])
        p_BoBcm_W = np.array(R) @ self._p_BoBcm
        return ((np.array(x[i + 4:i + 7]) + p_BoBcm_W).tolist(),
                (np.array(x[j + 3:j + 6])
                 + np.cross(w, p_BoBcm_W)).tolist(), w.tolist(), R)

    def _calc_wrench_cache(self, context, value):
        """[tau; f] (6) and the holding force: the law of the module doc
        with the hand of `_hand` while holding, written out on plain floats
        (it runs at every plant step); zero once let go."""
        x = context.get_discrete_state(self._state_i).get_value()
        if x[_RELEASED] > 0.5:
            value.set_value(self._released_wrench)
            return
        latched = self._latched(x)
        c = self._config
        p_h, v_h, yaw, yaw_rate = latched.path.evaluate_floats(
            context.get_time())
        (pbx, pby, pbz), (vbx, vby, vbz), (wbx, wby, wbz), R_b = \
            self._box_kinematics(context)
        k, d = c.stiffness, c.damping
        fx = k * (p_h[0] - pbx) + d * (v_h[0] - vbx)
        fy = k * (p_h[1] - pby) + d * (v_h[1] - vby)
        fz = k * (p_h[2] - pbz) + d * (v_h[2] - vbz)
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        if norm > c.max_force:
            scale = c.max_force / norm
            fx, fy, fz = fx * scale, fy * scale, fz * scale
        gx, gy, gz = self._weight_floats
        # theta = log(R_h R_b^T), R_h = R_z(yaw) R0: R_z applied to the rows
        # a0, a1, a2 of A = R0 R_b^T (R0 = I: the columns of R_b).
        if latched.R0 is None:
            (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = R_b
            a0, a1, a2 = (b00, b10, b20), (b01, b11, b21), (b02, b12, b22)
        else:
            a0, a1, a2 = (latched.R0 @ np.array(R_b).T).tolist()
        cy, sy = math.cos(yaw), math.sin(yaw)
        r0 = (cy * a0[0] - sy * a1[0], cy * a0[1] - sy * a1[1],
              cy * a0[2] - sy * a1[2])
        r1 = (sy * a0[0] + cy * a1[0], sy * a0[1] + cy * a1[1],
              sy * a0[2] + cy * a1[2])
        tx, ty, tz = rotation_log_floats((r0, r1, a2))
        k_r, d_r = c.rotational_stiffness, c.rotational_damping
        w = np.array([k_r * tx - d_r * wbx, k_r * ty - d_r * wby,
                      k_r * tz + d_r * (yaw_rate - wbz),
                      fx - gx, fy - gy, fz - gz])
        value.set_value((w, w[5] if self._up_is_z
                         else float(w[3:] @ self._up)))

    def _holding_force(self, context) -> float:
        """Vertical support: the person's force along -g, N."""
        return self._wrench_cache.Eval(context)[1]

    def _push_wrench(self, context, v):
        """[0; the pushes acting now] (6) after the release; None: none.
        v: the state group (BasicVector)."""
        since = context.get_time() - v.GetAtIndex(_T_RELEASE)
        total = None
        for start, end, i in self._push_windows:
            if start <= since < end:
                if total is None:
                    total = np.zeros(3)
                    azimuths = self._latched(v.get_value()).azimuths
                total += push_force(self._config.pushes[i], azimuths[i])
        if total is None:
            return None
        w = np.zeros(6)
        w[3:] = total
        return w

    # --------------------------------------------------------------- events
    def _initialize(self, context, discrete_state):
        draws = np.clip(self._draws_port.Eval(context), 0.0, 1.0)
        x = self._state_port.Eval(context)
        i = self._q_start
        R = np.array(rotation_of_quaternion(*x[i:i + 4].tolist()))
        p0 = x[i + 4:i + 7] + R @ self._p_BoBcm
        discrete_state.set_value(self._state, np.concatenate([
            self._x0[:_LATCHED], draws, p0, R.ravel()]))
        discrete_state.set_value(self._released, [self._x0[_RELEASED]])
        return EventStatus.Succeeded()

    def _check_release(self, context, state):
        v = context.get_discrete_state(self._state_i)
        if v.GetAtIndex(_RELEASED) > 0.5:
            return _DID_NOTHING
        x = v.get_value()
        c = self._config
        below_since = x[_BELOW_SINCE]
        below = (self._wrench_cache.Eval(context)[1]
                 < c.release_fraction * self._weight)
        if not below and below_since < 0.0:
            return _DID_NOTHING                     # still held
        t = context.get_time()
        x = x.copy()
        if not below:
            x[_BELOW_SINCE] = -1.0                  # held again
        else:
            if below_since < 0.0:
                x[_BELOW_SINCE] = t
            if t - x[_BELOW_SINCE] >= c.release_hold_s:
                p, _, yaw, _ = self._latched(x).path.evaluate(t)
                x[_RELEASED] = 1.0
                x[_T_RELEASE] = t
                x[_P_RELEASE:_P_RELEASE + 3] = p
                x[_YAW_RELEASE] = yaw
            elif below_since >= 0.0:
                return _DID_NOTHING                 # still counting
        state.get_mutable_discrete_state(self._state).set_value(x)
        if x[_RELEASED] > 0.5:
            state.get_mutable_discrete_state(self._released).set_value(
                [1.0])
        return EventStatus.Succeeded()

    # -------------------------------------------------------------- outputs
    def _calc_applied_force(self, context, output):
        v = context.get_discrete_state(self._state_i)
        if v.GetAtIndex(_RELEASED) > 0.5:
            # The hand applies nothing after letting go; only the pushes.
            w = self._push_wrench(context, v) if self._push_windows else None
            if w is None:
                output.set_value(self._no_force)
                return
        else:
            w = self._wrench_cache.Eval(context)[0]
        force = self._force
        force.F_Bq_W = SpatialForce(w)
        output.set_value([force])

    def _calc_hand_pose(self, context, output):
        p, _, R, _ = self._hand(context)
        output.set_value(RigidTransform(RotationMatrix(R), p))

    def _calc_hand_position(self, context, output):
        output.SetFromVector(self._hand(context)[0])

    def _calc_holding_force(self, context, output):
        output.SetFromVector([self._holding_force(context)])


def push_force(push, azimuth: float | None = None) -> np.ndarray:
    """A push's force (3), N: `force`, or for `direction: random` its
    magnitude |force| along the horizontal azimuth (radians)."""
    if push.direction != "random":
        return np.asarray(push.force, dtype=float)
    magnitude = float(np.linalg.norm(push.force))
    return magnitude * np.array([math.cos(azimuth), math.sin(azimuth), 0.0])


def add_operator(builder, config: OperatorConfig, plant, box_body,
                 name: str = "operator", check_period: float | None = None,
                 connect_force: bool = True) -> Operator:
    """Add the person, wired to `plant`'s state, plus the
    RandomSource of its path draws (seed it with
    `diagram.SetRandomContext(context, RandomGenerator(seed))`).

    With `connect_force` (default) `applied_force` drives
    `plant.get_applied_spatial_force_input_port()`; if something else also
    applies spatial forces, pass False and merge the lists with an
    `ExternallyAppliedSpatialForceMultiplexer`."""
    op = builder.AddSystem(Operator(config, plant, box_body, check_period))
    op.set_name(name)
    # The draws are latched at initialization: the source's period only
    # needs to be long (its state is what SetRandomContext sets).
    source = builder.AddSystem(RandomSource(
        RandomDistribution.kUniform, op.num_draws(), 1e6))
    source.set_name(f"{name}_path_draws")
    builder.Connect(source.get_output_port(0), op.GetInputPort("path_draws"))
    builder.Connect(plant.get_state_output_port(), op.GetInputPort("state"))
    if connect_force:
        builder.Connect(op.GetOutputPort("applied_force"),
                        plant.get_applied_spatial_force_input_port())
    return op
