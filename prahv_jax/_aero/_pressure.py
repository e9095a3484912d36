"""Surface pressure models: Cp from the sine of the local impact angle (paper Eq. 1-2).

The impact angle delta of a panel is the angle between the free stream and the panel's tangent
plane, sin(delta) = -n . V_hat (n the outward unit normal). Every model here is a pure function of
(sin(delta) [-], Mach [-], gamma [-]) returning Cp [-]; leeward panels (sin(delta) <= 0) get
Cp = 0 (the paper's shadow assumption).

A model is split into a per-condition part (`condition_term`, one scalar per flight condition,
e.g. the stagnation coefficient K(M)) and a per-panel part (`cp_from_term`), so that the panel
engine evaluates the Mach-only work once per condition and only cheap arithmetic per triangle.
The per-panel parts avoid `arcsin`, `sin(4 delta)` and fractional powers: they use
sin(4 d) = 4 s c (1 - 2 s^2) with c = sqrt(1 - s^2), and x^0.75 = sqrt(x sqrt(x)).

Final models: `DahlemBuck` (default, paper Eq. 1), `ModifiedNewtonian` (K sin^2), `Newtonian`
(2 sin^2), `TangentCone` (empirical tangent-cone correlation of the HABP code).
"""

from __future__ import annotations

import abc
import math

import equinox as eqx
import jax
import jax.numpy as jnp

from .. import constants as c
from .._custom_types import Array, ArrayLike, Float
from .._errors import PrahvInputError

_S_SWITCH = math.sin(math.radians(c.DAHLEM_BUCK_SWITCH_DEG))
# Bracket 1 + x^-0.75 <= B_max  <=>  x >= (B_max - 1)^(-4/3), x = sin(4 delta).
_X_MIN = (c.DAHLEM_BUCK_BRACKET_MAX - 1.0) ** (-4.0 / 3.0)
# sin^2 of the impact angle below which the bracket is bounded (sin(4 delta) = _X_MIN).
_S2_MIN = math.sin(0.25 * math.asin(_X_MIN)) ** 2


def stagnation_pressure_coefficient(
    mach: Float[ArrayLike, "*batch"], *, gamma: float = c.GAMMA_AIR
) -> Float[Array, "*batch"]:
    """Stagnation pressure coefficient behind a normal shock, K(M) (paper Eq. 2, Rayleigh pitot).

    K = 2 / (gamma M^2) [ ((gamma+1) / (2 gamma M^2 - gamma + 1))^(1/(gamma-1))
    ((gamma+1) M^2 / 2)^(gamma/(gamma-1)) - 1 ].

    Args:
        mach: free-stream Mach number [-]; values below 1 are evaluated at M = 1 (the formula
            assumes a shock), with zero gradient there.
        gamma: ratio of specific heats [-].

    Returns:
        K [-]: 1.831671 at Mach 10, 1.837443 at Mach 20, 1.839371 as M -> infinity (gamma 1.4).

    Example:
        >>> round(float(stagnation_pressure_coefficient(10.0)), 6)
        1.831671
    """
    m = jnp.asarray(mach)
    m = jnp.where(m >= 1.0, m, 1.0)
    m2 = m * m
    g = gamma
    a = ((g + 1.0) / (2.0 * g * m2 - g + 1.0)) ** (1.0 / (g - 1.0))
    b = (0.5 * (g + 1.0) * m2) ** (g / (g - 1.0))
    return 2.0 / (g * m2) * (a * b - 1.0)


