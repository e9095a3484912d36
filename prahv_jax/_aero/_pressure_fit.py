r"""Per-condition polynomial fit of a pressure law in sin(delta): exact methods at the panel cost of Eq. 1.

The exact methods (oblique shock, Prandtl-Meyer inverse, Taylor-Maccoll) cost trigonometric
functions, Newton steps or an ODE per panel; the panel kernel evaluates them on every triangle of
every condition. Their Cp(s), s = sin(delta), is however a smooth function of s on the interval
[0, s_end] where the method applies (s_end: the detachment sine for shocks, the vacuum or 90 deg
sine for expansions), with at most a square-root branch point at s_end (the weak shock angle has
dbeta/dtheta -> infinity at detachment; arcsin has one at s = 1). Such a function, A(x) + w B(x)
with A, B analytic, x = s / s_end and w = sqrt(1 - x), is an analytic function of w on [0, 1], so

    Cp(s) = s F(v),   v = 2 w - 1,   F a polynomial of degree `FIT_DEGREE`,

represents it to near machine precision with few terms. The coefficients come, per condition, from
the exact method at `FIT_NODES` fixed Chebyshev points in w: since the nodes are fixed, the
least-squares solution is one constant matrix (`_matrices`, computed once here with numpy) times the
node values, so a condition costs `FIT_NODES` exact evaluations and a small matrix product, and a
panel costs one square root and one Horner sum (about the cost of Eq. 1's three square roots and a
division). The factor s makes the relative error uniform down to s = 0 (Cp / s tends to the
linear-theory slope there).

Accuracy of the fit (measured against the closed forms, tests/test_exact_gas_dynamics.py): for the
oblique shock a plain fit of Cp / s needs degree 20 for 1e-5 at Mach 20 (2.4e-4 at Mach 30: the
hypersonic shock layer bends Cp(s) over a scale 1/M near s = 0), so `TangentWedge` fits
Cp / (s H(s)) with H the hypersonic small-disturbance factor, which carries that bend: degree 12,
3.7e-6 at Mach 1.5-30. The Prandtl-Meyer expansion (`_prandtl_meyer`, stored) is analytic up to its
vacuum end (its one branch point, at s = 1 below Mach 2.55, is weak: the pressure has nearly vanished
there), so it is fitted in x = s / s_end itself, without the square root: degree 6 holds 2.0e-5
at Mach 2-30 (the error grows towards Mach 1, where Cp ~ s^(2/3): 1.7e-4 at Mach 1.5).
In float64 F is evaluated in monomials by Horner's rule; in float32 (whose monomial coefficients
would cancel) as a Chebyshev series by Clenshaw's recurrence.

Hand-written (numpy's Chebyshev fitting runs on the host; this runs inside jit, vectorised over
conditions and differentiable in the node values).
"""

from __future__ import annotations

import functools

import numpy as np
import jax.numpy as jnp

FIT_DEGREE: int = 20
"""Default degree of the polynomial F [-] (a method may choose its own)."""
FIT_NODES: int = 30
"""Default number of Chebyshev nodes per condition at which the exact method is evaluated [-]."""



@functools.lru_cache(maxsize=None)
def _matrices(degree: int, nodes: int):
    """(node x_j, monomial pinv, Chebyshev pinv, Chebyshev -> monomial map) of a fit shape (host, float64)."""
    w = 0.5 * (1.0 - np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes))  # Chebyshev points of w in (0, 1)
    # least squares in the Chebyshev basis of v = 2 w - 1 (well conditioned), then converted to
    # monomials in v for Horner's rule (coefficients grow like 2^degree; float64 keeps ~1e-9)
    cheb_pinv = np.linalg.pinv(np.polynomial.chebyshev.chebvander(2.0 * w - 1.0, degree))
    to_mono = np.stack([np.pad(q, (0, degree + 1 - len(q))) for q in
                        (np.polynomial.chebyshev.cheb2poly(np.eye(degree + 1)[i]) for i in range(degree + 1))], axis=1)
    return 1.0 - w * w, to_mono @ cheb_pinv, cheb_pinv, to_mono


