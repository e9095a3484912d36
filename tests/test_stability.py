"""Static stability dCm/dCL (Fig. 10c) and mode identification by participation factors."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from prahv_jax import Vehicle, paper_model, trim_elevator, units
from prahv_jax._linearize import Linearization, linearize, operating_point
from prahv_jax._stability import identify_modes, participation_factors, static_stability
from tests.helpers import assert_allclose

AERO = paper_model()


def test_static_stability_matches_fd_and_analytic():
    alpha = jnp.linspace(-10.0, 10.0, 9) * units.DEG
    eps = 1e-6

    @jax.jit
    def both(mach, h):
        s = static_stability(AERO, mach, alpha, h)
        d = trim_elevator(AERO, mach, alpha, h)
        cp, cm_ = AERO.coefficients(mach, alpha + eps, d, h), AERO.coefficients(mach, alpha - eps, d, h)
        return s, d, (cp.Cm - cm_.Cm) / (cp.CL - cm_.CL)

    for mach, h in [(5.0, 20e3), (10.0, 30e3), (15.0, 45e3)]:
        s, d, fd = both(mach, h)
        assert_allclose(s, fd, rtol=1e-7)
        dd = d / units.DEG
        a, c = AERO.coef_cl, AERO.coef_cm
        assert_allclose(s, (c[2] + c[6] * dd) / (a[2] + a[6] * dd), rtol=1e-12)  # Eq. 8 is linear in alpha
        assert bool(jnp.all(s > 0))  # the paper: statically unstable at every alpha


def test_static_stability_fixed_elevator_option():
    s = static_stability(AERO, 10.0, 2.0 * units.DEG, 30e3, elevator=0.0)
    assert_allclose(s, AERO.coef_cm[2] / AERO.coef_cl[2], rtol=1e-12)


def _toy(a):
    return Linearization(a=jnp.asarray(a), b=jnp.zeros((5, 1)), x0=jnp.zeros(5), u0=jnp.zeros(1), f0=jnp.zeros(5))


def test_modes_from_participation_not_magnitude():
    # Block-diagonal: an (h, gamma) oscillation, a fast speed mode and an (alpha, q) real pair
    # that is the SLOWEST of all, so a rule based on pole magnitude would mislabel it.
    a = np.zeros((5, 5))
    a[0, 2], a[2, 0] = 1.0, -4e-4  # h-gamma oscillator, omega = 0.02
    a[2, 2] = -1e-3
    a[1, 1] = -0.5  # fast speed mode
    a[3, 4], a[4, 3] = 1.0, 1e-6  # alpha-q real pair +-1e-3 (statically unstable short period)
    modes = identify_modes(_toy(a))
    kinds = sorted(m.kind for m in modes)
    assert kinds == ["phugoid", "phugoid", "short_period", "short_period", "speed"]
    sp = [m for m in modes if m.kind == "short_period"]
    assert_allclose(sorted(m.eigenvalue.real for m in sp), [-1e-3, 1e-3], rtol=1e-9)
    assert sum(not m.stable for m in sp) == 1


def test_participation_factors_scale_invariant():
    veh = Vehicle(aero=AERO, mass=2900.0, inertia=1e7)
    x0, u0 = operating_point(veh, 30e3, 10.0, 1.0 * units.DEG)
    a = np.asarray(linearize(veh, x0, u0).a)
    t = np.diag([1e-3, 1e-2, 1e2, 57.3, 1e3])
    ev1, p1 = participation_factors(a)
    ev2, p2 = participation_factors(t @ a @ np.linalg.inv(t))
    o1, o2 = np.argsort(ev1.real + 1e-3 * ev1.imag), np.argsort(ev2.real + 1e-3 * ev2.imag)
    assert_allclose(p1[:, o1], p2[:, o2], atol=1e-9)
    assert_allclose(p1.sum(axis=0), 1.0, rtol=1e-12)


@pytest.mark.parametrize("units_", ["si", "paper"])
def test_paper_point_modes(units_):
    veh = Vehicle(aero=AERO, mass=2900.0, inertia=1e7)
    x0, u0 = operating_point(veh, 30e3, 10.0, 1.0 * units.DEG)
    modes = identify_modes(linearize(veh, x0, u0, units=units_))
    kinds = [m.kind for m in modes]
    assert kinds.count("short_period") == 2 and kinds.count("phugoid") == 2
    sp = [m for m in modes if m.kind == "short_period"]
    assert sp[0].eigenvalue.real > 0 > sp[1].eigenvalue.real  # divergent: statically unstable


def test_plots_written_and_not_overwritten(tmp_path):
    from prahv_jax import PrahvInputError
    from prahv_jax.plotting._stability import plot_pole_map, plot_trim_stability

    p = plot_trim_stability(tmp_path / "fig10.png", conditions=((5.0, 20.0), (10.0, 30.0)), alpha_deg=np.linspace(-10, 10, 11))
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(PrahvInputError, match="already exists"):
        plot_trim_stability(p)
    q = plot_pole_map(tmp_path / "poles.png")
    assert q.stat().st_size > 10_000