class AbstractPressureModel(eqx.Module):
    """A surface pressure model Cp(sin(delta), Mach, gamma); subclasses are final.

    Subclasses implement `condition_term` (per flight condition) and `cp_from_term` (per panel).
    """

    @abc.abstractmethod
    def condition_term(self, mach: Float[ArrayLike, "*batch"], *, gamma: float = c.GAMMA_AIR):
        """The per-condition term the per-panel formula needs (e.g. K(M)) [-]: an array of the
        shape of `mach`, or a tuple of such arrays.

        Args:
            mach: free-stream Mach number [-].
            gamma: ratio of specific heats [-].
        """

    @abc.abstractmethod
    def cp_from_term(self, sin_delta: Float[ArrayLike, "*batch"], term: Float[ArrayLike, "*batch"]) -> Float[Array, "*batch"]:
        """Cp [-] from sin(impact angle) [-] and the per-condition term (broadcast)."""

    def root_argument(self, sin_delta, term):
        """The argument [-] of the one square root the per-panel formula takes, or None if it
        takes none. With `cp_from_root` it lets a windward and a leeward model share that square
        root on the same panels (`_component_methods.ComponentPressureModel`): each panel needs
        only the one of the side it faces.

        Args:
            sin_delta: sine of the impact angle [-].
            term: the per-condition term.
        """
        return None

    def cp_from_root(self, sin_delta, term, root):
        """Cp [-] given root = sqrt(`root_argument`) [-] (any finite value in [0, 1] where this
        model's side is not selected); models without a square root ignore `root`.

        Args:
            sin_delta: sine of the impact angle [-].
            term: the per-condition term.
            root: the square root of `root_argument` [-].
        """
        return self.cp_from_term(sin_delta, term)

    def panel_cp(self, sin_delta, term, component, *, blocks=None) -> Float[Array, "*batch"]:
        """Cp [-] per panel given each panel's component index (`_component_methods.COMPONENTS`);
        single-method models ignore the index. The panel kernel calls this.

        Args:
            sin_delta: sine of the impact angle [-].
            term: the per-condition term.
            component: integer component index per panel [-], or None.
            blocks: static panels per component when the panels are sorted by component
                (`PanelSet.blocks`) [-], or None.
        """
        return self.cp_from_term(sin_delta, term)
    def cp_local(self, nu: Float[ArrayLike, "*batch"], u2: Float[ArrayLike, "*batch"], term) -> Float[Array, "*batch"]:
        """|u|^2 Cp(nu / |u|) [-]: the pressure of a panel in a local flow u (per unit free stream).

        nu = -n . u [-] is the normal component of the local velocity (positive windward) and
        u2 = |u|^2 [-]; so sin(delta) = nu / |u| and the result is (|V_rel| / V_inf)^2 Cp (SPEC
        section 7). This generic form takes one guarded reciprocal square root; models override
        it with an equal closed form that needs none.

        Args:
            nu: minus the normal component of the local velocity over V_inf [-].
            u2: squared local speed over V_inf^2 [-].
            term: the per-condition term (`condition_term`) [-].
        """
        u2 = jnp.asarray(u2)
        ok = u2 > 0.0
        inv = jnp.where(ok, jax.lax.rsqrt(jnp.where(ok, u2, 1.0)), 0.0)
        return u2 * self.cp_from_term(jnp.asarray(nu) * inv, term)

    def panel_cp_local(self, nu, u2, term, component, *, blocks=None) -> Float[Array, "*batch"]:
        """|u|^2 Cp [-] of a panel in a local flow u given its component index; single-method
        models ignore the index and use `cp_local` (the 6-DOF kernel calls this).

        Args:
            nu: minus the normal component of the local velocity over V_inf [-].
            u2: squared local speed over V_inf^2 [-].
            term: the per-condition term.
            component: integer component index per panel [-], or None.
            blocks: static panels per component (`PanelSet.blocks`) [-], or None.
        """
        return self.cp_local(nu, u2, term)

    def __call__(
        self,
        sin_delta: Float[ArrayLike, "*batch"],
        mach: Float[ArrayLike, "*batch"],
        *,
        gamma: float = c.GAMMA_AIR,
    ) -> Float[Array, "*batch"]:
        """Pressure coefficient Cp [-] (broadcast over the inputs).

        Args:
            sin_delta: sine of the impact angle [-], positive on windward panels.
            mach: free-stream Mach number [-].
            gamma: ratio of specific heats [-].
        """
        return self.cp_from_term(sin_delta, self.condition_term(mach, gamma=gamma))


