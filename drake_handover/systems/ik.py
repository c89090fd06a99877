"""The centralised IK of Appendix A: both arms in ONE differential-IK QP.

The paper converts the desired end-effector states x_i^d into the desired
joint state q^d with "the centralized IK solver proposed in [19]", so that
the two arms cannot collide.  We use Drake's
`DifferentialInverseKinematicsSystem` on a plant of BOTH arms plus the static
scenery, with the recipe

  * LeastSquaresCost on both pad frames (`left_arm::pad_contact`,
    `right_arm::pad_contact`): |V_d - J v|^2 over the 12 stacked rows;
  * JointCenteringCost toward the nominal posture (null-space only);
  * JointVelocityLimitConstraint: velocity limits, scaled down near the
    position limits (so the joint position limits hold too);
  * CollisionConstraint: signed distance >= safety distance, for arm-arm
    and arm-table (and floor) pairs, from a `SceneGraphCollisionChecker`
    built on a `RobotDiagramBuilder` diagram, linearised over a horizon T
    (`collision_horizon_s`): phi + dphi/dq v T >= phi_s.

This LeafSystem clocks the QP at its period h and integrates its commanded
velocity, q_d[k+1] = q_d[k] + h v[k] (open loop, the usual way a
differential IK feeds a joint controller), starting from the measured
posture.  Between two solves the output is the same integration, continuous
in time: q_d(t) = q_d[k] + (t - t_k) v[k], qd_d = v[k], so the 1 kHz
impedance controller sees a smooth reference even when the QP runs slower
(h = 5 ms by default: one QP costs a few hundred microseconds, see
benchmarks/bench_control.py).  qdd_d = (v[k] - v[k-1]) / h is the only
acceleration consistent with that integration (optionally zeroed, see
`IkConfig.acceleration_feedforward`).

While the optional input `hold` says another controller drives the arms
(the hand-over's contact controller u1), the QP is not solved: each tick
re-seeds q_d at the measured posture, at rest, as at initialization, so
the joint impedance holds the arms where they are on the tick it is
selected again, and the next solve starts from there.

The desired pad motion arrives as positions, velocities and the desired
outward pad normals (+z of `pad_contact`); the spatial velocity handed to the
QP is  v_d = v_ff + k_p (p_d - p(q_d)),  w_d = k_r (z(q_d) x n_d):  the
rotation about the pad normal is left where it is.

Drake's OSQP prints "Polishing not needed ..." to stdout whenever no
constraint is active (the message ignores OSQP's verbose flag, and the
DifferentialInverseKinematicsSystem's solver options are fixed), so each
solve runs with file descriptor 1 pointed at /dev/null.

Layer: systems.  The robot diagram is built by the caller (scene.make_robot_diagram, via chains/free_space.py).
"""

from __future__ import annotations

import ctypes
import math
import os

import numpy as np

from pydrake.common.value import AbstractValue, Value
from pydrake.multibody.inverse_kinematics import (
    DifferentialInverseKinematicsSystem as DiffIk)
from pydrake.multibody.math import SpatialVelocity
from pydrake.planning import DofMask, JointLimits, SceneGraphCollisionChecker
from pydrake.systems.framework import (BasicVector, BusValue, LeafSystem,
                                       ValueProducer)

from drake_handover.scenario import IkConfig
from drake_handover.scene.box_obstacle import (BOX_OBSTACLE,
                                               BOX_OBSTACLE_POSE,
                                               box_transform)

_LIBC = ctypes.CDLL(None)
# The bus entries' value type (AbstractValue.Make looks it up per call).
_SPATIAL_VELOCITY_VALUE = Value[SpatialVelocity]


class _QuietStdout:
    """Point fd 1 at /dev/null for the duration (C-level output only)."""

    def __init__(self):
        self._null = os.open(os.devnull, os.O_WRONLY)

    def __enter__(self):
        _LIBC.fflush(None)
        self._saved = os.dup(1)
        os.dup2(self._null, 1)

    def __exit__(self, *exc):
        _LIBC.fflush(None)
        os.dup2(self._saved, 1)
        os.close(self._saved)
        return False


