"""Body profile: tangent spherical tip, power-law nose, frustum, cylinder; analytic references."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import optimize

from prahv_jax import GeometryParams, PrahvInputError, body_reference, constants, nose_shape, profile_radius
from prahv_jax._geometry._parameters import validate_params
from prahv_jax._geometry._profile import profile_stations
from tests.helpers import assert_allclose

_nose = jax.jit(lambda n, L1: nose_shape(GeometryParams(n=n, L1=L1)))


def test_defaults_reproduce_table1():
    p = GeometryParams()
    assert (p.L1, p.L2, p.L3, p.Rn) == (0.8856, 3.5712, 7.2, 0.0136)
    assert_allclose([p.R1, p.R2], [0.486 / 2, 0.9806 / 2], rtol=1e-15)
    assert p.n == 0.75 and p.fin_layout == "+"


def _scipy_nose(n, R1=constants.PAPER_R1_M, Rn=constants.PAPER_RN_M, L1=constants.PAPER_L1_M):
    """Independent solve: apex x0 and tangency xi from the two geometric conditions, with fsolve."""

    def conditions(z):
        x0, log_xi = z
        xi = np.exp(log_xi)
        lp = L1 - x0
        r = R1 * (xi / lp) ** n
        slope = n * r / xi
        return [r * np.sqrt(1 + slope**2) - Rn, x0 + xi + r * slope - Rn]

    x0, log_xi = optimize.fsolve(conditions, [-0.005, np.log(0.01)], xtol=1e-12)
    return x0, np.exp(log_xi)


@pytest.mark.parametrize("n", [0.6, 0.69, 0.75, 0.9, 1.0])
def test_nose_shape_matches_independent_solve(n):
    s = _nose(n, constants.PAPER_L1_M)
    x0, xi = _scipy_nose(n)
    assert_allclose(s.x0, x0, rtol=1e-9)
    assert_allclose(s.xi_t, xi, rtol=1e-9)


@settings(max_examples=15, deadline=None)
@given(n=st.floats(0.55, 1.0), L1=st.floats(0.6, 1.2))
def test_tip_sphere_is_tangent_and_tip_at_origin(n, L1):
    p = GeometryParams(n=n, L1=L1)
    s = _nose(n, L1)
    # sphere front at x = 0, centre on the axis at Rn
    assert_allclose(s.x_c, p.Rn, rtol=1e-12)
    # the tangency point lies on the sphere and on the power law ...
    assert_allclose(np.hypot(s.x_t - s.x_c, s.r_t), p.Rn, rtol=1e-12)
    assert_allclose(s.r_t, p.R1 * ((s.x_t - s.x0) / (L1 - s.x0)) ** n, rtol=1e-12)
    # ... with the same slope: sphere slope -(x - x_c)/r equals the power-law slope
    assert_allclose(-(s.x_t - s.x_c) / s.r_t, s.slope_t, rtol=1e-10)
    assert 0.0 < float(s.x_t) < L1 and float(s.x0) <= 0.0


def test_profile_values_and_continuity():
    p = GeometryParams()
    s = nose_shape(p)
    r = jax.jit(lambda x: profile_radius(p, x))
    assert_allclose(r(jnp.array([0.0, p.L1, p.L2, 5.0, p.L3])), [0.0, p.R1, p.R2, p.R2, p.R2], rtol=1e-12, atol=1e-15)
    for xj in (float(s.x_t), p.L1, p.L2):
        eps = 1e-9
        assert_allclose(r(xj - eps), r(xj + eps), rtol=1e-7)
    assert_allclose(r(jnp.array([-1.0, 7.3])), [0.0, 0.0])


def test_profile_gradients_finite_everywhere():
    p = GeometryParams()
    x = jnp.concatenate([jnp.array([0.0, 1e-12, float(nose_shape(p).x_t), p.L1, p.L2, p.L3]), jnp.linspace(0, 7.2, 50)])
    dr_dx = jax.jit(jax.vmap(jax.grad(lambda xx: profile_radius(p, xx))))(x)
    assert np.all(np.isfinite(dr_dx))
    dr_dp = jax.jit(jax.jacfwd(lambda q: profile_radius(q, x)))(p)
    for leaf in jax.tree_util.tree_leaves(dr_dp):
        assert np.all(np.isfinite(leaf))


def _gauss(f, a, b, n_panels=400, order=10, grade=1.0):
    """Composite Gauss-Legendre of a vectorised f on [a, b], panels graded towards a."""
    nodes, weights = np.polynomial.legendre.leggauss(order)
    t = np.linspace(0.0, 1.0, n_panels + 1) ** grade
    edges = a + (b - a) * t
    h = 0.5 * np.diff(edges)
    m = 0.5 * (edges[1:] + edges[:-1])
    x = (m[:, None] + h[:, None] * nodes).ravel()
    w = (h[:, None] * weights).ravel()
    return float(np.sum(w * np.asarray(f(jnp.asarray(x)))))


@pytest.mark.parametrize("n", [0.69, 0.75, 1.0])
def test_body_reference_against_quadrature_of_profile(n):
    """Closed-form volume and quadrature area vs an independent quadrature of r(x) itself."""
    p = GeometryParams(n=n)
    s = nose_shape(p)
    r = jax.jit(lambda x: profile_radius(p, x))
    dr = jax.jit(jax.vmap(jax.grad(lambda x: profile_radius(p, x))))
    ds = lambda x: 2 * np.pi * r(x) * jnp.sqrt(1 + dr(x) ** 2)  # noqa: E731
    dv = lambda x: np.pi * r(x) ** 2  # noqa: E731
    pieces = [(0.0, float(s.x_t), 1.0), (float(s.x_t), p.L1, 3.0), (p.L1, p.L2, 1.0), (p.L2, p.L3, 1.0)]
    vol = sum(_gauss(dv, a, b, grade=g) for a, b, g in pieces)
    area = sum(_gauss(ds, a, b, grade=g) for a, b, g in pieces)
    ref = body_reference(p)
    assert_allclose(ref.volume, vol, rtol=1e-11)
    assert_allclose(ref.lateral_area, area, rtol=1e-9)
    assert_allclose(ref.base_area, np.pi * p.R2**2, rtol=1e-15)


def test_body_reference_gradient_matches_fd():
    f = jax.jit(lambda n: body_reference(GeometryParams(n=n)).volume)
    g = jax.jit(jax.grad(lambda n: body_reference(GeometryParams(n=n)).volume))
    h = 1e-5
    assert_allclose(g(0.75), (f(0.75 + h) - f(0.75 - h)) / (2 * h), rtol=1e-7)


def test_profile_stations_cover_the_body():
    p = GeometryParams()
    x, r = profile_stations(p, 40)
    assert x.shape == (40,) and np.all(np.diff(np.asarray(x)) > 0)
    assert_allclose(r, profile_radius(p, x), rtol=1e-10)
    assert_allclose([x[-1], r[-1]], [p.L3, p.R2], rtol=1e-14)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"n": 0.5}, "n = 0.5"),
        ({"n": 1.2}, "n = 1.2"),
        ({"L1": 4.0}, "L1 < L2 < L3"),
        ({"R1": 0.6}, "R1 <= R2"),
        ({"Rn": 0.2}, "Rn < R1/2"),
        ({"fin_tip_chord": 1.5}, "fin_tip_chord"),
        ({"fin_root_chord": 5.0}, "cylinder"),
        ({"fin_span": -0.1}, "fin_span"),
        ({"n": float("nan")}, "finite"),
    ],
)
def test_invalid_params_raise_clear_errors(kwargs, match):
    with pytest.raises(PrahvInputError, match=match):
        validate_params(GeometryParams(**kwargs))
