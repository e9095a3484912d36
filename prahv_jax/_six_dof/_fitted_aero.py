"""The default flight aerodynamics: issue 14's fitted 6-DOF model of the panel engine's tables.

Chain (every link the project's own): the panel engine (`PanelAeroModel.six_dof_coefficients`,
coarse mesh, moment reference at the uniform solid's centre of mass, SPEC section 7) is tabulated
over the flight envelope (`prahv_jax._database._six_dof_tables.six_dof_tables`: static tables,
per-channel control increments, damping derivatives) and fitted by cross-validated polynomials
(`prahv_jax._fit._six_dof.fit_six_dof`). The fit is a pure JAX function, a few hundred flops per
evaluation, so thousands of flights can call it at every integration step; the panel engine itself
(`PanelSixDofAero`) costs ~10^4 times more and serves as the reference it is checked against.

Envelope of the flight tables (`FLIGHT_GRID`): Mach 4-12, alpha -4..16 deg, beta -6..6 deg,
altitude 0-60 km, channel deflections -30..30 deg (the mesh's fin travel, `GeometryParams`). The
tables are cached as NetCDF and their fit as JSON in the user cache folder (`_models.cache_dir`),
keyed by the grid, the mesh resolution, the moment reference and the code's fingerprint
(`prahv_jax._source_fingerprint.source_fingerprint`: a change of the panel engine, the tables, the
fit or a library computes them afresh, never serving the old code's); building them once costs
about a quarter of a minute on the coarse mesh (float64 whatever the caller's mode), the fit a few
seconds.

`LongitudinalSixDofView` exposes the pitch plane of any 6-DOF model (beta = 0, no rates, pitch
channel = the paper's elevator) as an `AbstractAeroModel`, so the glide optimiser of issue 6 plans
with the same aerodynamics the 6-DOF flies: CL = CN cos(alpha) - CA sin(alpha),
CD = CA cos(alpha) + CN sin(alpha).
"""

from __future__ import annotations

import hashlib
import json

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import units
from .._aero._fin_mixing import channels_from_fins, fins_from_channels
from .._aero._model import AbstractAeroModel, AeroCoefficients, Envelope
from .._database._six_dof_files import load_six_dof_database, save_six_dof_netcdf
from .._database._six_dof_tables import PanelSixDofEvaluator, make_six_dof_grid, six_dof_tables
from .._errors import PrahvInputError
from .._fit._six_dof import SixDofFittedModel, TermFit, fit_six_dof
from .._geometry._assembly import build_mesh
from .._geometry._mass_properties import mass_properties
from .._geometry._quantities import mesh_properties
from .._atomic import atomic_write_text
from .._models import cache_dir, panel_attrs, panel_model
from .._result_cache import bound_result_cache, touch
from .._source_fingerprint import source_fingerprint
from ._aero6 import AbstractSixDofAero, SixDofCoefficients

FLIGHT_GRID: dict[str, tuple[float, ...]] = {
    "mach": (4.0, 6.0, 8.0, 10.0, 12.0),
    "alpha_deg": tuple(float(a) for a in np.arange(-4.0, 16.1, 2.0)),
    "beta_deg": (-6.0, -3.0, 0.0, 3.0, 6.0),
    "altitude_km": tuple(float(h) for h in np.arange(0.0, 60.1, 10.0)),
    "delta_deg": tuple(float(d) for d in np.arange(-30.0, 30.1, 5.0)),
}
"""Breakpoints of the flight tables (module docstring): Mach [-], alpha, beta [deg], altitude [km],
channel deflection [deg]."""


class FittedSixDofAero(AbstractSixDofAero):
    """A `SixDofFittedModel` (issue 14) behind the 6-DOF interface: fins mixed to the pitch, yaw
    and roll channels the tables were built on (`channels_from_fins`).

    Attributes:
        model: the fitted model. s_ref: [m^2]. l_ref: [m] (the tables').
        envelope: `Envelope` of the tables it was fitted to (SI, rad; elevator = channel range).

    Example:
        >>> callable(FittedSixDofAero)
        True
    """

    model: SixDofFittedModel
    s_ref: float
    l_ref: float
    envelope: Envelope = eqx.field(static=True)

    def coefficients6(self, mach, alpha, beta, altitude, rates_hat, fins):
        co = self.model(mach, alpha, beta, altitude, channels_from_fins(fins), rates_hat)
        return SixDofCoefficients(*(co[..., i] for i in range(6)))


