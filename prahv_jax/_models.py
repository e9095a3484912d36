"""The project's own aero models behind the names ``panel`` and ``fit`` (`_model_resolver.aero_model_by_name`).

- ``panel``: the panel engine on the default geometry (`GeometryParams()`), x_cg = 0.7 L.
- ``fit``: the paper-form (Eq. 8) least-squares fit of the project's own panel database on the
  ``coarse`` grid (`grid_by_name`), at the requested mesh resolution. The fitted coefficients are
  cached as JSON under the user cache folder (``$PRAHV_CACHE_DIR``, else
  ``$XDG_CACHE_HOME/prahv_jax``, else ``~/.cache/prahv_jax``), keyed by a hash of every input
  (grid, geometry, mesh resolution, pressure model, x_cg, basis) and of the code that computes it
  (`prahv_jax._source_fingerprint.source_fingerprint`: the package's source and library
  versions), so only the first call pays for the mesh, the sweep and the fit, and a fit computed
  by other code (an edited panel engine, fit or sweep) is never served. A cache hit builds no
  panel model.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from . import constants as c
from ._aero._model import Envelope
from ._atomic import atomic_write_text
from ._cache_root import cache_root
from ._errors import PrahvInputError
from ._fit._polynomial import PolynomialAeroModel
from ._aero._panel_model import PanelAeroModel
from ._aero._pressure import pressure_model_from_name
from ._geometry._parameters import GeometryParams
from ._validation import check_range
from ._result_cache import bound_result_cache, touch
from ._source_fingerprint import source_fingerprint
from ._version import __version__
from ._database import database_hash, grid_by_name, panel_chunk_evaluator, run_sweep

RESOLUTIONS: tuple[str, str, str] = ("coarse", "default", "fine")


def cache_dir() -> Path:
    """Folder for cached fits: `prahv_jax._cache_root.cache_root` (``$PRAHV_CACHE_DIR``) [path]."""
    return cache_root()


def panel_model(
    *,
    resolution: str = "coarse",
    x_cg: float = c.PAPER_XCG_FRACTION,
    pressure_model: str = "dahlem-buck",
    params=None,
):
    """The panel aero model of a geometry (default `GeometryParams()`).

    Args:
        resolution: mesh resolution name of the panel engine (``coarse``, ``default``, ``fine``).
        x_cg: centre of mass as a fraction of the body length [-].
        pressure_model: pressure-model name (`PRESSURE_MODELS`).
        params: `GeometryParams` (default the paper vehicle).

    Returns:
        A `PanelAeroModel`.
    """
    return _make_panel_model(resolution=resolution, x_cg=x_cg, pressure_model=pressure_model, params=params)


def _make_panel_model(*, resolution, x_cg, pressure_model, params):

    if resolution not in RESOLUTIONS:
        raise PrahvInputError(f"unknown resolution {resolution!r}; valid: {', '.join(RESOLUTIONS)}")
    check_range("x_cg", x_cg, 0.0, 1.0, unit="of the body length")
    params = GeometryParams() if params is None else params
    return PanelAeroModel(params, resolution=resolution, x_cg=x_cg, pressure_model=pressure_model_from_name(pressure_model))


def _geometry_dict(params) -> dict:
    out = {}
    for f in dataclasses.fields(params):
        v = getattr(params, f.name)
        out[f.name] = v if isinstance(v, str) else float(np.asarray(v))
    return out


def panel_attrs(model, *, resolution: str, pressure_model: str, x_cg: float, params=None) -> dict:
    """Database attributes describing a panel model (references, geometry, mesh, code).

    The code is recorded twice, as provenance: ``prahv_jax_version`` and
    ``prahv_jax_source_fingerprint`` (`source_fingerprint`, which tells apart two codes of one
    version).

    Args:
        model: a `PanelAeroModel`.
        resolution: its mesh resolution name.
        pressure_model: its pressure-model name.
        x_cg: its centre of mass as a fraction of the body length [-].
        params: its `GeometryParams` (default the paper vehicle).

    Returns:
        Dict of attributes (numbers, strings, nested dicts for the geometry).
    """
    return {
        "model": "panel",
        "S_ref_m2": float(np.asarray(model.s_ref)),
        "L_ref_m": float(np.asarray(model.l_ref)),
        "x_cg": float(x_cg),
        "x_cg_m": float(x_cg * np.asarray(model.body_length)),
        "z_cg_m": float(np.asarray(model.z_cg)),
        "body_length_m": float(np.asarray(model.body_length)),
        "S_wet_m2": float(np.asarray(model.s_wet)),
        "S_base_m2": float(np.asarray(model.s_base)),
        "triangles": int(model.n_tri),
        "resolution": resolution,
        "pressure_model": pressure_model,
        "base_drag": int(model.base_drag),
        "friction": int(model.friction),
        "geometry": _geometry_dict(GeometryParams() if params is None else params),
        "prahv_jax_version": __version__,
        "prahv_jax_source_fingerprint": source_fingerprint(),
    }


def _body_hash(body: dict) -> str:
    """SHA-256 of a cache record without its own hash (canonical JSON)."""
    import hashlib

    text = json.dumps({k: v for k, v in body.items() if k != "sha256"}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _model_to_json(model: PolynomialAeroModel, stats: dict) -> str:
    env = model.envelope
    body = json.loads(json.dumps(
        {
            "basis_cl": [list(m) for m in model.basis_cl],
            "basis_cd": [list(m) for m in model.basis_cd],
            "basis_cm": [list(m) for m in model.basis_cm],
            "coef_cl": [float(v) for v in model.coef_cl],
            "coef_cd": [float(v) for v in model.coef_cd],
            "coef_cm": [float(v) for v in model.coef_cm],
            "s_ref": float(model.s_ref),
            "l_ref": float(model.l_ref),
            "envelope": {k: list(getattr(env, k)) for k in ("mach", "alpha", "elevator", "altitude")},
            "name": model.name,
            "statistics": stats,
        }
    ))
    body["sha256"] = _body_hash(body)  # verified on read: an edited cache entry is recomputed
    return json.dumps(body, indent=1)


def _model_from_json(text: str) -> PolynomialAeroModel:
    d = json.loads(text)
    if d.get("sha256") != _body_hash(d):
        raise ValueError("cache entry fails its content check")
    return PolynomialAeroModel(
        basis_cl=tuple(tuple(m) for m in d["basis_cl"]),
        basis_cd=tuple(tuple(m) for m in d["basis_cd"]),
        basis_cm=tuple(tuple(m) for m in d["basis_cm"]),
        coef_cl=jnp.asarray(d["coef_cl"]),
        coef_cd=jnp.asarray(d["coef_cd"]),
        coef_cm=jnp.asarray(d["coef_cm"]),
        s_ref=d["s_ref"],
        l_ref=d["l_ref"],
        valid=Envelope(**{k: tuple(v) for k, v in d["envelope"].items()}),
        name=d["name"],
    )


def fit_cache_path(*, resolution: str, x_cg: float, pressure_model: str, grid: str, basis: str) -> Path:
    """The cache file of a `fitted_panel_model` (arguments as there): ``fit-<basis>-<key>.json``.

    The key is `database_hash` of the grid and the other arguments plus `source_fingerprint`:
    any change of the package's source or of the libraries it computes with names another
    file, so a fit computed by other code is never served.

    Returns:
        The path in `cache_dir` [path] (it may not exist).

    Example:
        >>> fit_cache_path(resolution="coarse", x_cg=0.7, pressure_model="dahlem-buck", grid="coarse", basis="paper").suffix
        '.json'
    """
    inputs = {
        "geometry": _geometry_dict(GeometryParams()), "resolution": resolution, "pressure_model": pressure_model,
        "x_cg": float(x_cg), "basis": basis, "source_fingerprint": source_fingerprint(),
    }
    return cache_dir() / f"fit-{basis}-{database_hash(grid_by_name(grid), inputs)}.json"


def fitted_panel_model(
    *,
    resolution: str = "coarse",
    x_cg: float = c.PAPER_XCG_FRACTION,
    pressure_model: str = "dahlem-buck",
    grid: str = "coarse",
    basis: str = "paper",
    use_cache: bool = True,
) -> PolynomialAeroModel:
    """Least-squares fit of the project's own panel database (cached on disk).

    Args:
        resolution: mesh resolution of the panel model.
        x_cg: centre of mass as a fraction of the body length [-].
        pressure_model: pressure-model name.
        grid: sweep grid name (`grid_by_name`).
        basis: ``"paper"`` (Eq. 8) or ``"auto"`` (cross-validated).
        use_cache: read and write the cache folder (`cache_dir`).

    Returns:
        A `PolynomialAeroModel` on the panel model's S_ref and L_ref.

    The cache file is `fit_cache_path`: keyed by every other argument but `use_cache` and by
    the code's fingerprint (a fit computed by other code is computed afresh, never served); the
    entry's own SHA-256 is checked on read.
    """
    g = grid_by_name(grid)
    path = fit_cache_path(resolution=resolution, x_cg=x_cg, pressure_model=pressure_model, grid=grid, basis=basis)
    if use_cache and path.is_file():
        try:
            served = _model_from_json(path.read_text())
            touch(path)  # its recency, for the cache's size budget (`_result_cache`)
            return served
        except (OSError, ValueError, KeyError, TypeError):
            pass  # a damaged cache entry is recomputed
    model = panel_model(resolution=resolution, x_cg=x_cg, pressure_model=pressure_model)
    attrs = panel_attrs(model, resolution=resolution, pressure_model=pressure_model, x_cg=x_cg)
    ds = run_sweep(panel_chunk_evaluator(model), g, attrs=attrs, chunk_size=len(g.mach), progress=False)
    from ._fit._database_fit import fit_database  # lazy: scipy.stats is 0.9 s of CPU a sweep need not pay

    fitted = fit_database(ds, basis=basis, name=f"fit-{basis}")
    if use_cache:
        try:
            atomic_write_text(path, _model_to_json(fitted.model, fitted.as_dict()))
            bound_result_cache(path)  # older codes' entries are never read again: the folder stays bounded
        except OSError:
            pass  # a read-only cache folder only costs speed
    return fitted.model
