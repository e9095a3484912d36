"""Pressure methods against exact ideal-gas relations from pygasflow (test-only oracle, issue 17).

pygasflow (Sandro Dall'Aglio, https://github.com/Davide-sd/pygasflow, 1.4) solves the
theta-beta-M relation and the Taylor-Maccoll equation numerically (root finding, solve_ivp), an
independent implementation of the same ideal-gas theory (gamma = 1.4).

Judged (issue 17): tangent-wedge vs the exact oblique shock to 0.1%, Prandtl-Meyer to 0.1%,
tangent-cone vs Taylor-Maccoll to 0.5%, Mach 2-20. The panel methods evaluate a per-condition
polynomial fit of the exact relations (`_aero._pressure_fit`), so their tolerances follow the fit's
accuracy: the wedge 1e-5 (measured 3.9e-6; 1.0e-5 before the fit was divided by the hypersonic
small-disturbance factor), Prandtl-Meyer 1e-4, the fit's design accuracy, a tenth of the issue's 0.1 % bar (a degree-6
polynomial in sin(delta) stored at 193 Mach numbers and interpolated: measured 1.8e-5 here, 2.0e-5 on a dense
grid of Mach 2-30; the coordinator's speed-for-accuracy decision of issue 17, see benchmarks/README.md); the cone fit is stored offline at 97 Mach numbers and interpolated, held to the 0.5% from 1 deg
to 0.5 deg below the largest attached cone (measured 0.29% at Mach 20 and 1.2 deg, where Cp has the
slender-cone log behaviour the polynomial resolves slowly) and to 1e-3 above 5 deg (measured 6.4e-4).
"""

import math
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from prahv_jax._aero._oblique_shock import TangentWedge, detachment_angle, oblique_shock_angle
from prahv_jax._aero._prandtl_meyer import PrandtlMeyer, mach_from_prandtl_meyer, prandtl_meyer_angle, prandtl_meyer_max
from prahv_jax._aero._pressure import SmoothDahlemBuck, DahlemBuck
from prahv_jax._aero._taylor_maccoll import TaylorMaccollCone, cone_detachment, cone_solution
from tests.helpers import assert_allclose

pgf_shock = pytest.importorskip("pygasflow.shockwave")
pgf_solvers = pytest.importorskip("pygasflow.solvers")
pgf_ise = pytest.importorskip("pygasflow.isentropic")

MACHS = (2.0, 3.0, 5.0, 8.0, 10.0, 15.0, 20.0)
G = 1.4


def _cp(mach, p_ratio):
    return 2.0 / (G * mach * mach) * (p_ratio - 1.0)


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pygasflow's deprecation notes
        yield


def test_tangent_wedge_matches_exact_oblique_shock():
    tw = jax.jit(jax.vmap(TangentWedge(), in_axes=(0, None)))
    worst = 0.0
    for mach in MACHS:
        theta_max = float(pgf_shock.max_theta_from_mach(mach))
        assert_allclose(math.degrees(float(detachment_angle(mach)[0])), theta_max, rtol=1e-9)
        thetas = [t for t in (0.01, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 44.0)
                  if t < theta_max - 0.1]
        exact = [_cp(mach, float(pgf_solvers.oblique_shockwave_solver("mu", mach, "theta", t, to_dict=True)["pr"]))
                 for t in thetas]
        cp = np.asarray(tw(jnp.sin(jnp.radians(jnp.asarray(thetas))), mach))
        rel = np.abs(cp / np.asarray(exact) - 1.0)
        worst = max(worst, float(rel.max()))
        beta = [float(pgf_shock.beta_from_mach_theta(mach, t)["weak"]) for t in thetas[1:]]
        assert_allclose(np.degrees(oblique_shock_angle(mach, np.radians(thetas[1:]))), beta, rtol=1e-7)
    assert worst < 1e-5, worst  # judged: 0.1%; the fit of Cp / (s H) holds 4e-6 to Mach 20 (measured 3.9e-6)