class LongitudinalSixDofView(AbstractAeroModel):
    """The pitch plane of a 6-DOF model as an `AbstractAeroModel` (module docstring).

    Attributes:
        six_dof: the `AbstractSixDofAero`. s_ref [m^2], l_ref [m]: its references.
        validity: validity box (SI, rad), returned by `envelope`.

    Example:
        >>> callable(LongitudinalSixDofView)
        True
    """

    six_dof: AbstractSixDofAero
    s_ref: float
    l_ref: float
    validity: Envelope = eqx.field(static=True)

    @property
    def envelope(self) -> Envelope:
        """Range of conditions the view is valid in (SI, rad)."""
        return self.validity

    def coefficients(self, mach, alpha, elevator, altitude):
        mach, alpha, elevator, altitude = jnp.broadcast_arrays(*(jnp.asarray(x, dtype=float) for x in (mach, alpha, elevator, altitude)))
        co = self.six_dof.coefficients6(mach, alpha, jnp.zeros_like(alpha), altitude, jnp.zeros(alpha.shape + (3,)), fins_from_channels(elevator))
        ca, sa = jnp.cos(alpha), jnp.sin(alpha)
        return AeroCoefficients(CL=co.CN * ca - co.CA * sa, CD=co.CA * ca + co.CN * sa, Cm=co.Cm)


def longitudinal_view(aero: FittedSixDofAero) -> LongitudinalSixDofView:
    """`LongitudinalSixDofView` of a fitted 6-DOF model, with its tables' envelope.

    Example:
        >>> callable(longitudinal_view)
        True
    """
    return LongitudinalSixDofView(six_dof=aero, s_ref=aero.s_ref, l_ref=aero.l_ref, validity=aero.envelope)


def geometric_x_cg(*, resolution: str = "coarse") -> float:
    """x of the uniform solid's centre of mass as a fraction of the body length [-] (SPEC section 7).

    Example:
        >>> 0.6 < geometric_x_cg() < 0.64
        True
    """
    mesh = build_mesh(resolution=resolution)
    return float(mass_properties(mesh, 1.0).center_of_mass[0]) / float(mesh_properties(mesh).length)


def _key(grid, resolution, x_cg) -> str:
    """16 hex digits of the tables' and fit's inputs and `source_fingerprint` (module docstring)."""
    body = [{k: list(map(float, v)) for k, v in sorted(grid.items())}, resolution, round(float(x_cg), 12), source_fingerprint()]
    return hashlib.sha256(json.dumps(body).encode()).hexdigest()[:16]


_TERM_STATS = ("r2", "rms_residual", "max_abs_residual", "cv_rms", "data_rms")


def _term_to_dict(t: TermFit) -> dict:
    return {"name": t.name, "basis": [list(m) for m in t.basis], "coefficients": np.asarray(t.coefficients).tolist(),
            **{k: getattr(t, k) for k in _TERM_STATS}}


def _term_from_dict(d: dict) -> TermFit:
    return TermFit(d["name"], tuple(tuple(int(i) for i in m) for m in d["basis"]), jnp.asarray(d["coefficients"], dtype=float),
                   *(d[k] for k in _TERM_STATS))


def _model_to_json(m: SixDofFittedModel) -> str:
    return json.dumps({"static": [_term_to_dict(t) for t in m.static],
                       "increments": [[_term_to_dict(t) for t in ts] for ts in m.increments],
                       "damping": [[_term_to_dict(t) for t in ts] for ts in m.damping], "s_ref": m.s_ref, "l_ref": m.l_ref})


def _model_from_json(text: str) -> SixDofFittedModel:
    d = json.loads(text)
    return SixDofFittedModel(
        static=tuple(_term_from_dict(t) for t in d["static"]),
        increments=tuple(tuple(_term_from_dict(t) for t in ts) for ts in d["increments"]),
        damping=tuple(tuple(_term_from_dict(t) for t in ts) for ts in d["damping"]),
        s_ref=float(d["s_ref"]), l_ref=float(d["l_ref"]),
    )


