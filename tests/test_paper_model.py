"""The paper's Eq. 8-9 model: coefficients, references (SPEC section 3), trim, gradients."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from prahv_jax import US1976, constants, paper_model, trim_elevator, units
from prahv_jax._fit._paper import PAPER_COEF_A, PAPER_COEF_B, PAPER_COEF_C
from tests.helpers import assert_allclose


def _eq8_by_hand(M, a, d, H):
    """Eq. 8 written out term by term (independent of the basis tuples)."""
    A, B, C = PAPER_COEF_A, PAPER_COEF_B, PAPER_COEF_C
    cl = A[0] * M**2 + A[1] * M + A[2] * a + A[3] * d**3 + A[4] * d**2 + A[5] * d + A[6] * a * d + A[7]
    cd = B[0] * M**2 + B[1] * M + B[2] * a**2 + B[3] * a + B[4] * d**2 + B[5] * d + B[6] * a * d + B[7] * H + B[8]
    cm = C[0] * M**2 + C[1] * M + C[2] * a + C[3] * d**3 + C[4] * d**2 + C[5] * d + C[6] * a * d + C[7] * H + C[8]
    return cl, cd, cm


@pytest.mark.parametrize("cond", [(10.0, 1.0, 7.5972, 30.0), (2.0, -10.0, -20.0, 0.0), (20.0, 10.0, 20.0, 80.0), (5.5, 3.3, -7.1, 41.0)])
def test_matches_hand_evaluated_eq8(cond):
    c = paper_model().coefficients_deg(*cond)
    assert_allclose([c.CL, c.CD, c.Cm], _eq8_by_hand(*cond), rtol=1e-13, atol=1e-16)


def test_hand_value_at_stability_point():
    # Eq. 8 at Mach 10, alpha 1 deg, elevator 0: CL = a0 100 + a1 10 + a2 + a7 (digits from Eq. 9).
    c = paper_model().coefficients_deg(10.0, 1.0, 0.0, 30.0)
    expected = -3.78046238064082e-04 + 0.00127277324253248 + 0.0374144130261035 + 0.00726766542956915
    assert_allclose(c.CL, expected, rtol=1e-14)


def test_si_interface_equals_degree_interface():
    m = paper_model()
    a = m.coefficients(10.0, 2.0 * units.DEG, -5.0 * units.DEG, 30e3)
    b = m.coefficients_deg(10.0, 2.0, -5.0, 30.0)
    assert_allclose([a.CL, a.CD, a.Cm], [b.CL, b.CD, b.Cm], rtol=1e-14)


def test_references_from_spec_section_3():
    m = paper_model()
    assert m.s_ref == 0.9755 and m.l_ref == 1.0
    # Eq. 12 implies q S = 8.18e4 N and q S L = 8.20e4 N m at 30 km, Mach 10 (three printed digits).
    s = US1976()(30e3)
    q = 0.5 * float(s.density) * (10.0 * float(s.speed_of_sound)) ** 2
    assert_allclose(q * m.s_ref, 8.18e4, rtol=2e-3)
    assert_allclose(q * m.s_ref * m.l_ref, 8.20e4, rtol=4e-3)


def test_cm_near_zero_at_paper_trim():
    """Cm ~ 0 at the paper's trim point; exactly 0 only when its c7 term multiplies H in metres.

    With H in km (Eq. 8 as documented) Cm = -1.58e-4 at 7.5972 deg, i.e. the trim is 7.5834 deg.
    The paper's printed trim 7.5972 deg is reproduced to its 4 decimals when H = 30000 is put in
    Eq. 8 (c7 H = 5.27e-9 * 3e4 = 1.58e-4): the paper evidently used metres in its trim.
    """
    m = paper_model()
    d_paper = constants.PAPER_STABILITY_TRIM_ELEVATOR_DEG
    c_km = m.coefficients_deg(10.0, 1.0, d_paper, 30.0)
    assert abs(float(c_km.Cm)) < 2e-4
    c_m = m.coefficients_deg(10.0, 1.0, d_paper, 30e3)  # H in metres
    assert abs(float(c_m.Cm)) < 1e-6  # dCm/d delta ~ -0.0115 per deg, trim printed to 1e-4 deg
    d = trim_elevator(m, 10.0, 1.0 * units.DEG, 30e3)
    cm_slope = float(jax.grad(lambda x: m.coefficients_deg(10.0, 1.0, x, 30.0).Cm)(d_paper))
    assert_allclose(float(d) / units.DEG, d_paper - float(c_km.Cm) / cm_slope, atol=1e-4)  # one Newton step
    assert_allclose(float(d) / units.DEG, 7.5834, atol=1e-4)


def test_envelope_is_the_paper_data_set():
    env = paper_model().envelope
    assert env.mach == (2.0, 20.0)
    assert_allclose(env.alpha, (-10 * units.DEG, 10 * units.DEG))
    assert_allclose(env.elevator, (-20 * units.DEG, 20 * units.DEG))
    assert env.altitude == (0.0, 80e3)


def _stack(x):
    c = paper_model().coefficients_deg(x[..., 0], x[..., 1], x[..., 2], x[..., 3])
    return jnp.stack([c.CL, c.CD, c.Cm], axis=-1)


_JAC = jax.jit(jax.jacrev(_stack))
_BATCH = jax.jit(_stack)
_STEPS = np.array([1e-3, 1e-3, 1e-3, 1e-2])


@given(M=st.floats(2.0, 20.0), a=st.floats(-10.0, 10.0), d=st.floats(-20.0, 20.0), H=st.floats(0.0, 80.0))
def test_gradients_finite_and_match_central_differences(M, a, d, H):
    x0 = np.array([M, a, d, H])
    jac = np.asarray(_JAC(jnp.asarray(x0)))  # (3 coefficients, 4 inputs)
    assert np.all(np.isfinite(jac))
    e = np.diag(_STEPS)
    f = np.asarray(_BATCH(jnp.asarray(np.concatenate([x0 + e, x0 - e]))))
    fd = ((f[:4] - f[4:]) / (2.0 * _STEPS[:, None])).T
    # Cubic polynomials: the central difference is exact up to h^2 f'''/6 and round-off.
    assert_allclose(jac, fd, rtol=1e-6, atol=1e-11)


def test_jit_vmap_and_zero_inputs():
    m = paper_model()
    f = jax.jit(jax.vmap(lambda a: m.coefficients(10.0, a, 0.0, 0.0).Cm))
    out = f(jnp.linspace(-0.1, 0.1, 5))
    assert out.shape == (5,) and np.all(np.isfinite(out))
    g = jax.grad(lambda d: m.coefficients(10.0, 0.0, d, 0.0).Cm)(0.0)  # integer powers at 0
    assert np.isfinite(g)
