"""GravityRegressor and observer_bias eq. (2)-(3) against Drake's own
gravity on links with other masses and centres of mass."""

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.multibody.tree import RotationalInertia, SpatialInertia

from drake_handover.control import observer_bias
from drake_handover.scenario import load_scenario
from drake_handover.scene.plant import make_arms_plant
from drake_handover.systems.gravity_regressor import GravityRegressor


@pytest.fixture(scope="module")
def arms():
    return make_arms_plant(load_scenario("scenarios/takeback.yaml"))


def _perturbed_gravity(arms, reg, q, dm, dc):
    """Drake's gravity torque with each link's mass + dm_i and centre of
    mass + dc_i, and (dm_i, dh_i) per link."""
    plant = arms.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    dpi = []
    for body, m_add, c_add in zip(reg._bodies, dm, dc):
        m, c = body.default_mass(), body.default_com()
        m2, c2 = m + m_add, c + c_add
        body.SetSpatialInertiaInBodyFrame(
            ctx, SpatialInertia.MakeFromCentralInertia(
                m2, c2, RotationalInertia(0.01, 0.01, 0.01)))
        dpi += [m2 - m, *(m2 * c2 - m * c)]
    return plant.CalcGravityGeneralizedForces(ctx), np.array(dpi)


def test_the_regressor_is_the_gravity_error_of_other_links(arms):
    reg = GravityRegressor(arms)
    rng = np.random.default_rng(0)
    q = arms.q0 + 0.3 * rng.standard_normal(14)
    L = reg.num_links
    dm = 0.1 * rng.uniform(-1.0, 1.0, L)
    dc = 0.02 * rng.standard_normal((L, 3))
    g_true, dpi = _perturbed_gravity(arms, reg, q, dm, dc)
    ctx = arms.plant.CreateDefaultContext()
    arms.plant.SetPositions(ctx, q)
    g_model = arms.plant.CalcGravityGeneralizedForces(ctx)
    # The residual's bias: the true links' gravity less the model's.
    npt.assert_allclose(reg.regressor(q) @ dpi, g_true - g_model, atol=1e-9)


def test_the_spread_is_zero_where_learned_and_grows_away(arms):
    reg = GravityRegressor(arms)
    cov = reg.covariance(0.1, 0.01)
    q = arms.q0.copy()
    Y0 = reg.regressor(q)
    a = np.zeros(14)
    a[1] = a[8] = 1.0
    assert observer_bias.support_bias_std(a, Y0, Y0, cov) == 0.0
    small = observer_bias.support_bias_std(a, reg.regressor(q + 0.01), Y0,
                                           cov)
    large = observer_bias.support_bias_std(a, reg.regressor(q + 0.2), Y0,
                                           cov)
    assert 0.0 < small < large


def test_the_covariance_matches_sampled_link_errors():
    masses, coms = [2.0, 1.0], [[0.0, 0.1, 0.0], [0.05, 0.0, 0.02]]
    cov = observer_bias.parameter_covariance(masses, coms, 0.1, 0.01)
    rng = np.random.default_rng(1)
    samples = []
    for _ in range(20000):
        row = []
        for m, c in zip(masses, np.asarray(coms)):
            m2 = m * (1 + 0.1 * rng.standard_normal())
            c2 = c + 0.01 * rng.standard_normal(3)
            row += [m2 - m, *(m2 * c2 - m * c)]
        samples.append(row)
    npt.assert_allclose(np.cov(np.array(samples).T), cov, atol=3e-4)


def test_the_running_mean_learns_a_bias_under_noise():
    rng = np.random.default_rng(2)
    b, n = np.zeros(3), 0
    for _ in range(2000):
        b, n = observer_bias.mean_step(b, [1.0, -2.0, 0.5]
                                       + rng.standard_normal(3), n, 500)
    npt.assert_allclose(b, [1.0, -2.0, 0.5], atol=0.2)
    assert n == 500
