"""The virtual object of eqs. (14)-(16) (numerics) and its mocap filter."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from drake_handover.planning.object_filter import ObjectFilter
from drake_handover.planning.virtual_object_dynamics import (
    GammaFunction, VirtualObject, VirtualObjectParams, grab_offsets)

DT = 0.001
X_IC = np.array([0.7, 0.0, 1.0])
OFFSETS = np.array([[0.0, 0.205, 0.0], [0.0, -0.205, 0.0]])


def simulate(params, object_path, T=4.0, hold_arm=None, x0=None):
    """Ideal arms: each pad realises its eq. (16) reference exactly.
    hold_arm: index of an arm whose pad is held still.  Returns the times,
    the virtual object's positions, gammas and pad positions."""
    vo = VirtualObject(params, X_IC)
    start = object_path(0.0)[0] if x0 is None else x0
    vo.reset(X_IC if x0 is None else x0)
    pads = np.array([vo.grab_point(o) for o in OFFSETS])
    vels = np.zeros((2, 3))
    ts, xs, gs, ps = [], [], [], []
    for k in range(int(round(T / DT))):
        t = k * DT
        xe, xe_d, xe_dd = object_path(t)
        vo.step(DT, xe, xe_d, xe_dd, OFFSETS, pads, vels)
        for i in range(2):
            if i == hold_arm:
                vels[i] = 0.0
                continue
            _, _, acc = vo.arm_reference(OFFSETS[i], pads[i], vels[i])
            vels[i] = vels[i] + DT * acc
            pads[i] = pads[i] + DT * vels[i]
        ts.append(t + DT)
        xs.append(vo.position)
        gs.append(vo.gamma)
        ps.append(pads.copy())
    del start
    return np.array(ts), np.array(xs), np.array(gs), np.array(ps)


def still(p):
    p = np.asarray(p, float)
    return lambda t: (p, np.zeros(3), np.zeros(3))


def test_fixed_gamma_converges_to_gamma_xe_exponentially():
    gamma = 0.6
    params = VirtualObjectParams(gamma=GammaFunction("constant", value=gamma))
    xe = X_IC + np.array([0.5, 0.1, -0.2])
    t, x, g, _ = simulate(params, still(xe), T=4.0)
    assert_allclose(g, gamma)
    target = X_IC + gamma * (xe - X_IC)
    err = np.linalg.norm(x - target, axis=1)
    # a1 = 16, a2 = 8: critically damped at w = 4/s; e ~ (1 + 4t) e^(-4t).
    assert err[-1] < 1e-5 * err[0]
    # Exponential: the log-error falls at least ~3/s over the tail.
    i1, i2 = np.searchsorted(t, [1.5, 3.5])
    rate = (np.log(err[i1]) - np.log(err[i2])) / (t[i2] - t[i1])
    assert rate > 3.0
    # ... and not toward the real object.
    assert np.linalg.norm(x[-1] - xe) > 0.1


def test_fixed_gamma_tracks_a_moving_object():
    """With gamma fixed, x^v - gamma x^e -> 0 also for a moving object (the
    feed-forward ydd term of (14)).  Without coupling exactly; with it, the
    arms' (here: one-step, 0.4 mm) lag slows the virtual object a little."""
    gamma = 0.8
    params = VirtualObjectParams(gamma=GammaFunction("constant", value=gamma),
                                 coupling=0.0)
    w = 1.5

    def path(t):
        a = np.array([0.3, 0.1, 0.05])
        return (X_IC + a * np.sin(w * t), a * w * np.cos(w * t),
                -a * w * w * np.sin(w * t))

    t, x, _, _ = simulate(params, path, T=5.0)
    target = np.array([X_IC + gamma * (path(ti)[0] - X_IC) for ti in t])
    err = np.linalg.norm(x - target, axis=1)
    assert err[-1000:].max() < 2e-4
    coupled = VirtualObjectParams(gamma=GammaFunction("constant", value=gamma))
    t, x, _, _ = simulate(coupled, path, T=5.0)
    err_coupled = np.linalg.norm(x - target, axis=1)
    assert 2e-4 < err_coupled[-1000:].max() < 1e-2


