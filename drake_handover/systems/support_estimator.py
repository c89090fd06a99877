"""`SupportEstimator`: how much of the box's weight the robots carry, without
a force sensor (numerics and equations in drake_handover/control/support.py).

Every `period` (1 kHz), on the arms' own model (never the simulated
plant's contact results):
  * the momentum observer, support.py eq. (1), on the commanded torque and
    the encoders: the residual r (14), the least-squares pads' wrenches on
    the box and their vertical sum S (`pad_support`), s_obs = S / W;
  * the mocap's share s_m (support.py item 2: the box above where the
    robots held it, against the object impedance K_z), when the mocap is
    valid and its reference z_ref has `MIN_REFERENCE` samples;
  * the fused share s (inverse-variance mean), pushed into a window of
    T_k samples (`windows.ScalarWindow`, d = 1: the window of eq. (8));
  * P(s <= fraction) of support.py eq. (2).

Bias-aware (`bias_learning_until_s` set: a robot that is not its model;
numerics in observer_bias.py): while the arms are known to touch nothing
(from 5 / K after the start, once the observer has converged, until
`bias_learning_until_s`: the pads wait at their standoff until u1 closes
them), the residual's running mean b (observer_bias eq. (1)) is the bias
at that posture; afterwards the support is read from r - b.  The same
samples give the share's noise: sigma_observer^2 + (the mean square of
s_obs there) weights the fusion, and sigma_w^2 + (the mean square of the
window mean there) + (sigma_S / W)^2 is the window's sigma in eq. (2),
sigma_S the support bias's change from the learned posture that the robot's
stated link errors predict (observer_bias eq. (3), every `spread_period`).

Ports
  inputs   robot_state (28) [q, v]; actuation (14) the torque applied (the
           selector's control); desired_object_state (9) [p_d, v_d, a_d];
           mocap_grab_points (6); mocap_valid (1)
  outputs  pad_support (1, N), share_observer (1), share_mocap (1, NaN
           without a valid sample), share (1, fused), probability (1),
           residual (14, N m), window_sigma (1: the sigma_w of eq. (2) in
           use)
  discrete state (one group each): residual (14), integral (14), p0 (14),
    started (1), z_reference (2: e_ref, samples), window (the ScalarWindow's flat state), outputs (5:
    pad_support, share_observer, share_mocap, share, probability),
    bias (2 n + 5: b, the learned posture q_c, samples, the mean squares
    of s_obs and of the window mean, sigma_S, sigma_w)

Layer: systems.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pydrake.multibody.tree import JointIndex
from pydrake.systems.framework import LeafSystem

from drake_handover.control import observer_bias, support
from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.systems.arm_model import ArmModel
from drake_handover.confidence.windows import ScalarWindow
from drake_handover.systems.gravity_regressor import GravityRegressor

#: Samples of z_ref before the mocap's share is used.
MIN_REFERENCE = 20
_OUT = ("pad_support", "share_observer", "share_mocap", "share",
        "probability")


@dataclass(frozen=True)
class SupportParams:
    """The estimator's numbers (scenario `takeback:` and `grasp:`)."""
    #: The box's modelled weight W = m g, N.
    weight: float
    #: Observer bandwidth K of support.py eq. (1), 1/s.
    observer_gain: float = 60.0
    #: K_z of the object impedance (eq. 26), N/m.
    stiffness_z: float = 1500.0
    #: Per-sample std of s_obs and of s_m (inf: do not use the mocap).
    sigma_observer: float = 0.02
    sigma_mocap: float = 0.1
    #: The fraction f of eq. (2) and the window T_k.
    fraction: float = 0.3
    window: int = 20
    #: sigma_w of eq. (2): the calibrated std of the window mean.
    window_sigma: float = 0.03
    period: float = 0.001
    #: The bias is learned until this time, s (None: not learned, the
    #: ideal robot's observer).
    bias_learning_until_s: float | None = None
    #: The robot's stated link errors (robot.link_mass_error, relative;
    #: robot.link_com_error_m, m): the spread of eq. (3).
    link_mass_error: float = 0.0
    link_com_error_m: float = 0.0
    #: The running mean's memory, samples (eq. (1)'s n_max).
    bias_max_count: int = 1000
    #: sigma_S is re-evaluated every this many periods.
    spread_period: int = 10


