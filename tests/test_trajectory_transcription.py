"""Multiple-shooting transcription: spline, gradients and Hessian against finite differences."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from prahv_jax import paper_model
from prahv_jax._trajectory._problem import glide_problem
from prahv_jax._trajectory._spline import natural_spline_matrix, spline_eval
from prahv_jax._trajectory._transcription import Transcription
from tests.helpers import assert_allclose


def test_natural_spline_matches_scipy():
    from scipy.interpolate import CubicSpline

    y = np.array([0.3, -1.0, 2.0, 0.5, 0.0, 1.5])
    m = natural_spline_matrix(len(y)) @ y
    u = np.linspace(0, 5, 37)
    ref = CubicSpline(np.arange(6.0), y, bc_type="natural")(u)
    assert_allclose(spline_eval(jnp.asarray(y), jnp.asarray(m), jnp.asarray(u)), ref, rtol=1e-12, atol=1e-12)


@pytest.fixture(scope="module")
def small():
    prob = glide_problem(paper_model(), "B(50,10-5,3)", q_max_w_m2=2.8e6, elevator_limit_deg=20.0)
    tr = Transcription(prob, n_segments=2, intervals_per_segment=2, steps_per_interval=2)
    z = tr.initial_guess(tf=200.0) + 0.01 * jax.random.normal(jax.random.PRNGKey(1), (tr.n_variables,))
    lam = jax.random.normal(jax.random.PRNGKey(2), (tr.n_eq,))
    mu = jnp.abs(jax.random.normal(jax.random.PRNGKey(3), (tr.n_ineq,)))
    der = eqx.filter_jit(lambda z, l, m: tr.derivatives(z, l, m))
    val = eqx.filter_jit(lambda z: tr.evaluate(z))
    return tr, z, lam, mu, der, val


@pytest.mark.slow
def test_derivatives_finite_and_match_fd(small):
    tr, z, lam, mu, der, val = small
    f, gf, c, jc, g, jg, hess = der(z, lam, mu)
    for x in (gf, jc, jg, hess):
        assert np.all(np.isfinite(np.asarray(x)))
    # values agree with the plain evaluation
    f2, c2, g2 = val(z)
    assert_allclose(f, f2, rtol=1e-12)
    assert_allclose(c, c2, rtol=1e-12, atol=1e-14)
    # directional derivatives by central differences (step 1e-6 on O(1) scaled variables: error ~1e-10)
    v = jax.random.normal(jax.random.PRNGKey(4), z.shape)
    eps = 1e-6
    fp, cp, gp = val(z + eps * v)
    fm, cm, gm = val(z - eps * v)
    assert_allclose(gf @ v, (fp - fm) / (2 * eps), rtol=1e-6, atol=1e-9)
    assert_allclose(jc @ v, (cp - cm) / (2 * eps), rtol=1e-6, atol=1e-8)
    assert_allclose(jg @ v, (gp - gm) / (2 * eps), rtol=1e-6, atol=1e-8)


@pytest.mark.slow
def test_hessian_matches_fd_of_gradient(small):
    tr, z, lam, mu, der, _ = small
    _, gf, _, jc, _, jg, hess = der(z, lam, mu)
    assert_allclose(hess, hess.T, atol=1e-12)
    v = jax.random.normal(jax.random.PRNGKey(5), z.shape)
    eps = 1e-5

    def grad_l(zz):
        _, a, _, b, _, d, _ = der(zz, lam, mu)
        return a + b.T @ lam + d.T @ mu

    fd = (grad_l(z + eps * v) - grad_l(z - eps * v)) / (2 * eps)
    assert_allclose(hess @ v, fd, rtol=1e-5, atol=1e-7 * float(jnp.max(jnp.abs(hess @ v))))


def test_dense_grid_includes_interior_points():
    prob = glide_problem(paper_model(), "B(50,10-5,3)", q_max_w_m2=2.8e6, elevator_limit_deg=20.0)
    tr = Transcription(prob, n_segments=2, intervals_per_segment=2, steps_per_interval=2)
    # every integration step point of every segment carries the path constraints, and t = 0 the
    # alpha bounds and elevator limits (the rows that depend on the free alpha there)
    assert tr.n_ineq == 4 + tr.n_segments * tr.n_steps * tr.n_path + 2 * (tr.n_segments + 1) + 2
    assert tr.n_path == 11  # 8 bounds + heating + 2 elevator
    assert tr.shooting.problem.initial_path_rows(9) == (4, 5, 7, 8)
    g = eqx.filter_jit(tr.evaluate)(tr.initial_guess(alpha_deg=3.0))[2]
    assert_allclose(g[:2], [(3.0 - 10.0) / 10.0, (-10.0 - 3.0) / 10.0], rtol=1e-12)  # alpha(0) = 3 deg


def test_segment_derivatives_equal_autodiff_of_the_segment(small):
    """The adjoint passes equal differentiating the discrete flow (outputs, Jacobian, weighted Hessian)."""
    tr, z = small[0], small[1]
    w = jnp.einsum("kln,n->kl", jnp.asarray(tr.local_maps()), z)
    n_out = tr.segment(w[0]).shape[0]
    weights = jax.random.normal(jax.random.PRNGKey(7), (tr.n_segments, n_out))

    def reference(wk, yk):
        return tr.segment(wk), jax.jacfwd(tr.segment)(wk), jax.hessian(lambda u: yk @ tr.segment(u))(wk)

    ref = eqx.filter_jit(jax.vmap(reference))(w, weights)
    got = eqx.filter_jit(tr.segment_derivatives)(w, weights)
    for a, b in zip(got, ref):
        assert a.shape == b.shape
        assert_allclose(a, b, rtol=1e-10, atol=1e-11 * float(jnp.max(jnp.abs(b))))


def test_value_and_jacobian_and_weighted_hessian():
    from prahv_jax._autodiff import value_and_jacobian, weighted_hessian

    def fun(x):
        return jnp.stack([jnp.sin(x[0]) * x[1], jnp.exp(x[1] - x[0] ** 2), x[2] * x[0]])

    x = jnp.array([0.3, -0.7, 1.1])
    c = jnp.array([0.5, -2.0, 3.0])
    f, j = jax.jit(value_and_jacobian, static_argnums=0)(fun, x)
    h = jax.jit(weighted_hessian, static_argnums=0)(fun, x, c)
    assert_allclose(f, fun(x), rtol=1e-15)
    assert_allclose(j, jax.jacrev(fun)(x), rtol=1e-14)
    assert_allclose(h, jnp.einsum("k,kab->ab", c, jax.hessian(fun)(x)), rtol=1e-13, atol=1e-15)