def flight_tables(*, resolution: str = "coarse", x_cg: float | None = None, grid: dict | None = None, use_cache: bool = True):
    """The panel engine's 6-DOF tables over the flight envelope (module docstring), cached.

    Args:
        resolution: panel mesh resolution. x_cg: moment reference as a fraction of the body
            length [-] (default `geometric_x_cg`). grid: breakpoints like `FLIGHT_GRID`.
        use_cache: read and write the cache folder.

    Returns:
        The 6-DOF `xarray.Dataset`.

    Example:
        >>> # ds = flight_tables()
    """
    x_cg = geometric_x_cg(resolution=resolution) if x_cg is None else float(x_cg)
    grid = dict(FLIGHT_GRID if grid is None else grid)
    path = cache_dir() / f"six-dof-tables-{_key(grid, resolution, x_cg)}.nc"
    if use_cache and path.is_file():
        try:
            ds = load_six_dof_database(path)
            touch(path)  # its recency, for the cache's size budget (`_result_cache`)
            return ds
        except PrahvInputError:
            pass  # a damaged cache entry is rebuilt
    with jax.enable_x64(True):  # the tables are float64 whatever the caller's mode (the mirror checks are at 1e-8)
        model = panel_model(resolution=resolution, x_cg=x_cg)
        attrs = panel_attrs(model, resolution=resolution, pressure_model="dahlem-buck", x_cg=x_cg)
        ds = six_dof_tables(PanelSixDofEvaluator(model), make_six_dof_grid(**grid), attrs=attrs)
    if use_cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            save_six_dof_netcdf(ds, path, force=True)
            bound_result_cache(path)  # older codes' tables are never read again: the folder stays bounded
        except OSError:
            pass  # a read-only cache folder only costs time
    return ds


def fitted_six_dof_aero(*, resolution: str = "coarse", x_cg: float | None = None, grid: dict | None = None, use_cache: bool = True) -> FittedSixDofAero:
    """The default flight aerodynamics: `fit_six_dof` of `flight_tables` (module docstring), cached as JSON.

    Args:
        resolution: panel mesh resolution. x_cg: moment reference as a fraction of the body
            length [-] (default `geometric_x_cg`). grid: breakpoints like `FLIGHT_GRID`.
        use_cache: read and write the cache folder.

    Returns:
        A `FittedSixDofAero`.

    Example:
        >>> # aero = fitted_six_dof_aero(); aero.coefficients6(8.0, 0.05, 0.0, 30e3, jnp.zeros(3), jnp.zeros(4))
    """
    grid = dict(FLIGHT_GRID if grid is None else grid)
    x_cg = geometric_x_cg(resolution=resolution) if x_cg is None else float(x_cg)
    path = cache_dir() / f"six-dof-fit-{_key(grid, resolution, x_cg)}.json"
    model = None
    if use_cache and path.is_file():
        try:
            model = _model_from_json(path.read_text())
            touch(path)
        except (OSError, ValueError, KeyError, TypeError):
            model = None  # a damaged cache entry is refitted
    if model is None:
        model = fit_six_dof(flight_tables(resolution=resolution, x_cg=x_cg, grid=grid, use_cache=use_cache)).model
        if use_cache:
            try:
                atomic_write_text(path, _model_to_json(model))
                bound_result_cache(path)
            except OSError:
                pass
    deg, km = units.DEG, units.KM
    env = Envelope(
        mach=(min(grid["mach"]), max(grid["mach"])), alpha=(min(grid["alpha_deg"]) * deg, max(grid["alpha_deg"]) * deg),
        elevator=(min(grid["delta_deg"]) * deg, max(grid["delta_deg"]) * deg), altitude=(min(grid["altitude_km"]) * km, max(grid["altitude_km"]) * km),
    )
    return FittedSixDofAero(model=model, s_ref=model.s_ref, l_ref=model.l_ref, envelope=env)

