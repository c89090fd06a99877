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
* **The hand's path** (`drake_handover.hand_path`): minimum-jerk approach from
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
`path_draws` and are latched at initialization, so `SetRandomContext(context,
RandomGenerator(seed))` on the diagram fixes the path (use `add_operator`).
"""

import math

import numpy as np

from pydrake.common import RandomDistribution
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce, SpatialVelocity
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import (EventStatus, LeafSystem,
                                       ValueProducer)
from pydrake.systems.primitives import RandomSource

from drake_handover.hand_path import HandPath, num_draws, withdrawal
from drake_handover.rotation import rotation_log
from drake_handover.scenario import OperatorConfig

# The release state vector: [released, t_release, below_since, p_release(3),
# yaw_release].
_RELEASED, _T_RELEASE, _BELOW_SINCE, _P_RELEASE, _YAW_RELEASE = 0, 1, 2, 3, 6
_RELEASE_SIZE = 7


class Operator(LeafSystem):
    """The person: carries the box, lets go when the robots take its weight.

    Input ports:
      body_poses              plant.get_body_poses_output_port()
      body_spatial_velocities plant.get_body_spatial_velocities_output_port()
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
        self._config = config
        self._box_index = box_body.index()
        self._mass = float(box_body.default_mass())
        self._p_BoBcm = np.asarray(box_body.default_com(), dtype=float)
        self._has_com_offset = bool(np.any(self._p_BoBcm != 0.0))
        self._gravity = np.asarray(
            plant.gravity_field().gravity_vector(), dtype=float)
        self._weight = self._mass * float(np.linalg.norm(self._gravity))
        self._weight_floats = tuple(float(g) for g in
                                    self._mass * self._gravity)
        self._up = -self._gravity / np.linalg.norm(self._gravity)
        self._force = ExternallyAppliedSpatialForce()
        self._force.body_index = self._box_index
        self._force.p_BoBq_B = self._p_BoBcm
        # The path's draws, then one azimuth per `direction: random` push.
        self._path_draws = num_draws(config.hesitation_count)
        self._num_draws = self._path_draws + sum(
            p.direction == "random" for p in config.pushes)
        # Each push with the index of its azimuth draw (None: fixed force).
        self._push_slots, slot = [], self._path_draws
        for push in config.pushes:
            if push.direction == "random":
                self._push_slots.append((push, slot))
                slot += 1
            else:
                self._push_slots.append((push, None))
        self._path_cache = {}

        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        self._velocities_port = self.DeclareAbstractInputPort(
            "body_spatial_velocities", AbstractValue.Make([SpatialVelocity()]))
        self._draws_port = self.DeclareVectorInputPort(
            "path_draws", self._num_draws, RandomDistribution.kUniform)

        self._draws_state = self.DeclareDiscreteState(
            np.full(self._num_draws, 0.5))
        # Start pose: p0 (3) and R0 row-major (9).
        self._start_state = self.DeclareDiscreteState(
            np.concatenate([np.zeros(3), np.eye(3).ravel()]))
        release0 = np.zeros(_RELEASE_SIZE)
        release0[_BELOW_SINCE] = -1.0
        self._release_state = self.DeclareDiscreteState(release0)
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
        # The person's wrench [tau, f] (6), shared by applied_force,
        # holding_force and the release check: computed once per context.
        self._wrench_cache = self.DeclareCacheEntry(
            "hand wrench [tau, f]", ValueProducer(
                allocate=AbstractValue.Make(np.zeros(6)).Clone,
                calc=self._calc_wrench_cache))

        # The path and the start rotation (3 x 3), which change only when
        # the draws and the start pose are latched: once per context.
        self._path_entry = self.DeclareCacheEntry(
            "hand path and start rotation", ValueProducer(
                allocate=AbstractValue.Make((None, None)).Clone,
                calc=self._calc_path_entry),
            prerequisites_of_calc={
                self.discrete_state_ticket(self._draws_state),
                self.discrete_state_ticket(self._start_state)})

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
        self.DeclareVectorOutputPort(
            "released", 1, self._calc_released,
            prerequisites_of_calc={
                self.discrete_state_ticket(self._release_state)})

    # ----------------------------------------------------------------- path
    def num_draws(self) -> int:
        """The size of the `path_draws` port."""
        return self._num_draws

    def path(self, context) -> HandPath:
        """The hand path fixed by this context's latched draws."""
        return self._path_entry.Eval(context)[0]

    def _calc_path_entry(self, context, value):
        value.set_value((self._make_path(context),
                         self._start_rotation(context).copy()))

    def _make_path(self, context) -> HandPath:
        draws = context.get_discrete_state(self._draws_state).get_value()
        p0 = context.get_discrete_state(self._start_state).get_value()[:3]
        key = (draws.tobytes(), p0.tobytes())
        path = self._path_cache.get(key)
        if path is None:
            c = self._config
            path = HandPath.from_draws(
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
                sway_yaw=np.radians(c.sway_yaw_deg))
            if len(self._path_cache) > 64:
                self._path_cache.clear()
            self._path_cache[key] = path
        return path

    def _start_rotation(self, context) -> np.ndarray:
        return context.get_discrete_state(self._start_state).get_value()[
            3:].reshape(3, 3)

    def _hand(self, context):
        """The hand's target: (p, v, R, w) in the world frame."""
        t = context.get_time()
        path = self.path(context)
        R0 = self._start_rotation(context)
        rel = context.get_discrete_state(self._release_state).get_value()
        if rel[_RELEASED] > 0.5:
            direction = path.p0 - path.p1
            direction[2] = 0.0
            norm = np.linalg.norm(direction)
            direction = (direction / norm if norm > 1e-9
                         else np.array([1.0, 0.0, 0.0]))
            p, v = withdrawal(rel[_P_RELEASE:_P_RELEASE + 3], direction,
                              self._config.withdraw_distance,
                              self._config.withdraw_duration_s,
                              t - rel[_T_RELEASE])
            yaw, yaw_rate = rel[_YAW_RELEASE], 0.0
        else:
            p, v, yaw, yaw_rate = path.evaluate(t)
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ R0
        w = np.array([0.0, 0.0, yaw_rate])
        return p, v, R, w

    # ---------------------------------------------------------------- force
    def _box_kinematics(self, context):
        """Box centre of mass position, velocity; rotation, angular velocity."""
        X_WB = self._poses_port.Eval(context)[self._box_index]
        V_WB = self._velocities_port.Eval(context)[self._box_index]
        R = X_WB.rotation().matrix()
        w = V_WB.rotational()
        if not self._has_com_offset:
            return X_WB.translation(), V_WB.translational(), R, w
        p_BoBcm_W = R @ self._p_BoBcm
        return (X_WB.translation() + p_BoBcm_W,
                V_WB.translational() + np.cross(w, p_BoBcm_W), R, w)

    def _calc_wrench_cache(self, context, value):
        value.set_value(self._compute_wrench6(context))

    def _compute_wrench6(self, context) -> np.ndarray:
        """[tau; f] (6): the law of the module doc with the hand of `_hand`,
        written out on plain floats (it runs at every plant step)."""
        rel = context.get_discrete_state(self._release_state).get_value()
        if rel[_RELEASED] > 0.5:
            return np.zeros(6)
        c = self._config
        path, R0 = self._path_entry.Eval(context)
        p_h, v_h, yaw, yaw_rate = path.evaluate_floats(context.get_time())
        p_b, v_b, R_b, w_b = self._box_kinematics(context)
        (pbx, pby, pbz), (vbx, vby, vbz) = p_b.tolist(), v_b.tolist()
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
        # of A = R0 R_b^T.
        a0, a1, a2 = (R0 @ R_b.T).tolist()
        cy, sy = math.cos(yaw), math.sin(yaw)
        r0 = [cy * a0[j] - sy * a1[j] for j in range(3)]
        r1 = [sy * a0[j] + cy * a1[j] for j in range(3)]
        tx, ty, tz = rotation_log((r0, r1, a2)).tolist()
        wbx, wby, wbz = w_b.tolist()
        k_r, d_r = c.rotational_stiffness, c.rotational_damping
        return np.array([k_r * tx - d_r * wbx, k_r * ty - d_r * wby,
                         k_r * tz + d_r * (yaw_rate - wbz),
                         fx - gx, fy - gy, fz - gz])

    def _holding_force(self, context) -> float:
        """Vertical support: the person's force along -g, N."""
        return float(self._wrench_cache.Eval(context)[3:] @ self._up)

    def _push_force(self, context) -> np.ndarray:
        rel = context.get_discrete_state(self._release_state).get_value()
        total = np.zeros(3)
        if rel[_RELEASED] < 0.5:
            return total
        since = context.get_time() - rel[_T_RELEASE]
        # Only the pushes acting now (this runs at every step after the
        # release); a random one reads its azimuth draw.
        for push, slot in self._push_slots:
            if push.time_s <= since < push.time_s + push.duration_s:
                azimuth = None if slot is None else 2.0 * math.pi * (
                    context.get_discrete_state(self._draws_state)
                    .get_value()[slot])
                total += push_force(push, azimuth)
        return total

    # --------------------------------------------------------------- events
    def _initialize(self, context, discrete_state):
        draws = np.clip(self._draws_port.Eval(context), 0.0, 1.0)
        discrete_state.set_value(self._draws_state, draws)
        X_WB = self._poses_port.Eval(context)[self._box_index]
        R = X_WB.rotation().matrix()
        p0 = X_WB.translation() + R @ self._p_BoBcm
        discrete_state.set_value(
            self._start_state, np.concatenate([p0, R.ravel()]))
        release0 = np.zeros(_RELEASE_SIZE)
        release0[_BELOW_SINCE] = -1.0
        discrete_state.set_value(self._release_state, release0)
        return EventStatus.Succeeded()

    def _check_release(self, context, state):
        rel = context.get_discrete_state(self._release_state).get_value()
        if rel[_RELEASED] > 0.5:
            return EventStatus.DidNothing()
        t = context.get_time()
        c = self._config
        below_since = rel[_BELOW_SINCE]
        if self._holding_force(context) < c.release_fraction * self._weight:
            rel = rel.copy()
            if below_since < 0.0:
                rel[_BELOW_SINCE] = t
            if t - rel[_BELOW_SINCE] >= c.release_hold_s:
                path = self.path(context)
                rel[_RELEASED] = 1.0
                rel[_T_RELEASE] = t
                p, _, yaw, _ = path.evaluate(t)
                rel[_P_RELEASE:_P_RELEASE + 3] = p
                rel[_YAW_RELEASE] = yaw
            elif below_since >= 0.0:
                return EventStatus.DidNothing()     # still counting
        elif below_since < 0.0:
            return EventStatus.DidNothing()         # still held
        else:
            rel = rel.copy()
            rel[_BELOW_SINCE] = -1.0
        state.get_mutable_discrete_state(self._release_state).set_value(rel)
        return EventStatus.Succeeded()

    # -------------------------------------------------------------- outputs
    def _calc_applied_force(self, context, output):
        rel = context.get_discrete_state(self._release_state).get_value()
        if rel[_RELEASED] > 0.5:
            # The hand applies nothing after letting go; only the pushes.
            w = np.zeros(6)
            w[3:] = self._push_force(context)
        else:
            w = self._wrench_cache.Eval(context)
        force = self._force          # body and point set once; set_value copies
        force.F_Bq_W = SpatialForce(w)
        output.set_value([force])

    def _calc_hand_pose(self, context, output):
        p, _, R, _ = self._hand(context)
        output.set_value(RigidTransform(RotationMatrix(R), p))

    def _calc_hand_position(self, context, output):
        output.SetFromVector(self._hand(context)[0])

    def _calc_holding_force(self, context, output):
        output.SetFromVector([self._holding_force(context)])

    def _calc_released(self, context, output):
        rel = context.get_discrete_state(self._release_state).get_value()
        output.SetFromVector([rel[_RELEASED]])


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
    """Add the person, wired to `plant`'s body poses and velocities, plus the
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
    builder.Connect(plant.get_body_poses_output_port(),
                    op.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    op.GetInputPort("body_spatial_velocities"))
    if connect_force:
        builder.Connect(op.GetOutputPort("applied_force"),
                        plant.get_applied_spatial_force_input_port())
    return op