class DahlemBuck(AbstractPressureModel):
    """Dahlem-Buck pressure model as printed in the paper (Eq. 1), the default.

    Cp = [1 / sin(4 delta)^0.75 + 1] sin^2(delta) for 0 < delta <= 22.5 deg, K(M) sin^2(delta)
    above (K from Eq. 2), 0 on leeward panels. The bracket diverges as delta -> 0; like the HABP
    implementation it is bounded by 5 (reached at delta = 2.27 deg), so Cp = 5 sin^2(delta) on
    very shallow panels and Cp and dCp/d(delta) are finite everywhere. Note the paper's choice of
    K (not 2) above 22.5 deg makes Cp jump by (2 - K) sin^2(22.5 deg) there.

    Example:
        >>> round(float(DahlemBuck()(0.2, 10.0)), 4)  # sin(delta) = 0.2: (1/sin(4 delta)^0.75 + 1) sin^2 delta
        0.0911
    """

    def condition_term(self, mach, *, gamma: float = c.GAMMA_AIR):
        """K(M) [-] (Eq. 2) for each condition."""
        return stagnation_pressure_coefficient(mach, gamma=gamma)

    def cp_from_term(self, sin_delta, term):
        """Cp [-] from sin(delta) [-] and K [-] (no arcsin: sin(4 d) from identities)."""
        s = jnp.maximum(jnp.asarray(sin_delta), 0.0)
        bracket = dahlem_buck_bracket(s, _S_SWITCH)
        return jnp.where(s > _S_SWITCH, term, bracket) * (s * s)

    def root_argument(self, sin_delta, term):
        """cos^2 of the capped impact angle [-] (the bracket's square root)."""
        return dahlem_buck_root_argument(jnp.maximum(jnp.asarray(sin_delta), 0.0), _S_SWITCH)

    def cp_from_root(self, sin_delta, term, root):
        """Cp [-] given root = sqrt(`root_argument`) [-]."""
        s = jnp.maximum(jnp.asarray(sin_delta), 0.0)
        bracket = dahlem_buck_bracket(s, _S_SWITCH, root=root)
        return jnp.where(s > _S_SWITCH, term, bracket) * (s * s)

    def cp_local(self, nu, u2, term):
        """|u|^2 Cp(nu / |u|) [-] = bracket(sin^2 delta) nu^2 with sin^2 delta = nu^2 / u2 (no square
        root of u2: sin(4 delta) = 4 sqrt(s^2 (1 - s^2)) (1 - 2 s^2), s^2 kept >= the value where the
        bracket bound is reached, so every square root has a positive argument)."""
        u2 = jnp.asarray(u2)
        ok = u2 > 0.0
        inv_u2 = jnp.where(ok, 1.0 / jnp.where(ok, u2, 1.0), 0.0)
        nu = jnp.maximum(jnp.asarray(nu), 0.0)
        nu2 = nu * nu
        s2 = nu2 * inv_u2
        sb2 = jnp.clip(s2, _S2_MIN, _S_SWITCH * _S_SWITCH)
        x = 4.0 * jnp.sqrt(sb2 * (1.0 - sb2)) * (1.0 - 2.0 * sb2)  # sin(4 delta), delta <= 22.5 deg
        x = jnp.maximum(x, _X_MIN)
        bracket = 1.0 + 1.0 / jnp.sqrt(x * jnp.sqrt(x))
        return jnp.where(s2 > _S_SWITCH * _S_SWITCH, term, bracket) * nu2


def dahlem_buck_root_argument(s: Float[ArrayLike, "*batch"], s_cap: float) -> Float[Array, "*batch"]:
    """1 - min(s, s_cap)^2 [-]: cos^2 of the capped impact angle, whose square root the bracket takes.

    Args:
        s: sine of the impact angle [-], >= 0.
        s_cap: largest s the bracket is evaluated at [-].
    """
    sb = jnp.minimum(s, s_cap)
    return 1.0 - sb * sb