class CentralizedIk(LeafSystem):
    """Differential IK of both arms in one QP, integrated to q_d.

    Ports (n = 14 for two arms):
      inputs
        robot_state               (2n) measured [q, v]; read at
                                  initialization, to start q_d there,
                                  and while held
        desired_pad_positions     (6)  [left xyz, right xyz], world
        desired_pad_velocities    (6)  feed-forward linear velocities
        desired_pad_normals       (6)  desired +z of each pad_contact, world
        box_pose                  (6)  optional, with a box obstacle in
                                  the model: the box the mocap sees,
                                  [centre, grab axis] (world; NaN: none,
                                  the obstacle is parked)
        hold                      (1)  optional: > 0.5 while another
                                  controller drives the arms (the
                                  hand-over: the selector's mode, u1 in
                                  charge); each tick then skips the QP and
                                  re-seeds q_d at the measured posture with
                                  v = a = 0, so that u2's torque is ready
                                  (and bumpless) on the tick it is
                                  selected again
      outputs
        desired_state             (2n) [q_d, qd_d]
        desired_acceleration      (n)  qdd_d
        pad_positions             (6)  pads at q_d (the IK's own FK)
        clearance                 (1)  the smallest signed distance seen by
                                  the collision checker at q_d (influence-
                                  limited: = influence_distance when nothing
                                  is within it)

    Args:
      robot_diagram: a RobotDiagram (RobotDiagramBuilder) holding the two
        arms and the scenery, and optionally the box obstacle
        (`scene.box_obstacle.add_box_obstacle`: then the collision constraint
        keeps every arm link but the pads' link 7 off the box, posed each
        solve from `box_pose`, its +z kept as near world +z as the grab
        axis allows); its positions must be exactly [q_l, q_r].
        Ownership passes to the collision checker.
      robot_instances: the arms' ModelInstanceIndex list (left, right).
      pad_frames: scoped names of the pads, e.g. "left_arm::pad_contact".
      q_nominal: the joint-centering posture (n).
      config: the scenario's IkConfig (gains, limits, collision
        distances; its period_s is the QP period dt).
    """

    def __init__(self, robot_diagram, robot_instances, pad_frames, q_nominal,
                 config: IkConfig):
        super().__init__()
        params = config
        self._params = config
        self._dt = float(config.period_s)
        self._checker = SceneGraphCollisionChecker(
            model=robot_diagram, robot_model_instances=list(robot_instances),
            edge_step_size=0.05, env_collision_padding=0.0,
            self_collision_padding=0.0)
        plant = self._checker.plant()
        self._plant = plant
        n = plant.num_positions()
        self._n = n
        self._q_nominal = np.asarray(q_nominal, float).reshape(n)
        self._pad_names = list(pad_frames)
        self._pads = [plant.GetFrameByName(name.split("::")[1],
                                           plant.GetModelInstanceByName(
                                               name.split("::")[0]))
                      for name in self._pad_names]
        self._plant_context = plant.CreateDefaultContext()
        self._box_frame = None
        if plant.HasModelInstanceNamed(BOX_OBSTACLE):
            box = plant.GetBodyByName(BOX_OBSTACLE)
            for instance in robot_instances:       # the pads may touch it
                self._checker.SetCollisionFilteredBetween(
                    box.index(), plant.GetBodyByName(
                        "iiwa_link_7", instance).index(), True)
            self._box_frame = plant.GetFrameByName(BOX_OBSTACLE_POSE)
        self._box_posed = None                # the pose last applied

        limits = JointLimits(plant)
        self._q_lo = limits.position_lower()
        self._q_hi = limits.position_upper()
        if params.velocity_limit_scale != 1.0:
            s = params.velocity_limit_scale
            limits = JointLimits(limits.position_lower(),
                                 limits.position_upper(),
                                 s * limits.velocity_lower(),
                                 s * limits.velocity_upper(),
                                 limits.acceleration_lower(),
                                 limits.acceleration_upper())
        recipe = DiffIk.Recipe()
        ls = DiffIk.LeastSquaresCost.Config()
        ls.cartesian_qp_weight = 1.0
        recipe.AddIngredient(DiffIk.LeastSquaresCost(ls))
        jc = DiffIk.JointCenteringCost.Config()
        jc.posture_gain = params.posture_gain
        recipe.AddIngredient(DiffIk.JointCenteringCost(jc))
        jl = DiffIk.JointVelocityLimitConstraint.Config()
        jl.min_margin = params.joint_min_margin
        jl.influence_margin = params.joint_influence_margin
        recipe.AddIngredient(DiffIk.JointVelocityLimitConstraint(jl, limits))
        cc = DiffIk.CollisionConstraint.Config()
        cc.safety_distance = params.safety_distance
        cc.influence_distance = params.influence_distance
        recipe.AddIngredient(DiffIk.CollisionConstraint(cc))
        v_limit = SpatialVelocity(np.full(3, params.max_angular_speed),
                                  np.full(3, params.max_speed))
        # The QP's own time step is the collision constraint's horizon T:
        # phi + dphi/dq v T >= phi_s.  With T = h (one solve) a pair found
        # 1 cm inside the safety distance demands 1 cm / 5 ms = 2 m/s at
        # once, and the QP turns infeasible against the velocity limits;
        # T = collision_horizon_s makes it a velocity damper that recovers
        # the margin at 1/T.  (T is not used elsewhere with velocity goals.)
        horizon = max(self._dt, params.collision_horizon_s)
        self._ik = DiffIk(recipe, "world", self._checker, DofMask(n, True),
                          horizon, 1.0, v_limit)
        self._ik_context = self._ik.CreateDefaultContext()
        self._commanded = self._ik.get_output_port_commanded_velocity()
        self._fixed_q = self._ik.get_input_port_position().FixValue(
            self._ik_context, self._q_nominal)
        self._ik.get_input_port_nominal_posture().FixValue(
            self._ik_context, self._q_nominal)
        self._bus = BusValue()
        self._fixed_bus = self._ik.get_input_port_desired_cartesian_velocities(
            ).FixValue(self._ik_context, self._bus)
        self._quiet = _QuietStdout()
        self._checker_context = self._checker.MakeStandaloneModelContext()

        self._state_in = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._p_in = self.DeclareVectorInputPort("desired_pad_positions", 6)
        self._v_in = self.DeclareVectorInputPort("desired_pad_velocities", 6)
        self._n_in = self.DeclareVectorInputPort("desired_pad_normals", 6)
        self._hold_in = self.DeclareVectorInputPort("hold", 1)
        self._box_in = self.DeclareVectorInputPort("box_pose", 6)
        # State: q_d (n), v (n), a (n), 1 if the segment q_d + tau v,
        # tau in [0, h], is inside the position limits (1), the time t_k
        # of the last solve (1).
        # (The pads and the clearance at q_d are outputs computed when
        # read: the QP's own collision constraint does not expose the
        # clearance.)
        x0 = np.concatenate([self._q_nominal, np.zeros(2 * n), [0.0, 0.0]])
        self._state = self.DeclareDiscreteState(x0)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(self._dt, 0.0, self._update)
        dep = {self.discrete_state_ticket(self._state)}
        # The current segment, unpacked once per change of the state (the
        # desired state is evaluated every control step in between).
        self._segment = self.DeclareCacheEntry(
            "reference segment", ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_segment), dep)
        self.DeclareVectorOutputPort(
            "desired_state", 2 * n, self._calc_desired_state,
            prerequisites_of_calc={self._segment.ticket(),
                                   self.time_ticket()})
        self.DeclareVectorOutputPort(
            "desired_acceleration", n,
            lambda c, o: o.SetFromVector(self._x(c)[2 * n:3 * n]),
            prerequisites_of_calc=dep)
        self.DeclareVectorOutputPort(
            "pad_positions", 6,
            lambda c, o: o.SetFromVector(
                self._pad_kinematics(self._x(c)[:n])[0].reshape(-1)),
            prerequisites_of_calc=dep)
        self.DeclareVectorOutputPort(
            "clearance", 1,
            lambda c, o: o.SetAtIndex(0, self._clearance(self._x(c)[:n])),
            prerequisites_of_calc=dep)

    # -- helpers -------------------------------------------------------
    @property
    def plant(self):
        return self._plant

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).value()

    def _q_at(self, x, t: float, out: np.ndarray) -> np.ndarray:
        """The reference q_d(t) of state x (`_reference`), into out (n)."""
        n = self._n
        return self._reference(x[:n], x[n:2 * n], float(x[-1]),
                               bool(x[-2] < 0.5), t, out)

    def _reference(self, q, v, t_k: float, clip: bool, t: float,
                   out: np.ndarray) -> np.ndarray:
        """q_d(t) = q_k + tau v_k, tau = t - t_k in [0, h], clipped to the
        position limits, written into out (n).  The clip is skipped (clip
        False) when the state says the whole segment is inside the limits
        (`_inside`: then it would change nothing)."""
        tau = t - t_k
        tau = 0.0 if tau < 0.0 else (self._dt if tau > self._dt else tau)
        np.multiply(v, tau, out=out)
        out += q
        if clip:
            # clip(out, lo, hi) as two ufuncs.
            np.maximum(out, self._q_lo, out=out)
            np.minimum(out, self._q_hi, out=out)
        return out

    def _inside(self, q, v) -> float:
        """1.0 if q + tau v (computed as `_reference` does) is inside the
        position limits for every tau in [0, h], else 0.0: true at both
        ends (q is), since fl(q + fl(tau v)) is monotonic in tau."""
        end = v * self._dt
        end += q
        # lo <= end <= hi, exactly (the sign of a rounded difference is
        # that of the exact one), in two calls.
        return 1.0 if np.minimum(end - self._q_lo, self._q_hi - end).min() \
            >= 0.0 else 0.0

    def _calc_segment(self, context, value) -> None:
        """(q_k, v_k, t_k, clip, out, out[:n]) of the state (clip: the
        segment may leave the position limits); `out` is the desired
        state's scratch [q_d, v_k], its v half filled here."""
        n = self._n
        x = self._x(context)
        out = np.empty(2 * n)
        out[n:] = x[n:2 * n]
        value.set_value((x[:n].copy(), out[n:], float(x[-1]),
                         bool(x[-2] < 0.5), out, out[:n]))

    def _calc_desired_state(self, context, output: BasicVector) -> None:
        # q_d(t) on the segment's scratch.
        q, v, t_k, clip, out, out_q = self._segment.Eval(context)
        self._reference(q, v, t_k, clip, context.get_time(), out_q)
        output.SetFromVector(out)

    def _pad_kinematics(self, q):
        """(positions (2, 3), +z axes (2, 3)) of the pads at q."""
        self._plant.SetPositions(self._plant_context, q)
        # [R | p] of each pad: columns 3 and 2 (one call per pad for both).
        left, right = self._pads
        ctx = self._plant_context
        X = np.array([left.CalcPoseInWorld(ctx).GetAsMatrix34(),
                      right.CalcPoseInWorld(ctx).GetAsMatrix34()])
        return X[:, :, 3], X[:, :, 2]

    def _pose_box(self, box_pose) -> None:
        """Move the box obstacle to box_pose ([centre, grab axis]) in every
        context of the collision checker (unless it is already there)."""
        key = tuple(box_pose.tolist())
        if key == self._box_posed:
            return
        self._box_posed = key
        X = box_transform(box_pose)
        frame = self._box_frame
        self._checker.PerformOperationAgainstAllModelContexts(
            lambda _, c: frame.SetPoseInParentFrame(c.plant_context(), X))

    def _clearance(self, q) -> float:
        clearance = self._checker.CalcContextRobotClearance(
            self._checker_context, q, self._params.influence_distance)
        d = clearance.distances()
        return float(d.min()) if d.size else self._params.influence_distance

    def solve(self, q_d, p_d, v_ff, n_d, kinematics=None) -> np.ndarray:
        """The QP's commanded velocity at q_d for the desired pad motion
        (`kinematics`: `_pad_kinematics(q_d)` if already computed)."""
        P = self._params
        pads, z = (self._pad_kinematics(q_d) if kinematics is None
                   else kinematics)
        bus = self._bus
        k_p, k_r = P.position_gain, P.rotation_gain
        # (Inline arithmetic on Python floats, no helper calls: this runs
        # every solve.  Each product and sum is the one numpy would round;
        # the norms stay numpy dot products, which round with FMA.)
        pd, vf, nl = p_d.tolist(), v_ff.tolist(), n_d.tolist()
        rows, axes = pads.tolist(), z.tolist()
        for i, name in enumerate(self._pad_names):
            j = 3 * i
            c = rows[i]
            v = np.array([vf[j] + k_p * (pd[j] - c[0]),
                          vf[j + 1] + k_p * (pd[j + 1] - c[1]),
                          vf[j + 2] + k_p * (pd[j + 2] - c[2])])
            nd = n_d[j:j + 3]
            nn = math.sqrt(float(nd.dot(nd)))
            if nn < 1e-9:
                w = np.zeros(3)
            else:                     # k_r (z x n_d) / |n_d|
                a, n0, n1, n2 = axes[i], nl[j], nl[j + 1], nl[j + 2]
                g = k_r / nn
                w = np.array([g * (a[1] * n2 - a[2] * n1),
                              g * (a[2] * n0 - a[0] * n2),
                              g * (a[0] * n1 - a[1] * n0)])
            # Each clipped to its norm limit (the norm via the dot
            # product).
            n_w, n_v = math.sqrt(float(w.dot(w))), math.sqrt(float(v.dot(v)))
            if not n_w <= P.max_angular_speed:
                w = w * (P.max_angular_speed / n_w)
            if not n_v <= P.max_speed:
                v = v * (P.max_speed / n_v)
            bus.Set(name, _SPATIAL_VELOCITY_VALUE(SpatialVelocity(w, v)))
        self._fixed_bus.GetMutableData().set_value(bus)
        self._fixed_q.GetMutableData().get_mutable_value().SetFromVector(q_d)
        with self._quiet:
            v = np.array(self._commanded.Eval(self._ik_context))
        return v

    def set_nominal_posture(self, q) -> None:
        """The joint-centering posture (n) from now on."""
        self._q_nominal = np.asarray(q, float).reshape(self._n).copy()
        self._ik.get_input_port_nominal_posture().FixValue(
            self._ik_context, self._q_nominal)

    def settle(self, q_start, p_d, n_d, duration_s: float = 2.0) -> np.ndarray:
        """Integrate the QP from q_start toward constant pad goals (p_d,
        n_d) for duration_s, outside any simulation; returns the posture.
        Used to find the joint-centering posture at the hand-over."""
        q = np.clip(np.asarray(q_start, float), self._q_lo, self._q_hi)
        zero = np.zeros(6)
        for _ in range(int(round(duration_s / self._dt))):
            v = self.solve(q, np.asarray(p_d, float), zero,
                           np.asarray(n_d, float))
            q = np.clip(q + self._dt * v, self._q_lo, self._q_hi)
        return q

    # -- events --------------------------------------------------------
    def _initialize(self, context, discrete_state):
        """q_d at the measured posture, at rest (also each held tick)."""
        x = np.zeros(3 * self._n + 2)
        x[-2] = 1.0                   # at rest: inside the limits
        q = x[:self._n]
        # clip(q, lo, hi) as two ufuncs.
        np.maximum(self._state_in.Eval(context)[:self._n], self._q_lo, out=q)
        np.minimum(q, self._q_hi, out=q)
        x[-1] = context.get_time()
        discrete_state.get_mutable_vector(self._state).SetFromVector(x)

    def _update(self, context, discrete_state):
        """Solve at the current reference q_d(t) = q_k + (t - t_k) v_k; store
        (q_d(t), v_new, t): the reference's next segment."""
        hold = self._hold_in
        if hold.HasValue(context) and hold.Eval(context)[0] > 0.5:
            self._initialize(context, discrete_state)
            return
        if self._box_frame is not None and self._box_in.HasValue(context):
            self._pose_box(self._box_in.Eval(context))
        n = self._n
        x = self._x(context)
        v_prev = x[n:2 * n]
        q = self._q_at(x, context.get_time(), np.empty(n))
        kinematics = self._pad_kinematics(q)
        v = self.solve(q, np.asarray(self._p_in.Eval(context)),
                       np.asarray(self._v_in.Eval(context)),
                       np.asarray(self._n_in.Eval(context)), kinematics)
        a = (v - v_prev) / self._dt if self._params.acceleration_feedforward \
            else np.zeros(n)
        discrete_state.get_mutable_vector(self._state).SetFromVector(
            np.concatenate([q, v, a, [self._inside(q, v),
                                      context.get_time()]]))