FIT_X: np.ndarray = _matrices(FIT_DEGREE, FIT_NODES)[0]
"""Node positions x_j = 1 - w_j^2 in (0, 1) of the default fit shape [-]."""


def fit_node_sines(s_end, s_start=0.0, *, nodes: int = FIT_NODES):
    """The sines s_j = s_start + x_j (s_end - s_start) [-] at which the exact method is evaluated,
    shape (*batch, nodes).

    Args:
        s_end: end of the fitted interval per condition [-].
        s_start: start of the fitted interval [-] (0 unless the method is unreliable near s = 0).
        nodes: number of nodes [-].
    """
    s_end = jnp.asarray(s_end)
    x = _matrices(FIT_DEGREE, nodes)[0]
    return (s_start + (s_end - s_start)[..., None] * jnp.asarray(x, s_end.dtype))


def _monomial(dtype) -> bool:
    """Whether coefficients of this dtype use the monomial (Horner) form: float64 only; in float32
    the monomial coefficients (growing like 2^FIT_DEGREE) would cancel, so the Chebyshev series
    is kept and evaluated by Clenshaw's recurrence (one more operation per degree)."""
    return jnp.dtype(dtype) == jnp.float64


def fit_coefficients(cp_nodes, s_nodes, *, degree: int = FIT_DEGREE):
    """Coefficients of F in v [-] from the exact Cp at the nodes, shape (*batch, degree + 1):
    monomial in float64, Chebyshev in float32 (`_monomial`).

    Args:
        cp_nodes: exact Cp at `fit_node_sines` [-], shape (*batch, nodes).
        s_nodes: the node sines [-] (> 0).
        degree: degree of F [-].
    """
    dtype = jnp.result_type(cp_nodes)
    _, mono, cheb, _ = _matrices(degree, cp_nodes.shape[-1])
    pinv = mono if _monomial(dtype) else cheb
    return (cp_nodes / s_nodes) @ jnp.asarray(pinv.T, dtype=dtype)


def monomial_to_fit_dtype(coef_monomial: np.ndarray, dtype) -> np.ndarray:
    """Stored monomial coefficients [-] (host, float64) in the form `fit_evaluate` uses for `dtype`."""
    if _monomial(dtype):
        return coef_monomial
    return coef_monomial @ np.linalg.inv(_matrices(coef_monomial.shape[-1] - 1, FIT_NODES)[3]).T


def interpolate_stored_rows(rows, log_mach_minus_one, mach, *, n_coef: int):
    """Rows of a table stored at Mach numbers uniform in log(M - 1), interpolated per condition
    by a cubic Lagrange polynomial in log(M - 1) (the end rows outside the grid) [-].

    The first `n_coef` columns are monomial fit coefficients (converted to the form `fit_evaluate`
    uses for the dtype of `mach`, `monomial_to_fit_dtype`); the others are interpolated as stored.

    Args:
        rows: the stored rows (host), shape (n, columns).
        log_mach_minus_one: (first, last, count) of the grid of log(M - 1).
        mach: free-stream Mach number [-] (evaluated at 1.001 or above).
        n_coef: number of leading coefficient columns.

    Returns:
        The interpolated rows, shape (*batch, columns) [-].
    """
    m = jnp.maximum(jnp.asarray(mach, jnp.result_type(mach, float)), 1.0 + 1e-3)
    lo, hi, n = log_mach_minus_one
    h = (hi - lo) / (n - 1)
    t = (jnp.clip(jnp.log(m - 1.0), lo, hi) - lo) / h
    i = jnp.clip(jnp.floor(t).astype(jnp.int32) - 1, 0, n - 4)
    u = t - (i + 1).astype(t.dtype)  # position in the middle interval of the 4-point stencil
    weights = jnp.stack([-u * (u - 1.0) * (u - 2.0) / 6.0, (u + 1.0) * (u - 1.0) * (u - 2.0) / 2.0,
                         -(u + 1.0) * u * (u - 2.0) / 2.0, (u + 1.0) * u * (u - 1.0) / 6.0], axis=-1)
    rows = np.asarray(rows)
    rows = np.concatenate([monomial_to_fit_dtype(rows[:, :n_coef], m.dtype), rows[:, n_coef:]], axis=1)
    table = jnp.asarray(rows, m.dtype)
    stencil = table[i[..., None] + jnp.arange(4)]  # (*batch, 4, columns)
    return jnp.einsum("...k,...kj->...j", weights, stencil)