def test_tangent_wedge_beyond_detachment_is_continuous_and_reaches_k():
    tw = jax.jit(TangentWedge())
    for mach in (2.0, 10.0):
        th = float(detachment_angle(mach)[0])
        # the weak root has a square-root singularity at detachment (dbeta/dtheta -> inf), so the
        # two sides 1e-12 rad apart differ by ~sqrt(1e-12) x O(1)
        below, above = tw(math.sin(th - 1e-12), mach), tw(math.sin(th + 1e-12), mach)
        assert abs(float(above) - float(below)) < 1e-5
        from prahv_jax import stagnation_pressure_coefficient

        assert_allclose(tw(1.0, mach), stagnation_pressure_coefficient(mach), rtol=1e-12)


def test_prandtl_meyer_matches_exact_expansion():
    pm = jax.jit(jax.vmap(PrandtlMeyer(), in_axes=(0, None)))
    assert_allclose(math.degrees(prandtl_meyer_max()), 130.45407685, rtol=1e-8)
    worst = 0.0
    for mach in MACHS + (30.0,):
        nu1 = float(pgf_ise.prandtl_meyer_angle(mach))
        assert_allclose(math.degrees(float(prandtl_meyer_angle(mach))), nu1, rtol=1e-10)
        turns = np.array([0.01, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 30.0, 45.0, 60.0, 80.0, 90.0])
        cp = np.asarray(pm(-np.sin(np.radians(turns)), mach))
        for t, c_ in zip(turns, cp):
            nu2 = nu1 + t
            if nu2 >= 130.45:
                assert_allclose(c_, -2.0 / (G * mach * mach), rtol=1e-12)  # vacuum limit
                continue
            m2 = float(mach_from_prandtl_meyer(math.radians(nu2)))
            assert_allclose(float(pgf_ise.prandtl_meyer_angle(m2)), nu2, rtol=1e-10)  # the inverse is exact
            exact = _cp(mach, float(pgf_ise.pressure_ratio(m2) / pgf_ise.pressure_ratio(mach)))
            worst = max(worst, abs(c_ / exact - 1.0))
    assert worst < 1e-4, worst  # the fit's design accuracy, a tenth of the 0.1 % bar (measured 1.8e-5)


def test_cone_solution_matches_taylor_maccoll():
    for mach, beta in ((2.0, 35.0), (4.0, 17.71484), (10.0, 12.297), (20.0, 30.0)):
        r = pgf_solvers.conical_shockwave_solver(mach, "beta", beta, to_dict=True)
        th, cp, mc = cone_solution(math.radians(beta), mach)
        assert_allclose(math.degrees(float(th)), float(r["theta_c"]), rtol=1e-5)
        assert_allclose(cp, _cp(mach, float(r["pc_pu"])), rtol=1e-5)
        assert_allclose(mc, float(r["mc"]), rtol=1e-5)
    for mach in (2.0, 10.0):
        assert_allclose(math.degrees(float(cone_detachment(mach)[0])), float(pgf_shock.max_theta_c_from_mach(mach)[1]),
                        rtol=1e-6)