def test_gamma_to_one_meets_the_object():
    """An object that comes to rest at the intercept point: gamma -> 1, and
    the virtual object (and both pads) end on the real object."""
    params = VirtualObjectParams(gamma=GammaFunction("exp", gain=0.1))

    def path(t):
        # min-jerk from 1.2 m out to the intercept point in 2 s.
        s = min(t / 2.0, 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        pd = (30 * s**2 - 60 * s**3 + 30 * s**4) / 2.0 if t < 2 else 0.0
        pdd = (60 * s - 180 * s**2 + 120 * s**3) / 4.0 if t < 2 else 0.0
        d = np.array([1.2, 0.0, 0.0])
        return X_IC + d * (1 - p), -d * pd, -d * pdd

    t, x, g, pads = simulate(params, path, T=5.0)
    assert g[0] < 0.9 and g[-1] == pytest.approx(1.0, abs=1e-9)
    assert np.all(np.diff(g) >= -1e-12)          # grows as it nears x_IC
    assert_allclose(x[-1], X_IC, atol=1e-4)
    assert_allclose(pads[-1], X_IC + OFFSETS, atol=1e-4)


def test_authors_gamma_stops_short_of_a_far_object():
    """gamma = exp(-0.1 r^2) < 1 for an object resting off the intercept
    point: the virtual object converges to gamma x^e, not to x^e."""
    params = VirtualObjectParams(gamma=GammaFunction("exp", gain=0.1))
    xe = X_IC + np.array([1.0, 0.0, 0.0])
    _, x, g, _ = simulate(params, still(xe), T=4.0)
    assert g[-1] == pytest.approx(np.exp(-0.1), rel=1e-9)
    assert_allclose(x[-1], X_IC + np.exp(-0.1) * (xe - X_IC), atol=1e-4)


def test_held_back_arm_slows_the_virtual_object():
    params = VirtualObjectParams(gamma=GammaFunction("constant", value=1.0))
    x0 = X_IC + np.array([0.4, 0.0, 0.0])
    xe = X_IC
    _, x_free, _, p_free = simulate(params, still(xe), T=1.0, x0=x0)
    _, x_held, _, p_held = simulate(params, still(xe), T=1.0, x0=x0,
                                    hold_arm=1)
    travel_free = np.linalg.norm(x_free - x0, axis=1)
    travel_held = np.linalg.norm(x_held - x0, axis=1)
    # The held arm pulls the virtual object back: it travels much less,
    # and the free arm (tracking the same object) is slowed with it.
    assert travel_held[-1] < 0.5 * travel_free[-1]
    assert np.all(travel_held[100:] < travel_free[100:])
    free_arm_free = np.linalg.norm(p_free[-1, 0] - p_free[0, 0])
    free_arm_held = np.linalg.norm(p_held[-1, 0] - p_held[0, 0])
    assert free_arm_held < 0.5 * free_arm_free
    # With no coupling (c = 0) holding an arm changes nothing.
    nc = VirtualObjectParams(gamma=GammaFunction("constant", value=1.0),
                             coupling=0.0)
    _, a, _, _ = simulate(nc, still(xe), T=1.0, x0=x0)
    _, b, _, _ = simulate(nc, still(xe), T=1.0, x0=x0, hold_arm=1)
    assert_allclose(a, b, atol=1e-12)


def test_both_arms_arrive_together():
    params = VirtualObjectParams(gamma=GammaFunction("exp", gain=3.0))
    xe = X_IC + np.array([0.05, 0.0, 0.0])
    vo0 = X_IC + np.array([-0.3, 0.0, -0.2])
    t, x, _, pads = simulate(params, still(xe), T=3.0, x0=vo0)
    goal = x[-1] + OFFSETS
    d = np.linalg.norm(pads - goal[None], axis=2)     # (T, 2)
    arrive = [t[np.argmax(d[:, i] < 0.01)] for i in range(2)]
    assert abs(arrive[0] - arrive[1]) < 0.01


def test_gamma_derivatives_match_finite_differences():
    for gf in (GammaFunction("exp", gain=0.7),
               GammaFunction("rational", gain=2.0),
               GammaFunction("tanh", gain=40.0),
               GammaFunction("saturating", gain=4.0),
               GammaFunction("saturating", gain=4.0, power=4.0)):
        def r(t):
            return np.array([0.5 * np.cos(t), 0.3 * t, 0.2 * t * t])

        def rd(t):
            return np.array([-0.5 * np.sin(t), 0.3, 0.4 * t])

        def rdd(t):
            return np.array([-0.5 * np.cos(t), 0.0, 0.4])

        t, h = 0.7, 1e-5
        g, gd, gdd = gf(r(t), rd(t), rdd(t))
        gp, gpd, _ = gf(r(t + h), rd(t + h), rdd(t + h))
        gm, gmd, _ = gf(r(t - h), rd(t - h), rdd(t - h))
        assert 0 < g <= 1
        assert gd == pytest.approx((gp - gm) / (2 * h), rel=1e-6)
        assert gdd == pytest.approx((gpd - gmd) / (2 * h), rel=1e-5)


def test_saturating_gamma_waits_at_most_d_out_yet_reaches_the_box():
    """gamma r rises monotonically to D = 1/sqrt(k) (the virtual object
    never goes out to meet the box and then reverses), while gamma ~ 1 a
    little inside D (it sits on a box at rest anywhere in the region)."""
    D = 0.08
    gf = GammaFunction("saturating", gain=1.0 / D**2)
    rho = np.linspace(0.0, 1.5, 3001)
    g = np.array([gf(np.array([p, 0.0, 0.0]))[0] for p in rho])
    f = g * rho
    assert np.all(np.diff(f) > 0)
    assert f[-1] < D and f[-1] > 0.99 * D
    assert np.all(g[rho <= 0.75 * D] > 0.97)
    # The authors' exp is not monotonic: it goes out to meet the box.
    ge = np.array([GammaFunction("exp", gain=12.0)(np.array([p, 0, 0]))[0]
                   for p in rho])
    assert np.any(np.diff(ge * rho) < 0)


def test_bad_parameters_name_themselves():
    with pytest.raises(ValueError, match="gamma kind"):
        GammaFunction("cubic")
    with pytest.raises(ValueError, match="gamma power"):
        GammaFunction("saturating", power=2.0)
    with pytest.raises(ValueError, match="a1"):
        VirtualObjectParams(a1=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="coupling"):
        VirtualObjectParams(coupling=-1.0)


def test_grab_offsets_follow_the_measured_axis():
    g = np.array([[1.0, 0.2, 1.0], [1.0, -0.2, 1.0]])
    off, axis = grab_offsets(g, 0.2, 0.005)
    assert_allclose(axis, [0, 1, 0])
    assert_allclose(off, [[0, 0.205, 0], [0, -0.205, 0]])


def test_object_filter_smooths_noise_and_holds_through_dropouts():
    rng = np.random.default_rng(2)
    f = ObjectFilter(noise_std=0.002, jerk_std=20.0)
    v = np.array([0.3, 0.0, 0.0])
    period = 1.0 / 240.0
    errs = []
    t = 0.0
    for k in range(720):                      # 3 s at 240 Hz
        t = k * period
        f.predict(period if k else 0.0)
        f.update(v * t + rng.normal(0, 0.002, 3))
        if k > 240:
            errs.append(np.linalg.norm(f.position - v * t))
    assert np.sqrt(np.mean(np.square(errs))) < 0.002   # below raw noise
    assert_allclose(f.velocity, v, atol=0.05)
    # A 0.5 s dropout: no jump, the estimate coasts and then holds.
    before = f.position
    steps = []
    for k in range(120):
        f.predict(period)
        f.update(np.full(3, np.nan))
        steps.append(f.position)
    steps = np.array(steps)
    assert np.max(np.linalg.norm(np.diff(steps, axis=0), axis=1)) < 0.002
    assert np.linalg.norm(steps[-1] - before) < 0.3 * 0.5
    # A wild sample is rejected by the gate.
    g = ObjectFilter(noise_std=0.002, gate=5.0)
    for k in range(50):
        g.predict(period)
        g.update(np.zeros(3) + rng.normal(0, 0.002, 3))
    g.predict(period)
    assert not g.update(np.array([0.5, 0.0, 0.0]))
    assert np.linalg.norm(g.position) < 0.01


# ---------------------------------------------------------------------------
# The planner LeafSystem (systems/virtual_object.py).
# ---------------------------------------------------------------------------

def _planner_and_context():
    from drake_handover.scenario import Scenario
    from drake_handover.systems.virtual_object import make_planner
    from drake_handover.scene.plant import make_arms_plant
    scenario = Scenario(kind="reach")
    scenario.planner.gamma_gain = 4.0
    arms = make_arms_plant(scenario)
    planner = make_planner(arms, scenario)
    ctx = planner.CreateDefaultContext()
    x_arms = np.concatenate([arms.q0, np.zeros(14)])
    planner.GetInputPort("robot_state").FixValue(ctx, x_arms)
    return planner, ctx, scenario


def _advance(planner, ctx, k):
    """Apply the periodic update k times (1 ms each)."""
    for _ in range(k):
        xn = planner.EvalUniquePeriodicDiscreteUpdate(ctx)
        ctx.SetDiscreteState(xn)
        ctx.SetTime(ctx.get_time() + 0.001)


def test_planner_holds_the_pads_until_the_mocap_sees_the_box():
    planner, ctx, _ = _planner_and_context()
    planner.ExecuteInitializationEvents(ctx)
    start = np.array(planner.GetOutputPort("desired_pad_positions").Eval(ctx))
    planner.GetInputPort("grab_points").FixValue(ctx, np.full(6, 9.0))
    planner.GetInputPort("valid").FixValue(ctx, [0.0, 0.0])
    _advance(planner, ctx, 50)
    assert_allclose(planner.GetOutputPort("desired_pad_positions").Eval(ctx),
                    start, atol=1e-12)


def test_planner_rides_through_a_mocap_dropout_without_a_jump():
    planner, ctx, scenario = _planner_and_context()
    planner.ExecuteInitializationEvents(ctx)
    rng = np.random.default_rng(0)
    box = np.array([0.62, 0.0, 0.72])
    half = np.array([0.0, 0.2, 0.0])
    grab = planner.GetInputPort("grab_points")
    valid = planner.GetInputPort("valid")

    def sample():
        g = np.concatenate([box + half, box - half])
        return g + rng.normal(0, scenario.mocap.noise_std, 6)

    outs = []
    for k in range(1500):                         # 1.5 s, mocap at ~250 Hz
        if k % 4 == 0:
            grab.FixValue(ctx, sample())
        valid.FixValue(ctx, [1.0, 1.0])
        _advance(planner, ctx, 1)
        outs.append(np.array(planner.GetOutputPort(
            "desired_pad_positions").Eval(ctx)))
    before = outs[-1]
    # The pads' goals sit at the grab points pushed out by the standoff.
    target = np.concatenate([box + half + [0, scenario.planner.standoff, 0],
                             box - half - [0, scenario.planner.standoff, 0]])
    # (ideal arms are not simulated here: the coupling keeps the virtual
    # object near the still pads, so only check it moved toward the box)
    assert np.linalg.norm(before - target) < np.linalg.norm(outs[0] - target)
    # A 0.3 s dropout whose held output is garbage: no jump.
    grab.FixValue(ctx, np.full(6, 5.0))
    valid.FixValue(ctx, [0.0, 0.0])
    drop = []
    for k in range(300):
        _advance(planner, ctx, 1)
        drop.append(np.array(planner.GetOutputPort(
            "desired_pad_positions").Eval(ctx)))
    steps = np.linalg.norm(np.diff(np.array([before] + drop), axis=0), axis=1)
    assert steps.max() < 2e-3                     # < 2 mm per 1 ms step
    assert np.all(np.abs(np.array(drop)) < 2.0)   # never near the garbage
    est = planner.GetOutputPort("object_estimate").Eval(ctx)
    assert np.linalg.norm(np.asarray(est[:3]) - box) < 0.02


def test_a_disabled_planner_holds_its_state_and_resumes_when_enabled():
    planner, ctx, scenario = _planner_and_context()
    planner.ExecuteInitializationEvents(ctx)
    box = np.array([0.62, 0.0, 0.72])
    half = np.array([0.0, 0.2, 0.0])
    planner.GetInputPort("grab_points").FixValue(
        ctx, np.concatenate([box + half, box - half]))
    planner.GetInputPort("valid").FixValue(ctx, [1.0, 1.0])
    enabled = planner.GetInputPort("enabled")
    enabled.FixValue(ctx, [1.0])
    _advance(planner, ctx, 20)
    held = ctx.get_discrete_state().Clone()
    enabled.FixValue(ctx, [0.0])
    _advance(planner, ctx, 20)
    for i in range(held.num_groups()):
        assert_allclose(ctx.get_discrete_state(i).get_value(),
                        held.get_vector(i).get_value(), atol=0)
    vo = planner.GetOutputPort("virtual_object")
    before = np.array(vo.Eval(ctx))
    enabled.FixValue(ctx, [1.0])
    _advance(planner, ctx, 1)
    assert not np.array_equal(vo.Eval(ctx), before)     # it moves on


def test_tanh_gamma_keeps_the_virtual_object_from_reversing():
    """gamma ||r|| grows monotonically with ||r|| for tanh (the virtual
    object only ever retreats with an approaching object), not for exp."""
    r = np.linspace(0.001, 1.5, 400)
    tanh = GammaFunction("tanh", gain=44.0)
    expo = GammaFunction("exp", gain=12.0)
    reach_t = [tanh(np.array([x, 0, 0]))[0] * x for x in r]
    reach_e = [expo(np.array([x, 0, 0]))[0] * x for x in r]
    assert np.all(np.diff(reach_t) > 0)
    assert max(reach_t) < 1 / np.sqrt(44.0)
    assert np.any(np.diff(reach_e) < 0)
    g = [tanh(np.array([x, 0, 0]))[0] for x in r]
    assert np.all(np.diff(g) < 0) and g[0] == pytest.approx(1.0, abs=1e-4)
