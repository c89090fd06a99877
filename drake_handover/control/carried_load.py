"""The load the robots carry, measured: numerics only.

The contact controller starts from a prior of the box's mass
(`grasp.object_mass`); the box a person hands over may weigh anything
from a few hundred grams to what the arms can lift.  The robots have no
force sensor: the load is the momentum observer's (support.py eq. (1),
`PadWrenchObserver`): the pads' wrenches on the box that explain the arms'
external joint torque, from the encoders and the commanded torque.  Their
vertical sum S = f_1,z + f_2,z is what the robots hold up.

1. **The carried mass.**  A box at rest in the pads, or moving as the
   controller wants it (vertical acceleration a_z, the desired one), needs
   S = m (g + a_z) from the pads alone, so

       m_meas = S / (g + a_z)                                            (1)

   and the estimate the controller uses is m_meas through a first-order
   low-pass of time constant tau_m,

       m_hat <- m_hat + (h / tau_m) (m_meas - m_hat),   clipped to [0, m_max]  (2)

   While a person still holds the box, (1) is the share the robots carry,
   not the box's mass; fed back as the controller's object mass (the
   weight its law compensates, eq. (26)'s H_aug, and the QP's model case)
   it is an integral action on the height error: S = m_hat g + K_z (z_d -
   z) + ..., so m_hat moves until the box is where the controller wants it.
   Then the lift raises the box, whatever its mass, by the lift's height
   against the person's hand; and once the person lets go, (2) converges to
   the box's mass.  The window of (2): from the switch to contact until
   the estimate has converged after the release (`converged`); then m_hat
   is held for the carry and the placing (a box pressed onto the table
   would otherwise read as a lighter one, and the integral would push it
   into the table).

2. **The person has let go** (`release_test`).  A hand that holds the box
   is a spring: lifting the box by dz raises the robots' load by about
   k_hand dz (k_hand: the hand's stiffness, ~10^3 N/m).  A box the robots
   carry alone weighs the same at any height.  So while the controller's
   reference rises, the load stiffness

       k_load = (S_s(t) - S_s(t - T_w)) / (z(t) - z(t - T_w)),
       S_s = S - m_hat a_z  (the static part)                            (3)

   (z: the box's height, the pads' midpoint from the encoders) over a
   window T_w in which the box rose by at least dz_min tells the two
   apart: the person has let go when k_load <= k_free for `confirm_s`
   consecutive samples.  It is decided only while the reference rises
   (the lift): a box at rest says nothing about who holds it (the person's
   sway moves the box against the robots' impedance, which reads as a
   negative stiffness).  The box's own height, not the reference's: the
   hand's spring acts on where the box is, and the box lags the
   reference (the integral (2) lifts it).  Right after the release the integral (2) still
   catches up the weight the person held (a transient of ~3 tau_m that
   reads as a stiffness); the test passes once it has.

3. **The carry capacity** (`payload_capacity`): the largest mass whose
   static load the arms can hold at a posture within their joint torque
   limits (the pads share the weight and squeeze it by friction), and
   that the QP's squeeze can hold by friction within grasp.max_normal_force.

Layer: numerics (numpy; `contact_law.GRAVITY`).
"""

from __future__ import annotations

import math

import numpy as np

from drake_handover.control.contact_law import GRAVITY

#: g, m/s^2 (the models' gravity, contact_law.GRAVITY = (0, 0, -g)).
G = -float(GRAVITY[2])


def measured_mass(support: float, accel_z: float) -> float:
    """m_meas of eq. (1): the vertical support S (N) over g + a_z; NaN for
    a non-finite S (no observation)."""
    return support / (G + accel_z)


def mass_step(m_hat: float, m_meas: float, h: float, tau: float,
              m_max: float) -> float:
    """m_hat after one period h, eq. (2); a non-finite m_meas leaves it."""
    if not math.isfinite(m_meas):
        return m_hat
    m = m_hat + (h / tau) * (m_meas - m_hat)
    return min(max(m, 0.0), m_max)


def release_test(dS: float, dz: float, k_free: float,
                 dz_min: float) -> bool | None:
    """Eq. (3) on one window: None (no decision: the reference rose less
    than dz_min, or no observation), True (the load does not follow the
    lift: k_load <= k_free), False (it does: someone holds the box)."""
    if not (math.isfinite(dS) and math.isfinite(dz)) or dz < dz_min:
        return None
    return bool(dS <= k_free * dz)


def converged(m_fast: float, m_hat: float, rel_tol: float,
              abs_tol: float) -> bool:
    """The estimate (2) has caught up with the measurement: the faster
    low-pass m_fast of (1) within rel_tol m_hat + abs_tol of it."""
    return abs(m_fast - m_hat) <= rel_tol * abs(m_hat) + abs_tol


def squeeze_capacity(mu: float, max_normal_force: float) -> float:
    """The most mass two pads hold by friction mu, each squeezing at most
    max_normal_force: 2 mu f_max / g, kg."""
    return 2.0 * mu * max_normal_force / G


def payload_capacity(gravity_torque: np.ndarray, jacobians, normals,
                     effort_limits: np.ndarray, mu: float,
                     max_normal_force: float) -> float:
    """The largest box mass m (kg) the arms hold statically at a posture:
    each pad i exerts on the box f_i = (m g / 2) up + N n_i, N = m g / (2
    mu) (the least squeeze holding half the weight by friction mu; n_i the
    pad's normal into the box), which takes the joint torques
    tau = -tau_g + sum_i J_i^T f_i (tau_g: the arms' gravity torque,
    Drake's sign; J_i (3 x n) the pads' translational Jacobians); every
    |tau_j| <= effort_limits_j, and N <= max_normal_force.  tau is affine
    in m, tau = a + m b: per joint the bound where a + m b meets the
    limit."""
    a = -np.asarray(gravity_torque, float)
    b = np.zeros_like(a)
    up = np.array([0.0, 0.0, 1.0])
    for J, n in zip(jacobians, normals):
        f_per_kg = G * (0.5 * up + np.asarray(n, float) / (2.0 * mu))
        b += np.asarray(J, float).T @ f_per_kg
    lim = np.asarray(effort_limits, float)
    m_max = squeeze_capacity(mu, max_normal_force)
    for aj, bj, lj in zip(a, b, lim):
        if abs(aj) > lj:
            return 0.0
        if bj > 0.0:
            m_max = min(m_max, (lj - aj) / bj)
        elif bj < 0.0:
            m_max = min(m_max, (-lj - aj) / bj)
    return float(max(m_max, 0.0))