def dahlem_buck_bracket(s: Float[ArrayLike, "*batch"], s_cap: float, *, root=None) -> Float[Array, "*batch"]:
    """Dahlem-Buck bracket 1 + sin(4 delta)^-0.75 [-] of s = sin(delta) >= 0, with s capped at
    `s_cap` (< sin 45 deg; keeps the unused branch finite) and the bracket bounded by
    DAHLEM_BUCK_BRACKET_MAX (no arcsin or fractional powers: sin(4 d) = 4 s c (1 - 2 s^2)).

    Args:
        s: sine of the impact angle [-], >= 0.
        s_cap: largest s the bracket is evaluated at [-].
        root: sqrt(`dahlem_buck_root_argument`) [-] when the caller has it, else None.
    """
    sb = jnp.minimum(s, s_cap)  # keeps c >= cos(delta_cap) and the unused branch finite
    s2b = sb * sb
    c = jnp.sqrt(1.0 - s2b) if root is None else root
    x = 4.0 * sb * c * (1.0 - 2.0 * s2b)  # sin(4 delta)
    x = jnp.maximum(x, _X_MIN)  # bracket <= DAHLEM_BUCK_BRACKET_MAX
    return 1.0 + 1.0 / jnp.sqrt(x * jnp.sqrt(x))


class SmoothDahlemBuck(AbstractPressureModel):
    """Dahlem-Buck (Eq. 1) with the jump at 22.5 deg replaced by a smooth blend; final.

    Eq. 1 jumps from 2 sin^2 to K sin^2 at delta = 22.5 deg (a factor 2/K in Cp); every deflected
    fin panel crosses it at once, which makes trimmed L/D piecewise in the design variables.
    Here Cp = s^2 [(1 - w) B(s) + w K] with B the Eq. 1 bracket and w the C1 smoothstep
    3u^2 - 2u^3 of u = (s - s_lo) / (s_hi - s_lo), s_lo/hi = sin(22.5 deg -/+ width/2): equal to
    `DahlemBuck` outside the blend band, C1 everywhere.

    Attributes:
        width_deg: width of the blend band in impact angle [deg] (default 4).

    Example:
        >>> float(SmoothDahlemBuck()(0.2, 10.0)) == float(DahlemBuck()(0.2, 10.0))  # outside the band
        True
    """

    width_deg: float = eqx.field(static=True, default=4.0)

    def condition_term(self, mach, *, gamma: float = c.GAMMA_AIR):
        """K(M) [-] (Eq. 2) for each condition."""
        return stagnation_pressure_coefficient(mach, gamma=gamma)

    def cp_from_term(self, sin_delta, term):
        """Cp [-] from sin(delta) [-] and K [-]."""
        return self.cp_from_root(sin_delta, term, None)

    def cp_from_root(self, sin_delta, term, root):
        """Cp [-] given root = sqrt(`root_argument`) [-], or None to take it here."""
        s_lo, s_hi = self._band()
        s = jnp.maximum(jnp.asarray(sin_delta), 0.0)
        u = jnp.clip((s - s_lo) / (s_hi - s_lo), 0.0, 1.0)
        w = u * u * (3.0 - 2.0 * u)
        bracket = dahlem_buck_bracket(s, s_hi, root=root)
        return ((1.0 - w) * bracket + w * term) * (s * s)

    def _band(self):
        half = 0.5 * math.radians(self.width_deg)
        return (math.sin(math.radians(c.DAHLEM_BUCK_SWITCH_DEG) - half),
                math.sin(math.radians(c.DAHLEM_BUCK_SWITCH_DEG) + half))

    def root_argument(self, sin_delta, term):
        """cos^2 of the capped impact angle [-] (the bracket's square root)."""
        return dahlem_buck_root_argument(jnp.maximum(jnp.asarray(sin_delta), 0.0), self._band()[1])


class AbstractNewtonian(AbstractPressureModel):
    """Newtonian impact theory: Cp = K sin^2(delta) on windward panels, 0 leeward; subclasses give K.

    The per-panel formula (and its local-flow form) is the same for every K; `ModifiedNewtonian`
    (K = K(M), Eq. 2) and `Newtonian` (K = 2) differ only in `condition_term`.
    """

    def cp_from_term(self, sin_delta, term):
        """Cp = K s^2 [-] for s = sin(delta) > 0, else 0."""
        s = jnp.maximum(jnp.asarray(sin_delta), 0.0)
        return term * (s * s)

    def cp_local(self, nu, u2, term):
        """|u|^2 Cp(nu / |u|) = K max(nu, 0)^2 [-] (the local speed cancels)."""
        nu = jnp.maximum(jnp.asarray(nu), 0.0)
        return term * (nu * nu)