class SupportEstimator(LeafSystem):
    """See the module doc.  `plant`: the arms-only plant (nq = nv = 14);
    `pad_frames`: its (left, right) pad_contact frames."""

    def __init__(self, plant, pad_frames, params: SupportParams,
                 arms=None):
        """`arms`: the scene.plant.ArmsPlant of `plant` (needed for the
        spread of eq. (3) when the link errors are non-zero)."""
        super().__init__()
        self._arm_model = ArmModel(plant, pad_frames)
        self._n = n = plant.num_velocities()
        self._params = params
        self._damping = joint_damping(plant)
        self._window = ScalarWindow(ConfidenceParams(
            window=int(params.window), dim=1, delta=float(params.fraction),
            noise_std=float(params.window_sigma)))
        self._x_in = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._tau_in = self.DeclareVectorInputPort("actuation", n)
        self._xd_in = self.DeclareVectorInputPort("desired_object_state", 9)
        self._grabs_in = self.DeclareVectorInputPort("mocap_grab_points", 6)
        self._valid_in = self.DeclareVectorInputPort("mocap_valid", 1)
        self._r_state = self.DeclareDiscreteState(n)
        self._int_state = self.DeclareDiscreteState(n)
        self._p0_state = self.DeclareDiscreteState(n)
        self._started_state = self.DeclareDiscreteState(1)
        self._zref_state = self.DeclareDiscreteState(2)
        self._window_state = self.DeclareDiscreteState(
            self._window.get_state())
        self._learns = params.bias_learning_until_s is not None
        self._regressor, self._cov = None, None
        if self._learns and (params.link_mass_error > 0.0
                             or params.link_com_error_m > 0.0):
            if arms is None:
                raise ValueError("SupportEstimator: the spread of the bias "
                                 "needs `arms`")
            self._regressor = GravityRegressor(arms)
            self._cov = self._regressor.covariance(params.link_mass_error,
                                                   params.link_com_error_m)
        self._bias_at = {"b": slice(0, n), "q": slice(n, 2 * n),
                         "count": 2 * n, "var_s": 2 * n + 1,
                         "var_w": 2 * n + 2, "sigma_S": 2 * n + 3,
                         "sigma_w": 2 * n + 4}
        bias0 = np.zeros(2 * n + 5)
        bias0[self._bias_at["sigma_w"]] = params.window_sigma
        self._bias_state = self.DeclareDiscreteState(bias0)
        self._tick_state = self.DeclareDiscreteState(1)
        out0 = np.array([np.nan, np.nan, np.nan, np.nan, 0.0])
        self._out_state = self.DeclareDiscreteState(out0)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0,
                                                self._update)
        state = {self.discrete_state_ticket(self._out_state)}
        for i, name in enumerate(_OUT):
            self.DeclareVectorOutputPort(
                name, 1, lambda c, o, i=i: o.SetFromVector(
                    c.get_discrete_state(self._out_state).value()[i:i + 1]),
                prerequisites_of_calc=state)
        self.DeclareStateOutputPort("residual", self._r_state)
        self.DeclareVectorOutputPort(
            "window_sigma", 1, lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._bias_state).value()[
                    self._bias_at["sigma_w"]:self._bias_at["sigma_w"] + 1]),
            prerequisites_of_calc={
                self.discrete_state_ticket(self._bias_state)})

    @property
    def params(self) -> SupportParams:
        return self._params

    def _model(self, x):
        """(M, g, D v, blkdiag(J), C^T v) of support.py eq. (1) at state x
        (g = -tau_g, Drake's gravity torque with the equation's sign), from
        the ArmModel (the terms PadWrenchObserver's observer uses too)."""
        terms = self._arm_model.terms(x)
        return (terms.M, -terms.gravity, self._damping * x[self._n:],
                terms.J_blk, self._arm_model.coriolis_transpose(x))

    def _update(self, context, discrete_state):
        p = self._params
        x = self._x_in.Eval(context)
        tau = self._tau_in.Eval(context)
        n = self._n
        M, g, dv, J, ct = self._model(x)
        mom = M @ x[n:]
        ds = context.get_discrete_state
        if ds(self._started_state).value()[0] < 0.5:
            p0, r, integral = mom, np.zeros(n), np.zeros(n)
            discrete_state.set_value(self._p0_state, p0)
            discrete_state.set_value(self._started_state, [1.0])
        else:
            p0 = ds(self._p0_state).value()
            r, integral = support.observer_step(
                ds(self._r_state).value(), ds(self._int_state).value(), mom,
                p0, tau, dv, ct, g, p.observer_gain, p.period)
        bias = ds(self._bias_state).value().copy()
        S, s_obs, sigma_obs, sigma_w = self._bias_aware_support(
            context, x, J, r, bias)
        discrete_state.set_value(self._bias_state, bias)
        grabs = self._grabs_in.Eval(context)
        valid = self._valid_in.Eval(context)[0] > 0.5
        z_m = (0.5 * (grabs[2] + grabs[5]) - self._xd_in.Eval(context)[2]
               if valid else np.nan)
        z_ref, count = ds(self._zref_state).value()
        s_m = (support.mocap_share(z_m, z_ref, p.stiffness_z, p.weight)
               if np.isfinite(z_m) and count >= MIN_REFERENCE else np.nan)
        z_ref, count = support.update_reference(z_ref, int(count), z_m,
                                                s_obs)
        discrete_state.set_value(self._zref_state, [z_ref, float(count)])
        share = support.fuse_shares(s_obs, sigma_obs, s_m, p.sigma_mocap)
        w = self._window
        w.set_state(ds(self._window_state).value())
        w.update([share], True)
        if self._learning(context) and w.full and \
                bias[self._bias_at["count"]] >= w.params.window:
            bias[self._bias_at["var_w"]] = observer_bias.mean_step(
                bias[self._bias_at["var_w"]], w.mean_vector[0] ** 2,
                bias[self._bias_at["count"]] - w.params.window,
                p.bias_max_count)[0]
            discrete_state.set_value(self._bias_state, bias)
        prob = float(support.share_probability(
            w.mean_vector[0], w.full, p.fraction, sigma_w))
        discrete_state.set_value(self._r_state, r)
        discrete_state.set_value(self._int_state, integral)
        discrete_state.set_value(self._window_state, w.get_state())
        discrete_state.set_value(self._out_state,
                                 [S, s_obs, s_m, share, prob])
        if self._regressor is not None:
            discrete_state.set_value(
                self._tick_state, ds(self._tick_state).value() + 1.0)


    def _learning(self, context) -> bool:
        """Whether this tick's residual is bias alone (module doc)."""
        p = self._params
        t = context.get_time()
        return (self._learns and t >= 5.0 / p.observer_gain
                and t < p.bias_learning_until_s - 1e-9)

    def _bias_aware_support(self, context, x, J, r, bias):
        """(S, s_obs, sigma_observer, sigma_w) at this tick from the
        residual r; `bias` (the state group, a copy) is updated in place."""
        p, at, n = self._params, self._bias_at, self._n
        if not self._learns:
            S = support.pad_support(J, r)
            return S, S / p.weight, p.sigma_observer, p.window_sigma
        if self._learning(context):
            count = bias[at["count"]]
            bias[at["b"]], _ = observer_bias.mean_step(
                bias[at["b"]], r, count, p.bias_max_count)
            bias[at["q"]], count = observer_bias.mean_step(
                bias[at["q"]], x[:n], count, p.bias_max_count)
            bias[at["count"]] = count
            s_free = support.pad_support(J, r - bias[at["b"]]) / p.weight
            bias[at["var_s"]] = observer_bias.mean_step(
                bias[at["var_s"]], s_free ** 2, count - 1,
                p.bias_max_count)[0]
        elif self._regressor is not None and bias[at["count"]] > 0:
            tick = int(context.get_discrete_state(
                self._tick_state).value()[0])
            if tick % p.spread_period == 0:
                Y = self._regressor.regressor(x[:n])
                Y_c = self._regressor.regressor(bias[at["q"]])
                bias[at["sigma_S"]] = observer_bias.support_bias_std(
                    observer_bias.support_row(J), Y, Y_c, self._cov)
        S = support.pad_support(J, r - bias[at["b"]])
        sigma_obs = float(np.sqrt(p.sigma_observer ** 2 + bias[at["var_s"]]))
        sigma_w = float(np.sqrt(p.window_sigma ** 2 + bias[at["var_w"]]
                                + (bias[at["sigma_S"]] / p.weight) ** 2))
        bias[at["sigma_w"]] = sigma_w
        return S, S / p.weight, sigma_obs, sigma_w


def joint_damping(plant) -> np.ndarray:
    """D (n): each one-velocity joint's default damping, N m s/rad."""
    damping = np.zeros(plant.num_velocities())
    for j in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(j))
        if joint.num_velocities() == 1:
            damping[joint.velocity_start()] = joint.default_damping()
    return damping