def test_tangent_cone_exact_matches_taylor_maccoll():
    model = TaylorMaccollCone()
    f = jax.jit(lambda s, m: model(s, m))
    worst_all, worst_inner = 0.0, 0.0
    for mach in (2.0, 3.0, 5.0, 10.0, 20.0):
        mu = math.degrees(math.asin(1.0 / mach))
        beta_d = math.degrees(float(cone_detachment(mach)[1]))
        theta_max = float(pgf_shock.max_theta_c_from_mach(mach)[1])
        rows = []
        for frac in (0.002, 0.005, 0.01, 0.03, 0.08, 0.15, 0.3, 0.5, 0.7, 0.9):
            r = pgf_solvers.conical_shockwave_solver(mach, "beta", mu + frac * (beta_d - mu), to_dict=True)
            th = float(r["theta_c"])
            if 1.0 <= th <= theta_max - 0.5:
                rows.append((th, _cp(mach, float(r["pc_pu"]))))
        assert len(rows) >= 5
        th, exact = np.array(rows).T
        rel = np.abs(np.asarray(f(jnp.sin(jnp.radians(th)), mach)) / exact - 1.0)
        worst_all = max(worst_all, float(rel.max()))
        worst_inner = max(worst_inner, float(rel[th >= 5.0].max()))
    assert worst_all < 5e-3, worst_all  # judged: 0.5% (measured 0.29%, Mach 20 at 1.2 deg)
    assert worst_inner < 1e-3, worst_inner  # above 5 deg (measured 6.4e-4)


@pytest.mark.parametrize("model", [TangentWedge(), PrandtlMeyer(), SmoothDahlemBuck()], ids=lambda m: type(m).__name__)
def test_values_and_gradients_finite_everywhere(model):
    s = jnp.concatenate([jnp.linspace(-1.0, 1.0, 401), jnp.array([0.0, 1e-3, -1e-3, 1e-12, -1e-12])])
    machs = jnp.array([1.5, 2.0, 10.0, 30.0])
    vg = jax.vmap(jax.value_and_grad(lambda x, m: model(x, m)), in_axes=(0, None))
    cp, grad = jax.jit(jax.vmap(vg, in_axes=(None, 0)))(s, machs)
    assert np.all(np.isfinite(cp)) and np.all(np.isfinite(grad))
    dm = jax.grad(lambda m: jnp.sum(model(s, m)))(5.0)
    assert np.isfinite(dm)


def test_gradients_at_the_switches_equal_finite_differences():
    # series / exact switch of the wedge (tan delta = 1e-3), both sides of detachment, PM near vacuum
    cases = [(TangentWedge(), 5.0, math.sin(math.atan(1e-3)) * (1 + 1e-4)),
             (TangentWedge(), 5.0, math.sin(math.atan(1e-3)) * (1 - 1e-4)),
             (TangentWedge(), 2.0, math.sin(float(detachment_angle(2.0)[0])) - 1e-4),
             (TangentWedge(), 2.0, math.sin(float(detachment_angle(2.0)[0])) + 1e-4),
             (PrandtlMeyer(), 10.0, -math.sin(math.radians(10.0))),
             (PrandtlMeyer(), 2.0, -0.3),
             (SmoothDahlemBuck(), 10.0, math.sin(math.radians(22.5))),
             (TaylorMaccollCone(), 5.0, math.sin(math.radians(10.0)))]
    for model, mach, s in cases:
        f = jax.jit(lambda x, m, model=model: model(x, m))
        g = float(jax.jit(jax.grad(f))(s, mach))
        h = 1e-9  # the offsets above keep s +- h on one side of each switch
        fd = (float(f(s + h, mach)) - float(f(s - h, mach))) / (2 * h)
        assert_allclose(g, fd, rtol=1e-4, atol=1e-9, err_msg=f"{type(model).__name__} M {mach} s {s}")


def test_smooth_dahlem_buck_equals_paper_outside_band_and_is_c1():
    s = np.concatenate([np.linspace(0.0, math.sin(math.radians(20.4)), 200), np.linspace(math.sin(math.radians(24.6)), 1.0, 200)])
    assert_allclose(SmoothDahlemBuck()(s, 10.0), DahlemBuck()(s, 10.0), rtol=1e-15, atol=0.0)
    band = jnp.linspace(math.sin(math.radians(20.0)), math.sin(math.radians(25.0)), 2001)
    cp = np.asarray(SmoothDahlemBuck()(band, 10.0))
    assert np.max(np.abs(np.diff(cp))) < 1e-3  # no jump (Eq. 1 jumps by ~0.02 there)