class ModifiedNewtonian(AbstractNewtonian):
    """Modified Newtonian (Lees): Cp = K(M) sin^2(delta) on windward panels, 0 leeward.

    Example:
        >>> round(float(ModifiedNewtonian()(1.0, 10.0)), 6)  # K(10) at normal incidence
        1.831671
    """

    def condition_term(self, mach, *, gamma: float = c.GAMMA_AIR):
        """K(M) [-] (Eq. 2) for each condition."""
        return stagnation_pressure_coefficient(mach, gamma=gamma)


class Newtonian(AbstractNewtonian):
    """Classical Newtonian: Cp = 2 sin^2(delta) on windward panels, 0 leeward (Mach-free).

    Example:
        >>> float(Newtonian()(0.5, 10.0))
        0.5
    """

    def condition_term(self, mach, *, gamma: float = c.GAMMA_AIR):
        """The constant K = 2 [-], of the shape of `mach`."""
        return jnp.full(jnp.shape(mach), 2.0, jnp.result_type(mach, float))


class TangentCone(AbstractPressureModel):
    """Empirical tangent-cone correlation (HABP; Gentry, Smyth & Oliver 1973).

    M_n = (0.87 M - 0.554) sin(delta) + 0.53,  Cp = 48 M_n^2 sin^2(delta) / (23 M_n^2 - 5),
    bounded above by the stagnation value K(M) (a surface pressure cannot exceed the pitot
    pressure; the correlation overshoots it near delta = 90 deg at low supersonic Mach, where the
    tangent-cone idea no longer applies). Within 1.5% of exact Taylor-Maccoll cone pressures for
    Mach 6-20 and 5-15 deg cones (tests/test_pressure.py); tends to (48/23) sin^2(delta) in the
    hypersonic limit. Leeward panels get 0. Valid for M > 0.64, where the denominator stays
    >= 1.46.

    The per-condition term is the pair (0.87 M - 0.554, K(M)).

    Example:
        >>> round(float(TangentCone()(0.17364817766693, 10.0)), 4)  # 10 deg cone, Mach 10
        0.0668
    """

    def condition_term(self, mach, *, gamma: float = c.GAMMA_AIR):
        """(0.87 M - 0.554, K(M)) [-] for each condition."""
        a, b = c.TANGENT_CONE_COEFFS[0], c.TANGENT_CONE_COEFFS[1]
        m = jnp.asarray(mach, jnp.result_type(mach, float))
        return (a * m - b, stagnation_pressure_coefficient(m, gamma=gamma))

    def cp_from_term(self, sin_delta, term):
        """Cp [-] from sin(delta) [-] and the term (0.87 M - 0.554, K) [-]."""
        _, _, cc, d, e, f = c.TANGENT_CONE_COEFFS
        slope, k = term
        s = jnp.maximum(jnp.asarray(sin_delta), 0.0)
        mn2 = (slope * s + cc) ** 2
        s2 = s * s
        return jnp.minimum(d * mn2 * s2 / jnp.maximum(e * mn2 - f, 1e-3), k)


PRESSURE_MODELS: dict[str, type[AbstractPressureModel]] = {
    "dahlem-buck": DahlemBuck,
    "modified-newtonian": ModifiedNewtonian,
    "newtonian": Newtonian,
    "tangent-cone": TangentCone,
}
"""CLI names of the pressure models."""


def pressure_model_from_name(name: str) -> AbstractPressureModel:
    """The pressure model called `name` (one of `PRESSURE_MODELS`).

    Raises:
        PrahvInputError: unknown name.

    Example:
        >>> pressure_model_from_name("newtonian")
        Newtonian()
    """
    try:
        return PRESSURE_MODELS[name]()
    except KeyError:
        raise PrahvInputError(
            f"unknown pressure model {name!r} (valid: {', '.join(PRESSURE_MODELS)})"
        ) from None