def root_monomials(coef_monomial: np.ndarray) -> np.ndarray:
    """Monomial coefficients in w [-] of the polynomial F(v = 2 w - 1) given in monomials of v (host, float64;
    w is the fit's square root, or x = s / s_end for the Prandtl-Meyer fit).

    Evaluating F by Horner's rule in w directly (`fit_evaluate_root`) saves the two operations of
    v = 2 w - 1 per panel; in float64 the larger coefficients (~5e5 for degree 8 on w in [0, 1])
    leave ~1e-10 of rounding. Float32 keeps the Chebyshev form (`monomial_to_fit_dtype`).

    Args:
        coef_monomial: monomial coefficients in v, shape (..., degree + 1).
    """
    coef_monomial = np.asarray(coef_monomial, float)
    degree = coef_monomial.shape[-1] - 1
    v_to_w = np.zeros((degree + 1, degree + 1))  # row k: v^k = (2 w - 1)^k in monomials of w
    for k in range(degree + 1):
        v_to_w[k] = np.pad(np.polynomial.polynomial.polypow([-1.0, 2.0], k), (0, degree - k))
    return coef_monomial @ v_to_w


def fit_evaluate_root(s, coef, w):
    """s F [-] with F evaluated at the fit's square root w [-] (`fit_root_argument`; the Prandtl-Meyer fit
    passes s itself, with coefficients in monomials of s): by Horner's rule in w for float64
    coefficients (`root_monomials`), as `fit_evaluate` (Clenshaw in v = 2 w - 1) for float32 ones
    (Chebyshev, `monomial_to_fit_dtype`).

    Args:
        s: the factor s [-] (the sine of the panel angle).
        coef: coefficients per condition [-], shape (*batch, degree + 1).
        w: the square root (or the Prandtl-Meyer fit's variable) [-].
    """
    if not _monomial(coef.dtype):
        return fit_evaluate(s, None, None, coef, w=w)
    degree = coef.shape[-1] - 1
    f = coef[..., degree]
    for k in range(degree - 1, -1, -1):
        f = f * w + coef[..., k]
    return s * f


def fit_root_argument(s, s_end, inv_span):
    """(s_end - s) / (s_end - s_start) [-], kept >= 1e-30: the argument of the one square root a
    fitted method takes per panel (its w^2; `fit_evaluate`).

    Args:
        s: sine of the impact (or expansion) angle [-], at most s_end.
        s_end: end of the fitted interval per condition [-].
        inv_span: 1 / (s_end - s_start) per condition [1].
    """
    x = (s_end - s) * inv_span
    return jnp.where(x > 1e-30, x, 1e-30)  # the derivative stays finite at s_end (a select: cheaper than jnp.maximum)


def fit_evaluate(s, s_end, inv_span, coef, *, w=None):
    """Cp = s F(2 sqrt((s_end - s) / (s_end - s_start)) - 1) [-] at s in [s_start, s_end]
    (callers clip s to s_end and select outside).

    Args:
        s: sine of the impact (or expansion) angle [-].
        s_end: end of the fitted interval per condition [-].
        inv_span: 1 / (s_end - s_start) per condition [1].
        coef: `fit_coefficients` of the condition [-] (float64: monomial, float32: Chebyshev).
        w: the square root of `fit_root_argument` [-] when the caller has it (a fused windward and
            lee evaluation shares one square root), else None.
    """
    if w is None:
        w = jnp.sqrt(fit_root_argument(s, s_end, inv_span))
    v = 2.0 * w - 1.0
    degree = coef.shape[-1] - 1
    if _monomial(coef.dtype):
        f = coef[..., degree]
        for k in range(degree - 1, -1, -1):
            f = f * v + coef[..., k]
        return s * f
    b1, b2, v2 = jnp.zeros_like(v), jnp.zeros_like(v), 2.0 * v
    for k in range(degree, 0, -1):
        b1, b2 = coef[..., k] + v2 * b1 - b2, b1
    return s * (coef[..., 0] + v * b1 - b2)
