"""Aero database: sweeps over Mach x alpha x elevator x altitude, NetCDF and MATLAB files.

A sweep evaluates an aero model on the outer product of four breakpoint vectors and stores the
result as an `xarray.Dataset` with dims ``(mach, alpha_deg, elevator_deg, altitude_km)`` and the
variables `DATABASE_VARIABLES`. The sweep machinery (`run_sweep`) is generic: it calls an
``evaluate_chunk(mach, alpha_deg, elevator_deg, altitude_km) -> {name: (nM, na, nd, nh) array}``
on blocks of Mach breakpoints, so any model can be swept (`panel_chunk_evaluator` for the panel
engine, `model_chunk_evaluator` for any `AbstractAeroModel`).

Files and resumption
--------------------
With ``path=FILE.nc`` the sweep checkpoints chunk by chunk into ``FILE.nc.partial/``: a
``manifest.json`` of every input that determines the result, and one ``chunk_NNNNN.npz`` per
block, each written atomically. A rerun with the same inputs loads the chunks already written and
computes only the rest, so an interrupted sweep (even SIGKILL) finishes with the same file
content as an uninterrupted one. The NetCDF file itself is written atomically (temporary file +
rename) and the checkpoint folder is removed on success. An existing output is not overwritten
unless ``force=True``; a checkpoint folder whose manifest does not match is an error unless
``force=True`` (then it is discarded).

MATLAB layout (``.mat``, for Simulink's n-D Lookup Table)
---------------------------------------------------------
Breakpoint vectors ``mach``, ``alpha_deg``, ``elevator_deg``, ``altitude_km`` (1 x n rows) and one
4-D table per variable (``CL``, ``CD``, ...) of size ``[n_mach n_alpha n_elevator n_altitude]``, so
``CL(i, j, k, l)`` is the value at ``mach(i), alpha_deg(j), elevator_deg(k), altitude_km(l)``:
in the n-D Lookup Table block set "Number of table dimensions" to 4, "Table data" to ``CL`` and
breakpoints 1..4 to ``mach``, ``alpha_deg``, ``elevator_deg``, ``altitude_km``. A struct ``info``
holds S_ref_m2, L_ref_m, x_cg and the other attributes; ``layout`` is this description.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable, Mapping
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from . import constants as c
from . import units
from ._aero._model import AbstractAeroModel
from ._atomic import atomic_path, atomic_write_text, check_overwrite
from ._errors import PrahvFailure, PrahvInputError
from ._validation import check_range

DIMS: tuple[str, str, str, str] = ("mach", "alpha_deg", "elevator_deg", "altitude_km")
DATABASE_VARIABLES: tuple[str, ...] = ("CL", "CD", "Cm", "CN", "CA", "CA_base", "CD_friction")
FORMAT_VERSION: int = 1
MAT_LAYOUT: str = (
    "4-D tables indexed (mach, alpha_deg, elevator_deg, altitude_km): T(i,j,k,l) is the value at "
    "mach(i), alpha_deg(j), elevator_deg(k), altitude_km(l); Simulink n-D Lookup Table: 4 dimensions, "
    "breakpoints 1..4 = mach, alpha_deg, elevator_deg, altitude_km. Mach [-], angles [deg], altitude [km]; "
    "coefficients on S_ref_m2 and L_ref_m in info."
)

# Limits a sweep grid must stay within (the paper's data-set envelope, SPEC section 2; the
# altitude up to the US76 model's top).
GRID_LIMITS: dict[str, tuple[float, float, str]] = {
    "mach": (2.0, 20.0, ""),
    "alpha_deg": (-10.0, 10.0, "deg"),
    "elevator_deg": (-20.0, 20.0, "deg"),
    "altitude_km": (0.0, c.US76_MAX_GEOMETRIC_ALTITUDE_M / units.KM, "km"),
}

ChunkEvaluator = Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray], Mapping[str, np.ndarray]]


def _arange_inclusive(start: float, stop: float, step: float) -> np.ndarray:
    n = int(np.floor((stop - start) / step + 1e-9)) + 1
    return start + step * np.arange(n)


class SweepGrid(eqx.Module):
    """Breakpoint vectors of a sweep (static, hashable).

    Attributes:
        mach: Mach breakpoints [-], increasing.
        alpha_deg: angle-of-attack breakpoints [deg], increasing.
        elevator_deg: elevator breakpoints [deg], increasing.
        altitude_km: altitude breakpoints [km], increasing.

    Example:
        >>> g = grid_by_name("paper")
        >>> g.size
        278103
    """

    mach: tuple[float, ...] = eqx.field(static=True)
    alpha_deg: tuple[float, ...] = eqx.field(static=True)
    elevator_deg: tuple[float, ...] = eqx.field(static=True)
    altitude_km: tuple[float, ...] = eqx.field(static=True)

    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(n_mach, n_alpha, n_elevator, n_altitude)."""
        return (len(self.mach), len(self.alpha_deg), len(self.elevator_deg), len(self.altitude_km))

    @property
    def size(self) -> int:
        """Number of flight conditions."""
        return int(np.prod(self.shape))

    def arrays(self) -> dict[str, np.ndarray]:
        """Breakpoints as float64 NumPy arrays keyed by dim name."""
        return {d: np.asarray(getattr(self, d), dtype=np.float64) for d in DIMS}

    def as_dict(self) -> dict[str, list[float]]:
        """Breakpoints as plain lists (for manifests and JSON)."""
        return {d: [float(v) for v in getattr(self, d)] for d in DIMS}


def make_grid(
    *,
    mach: np.ndarray | None = None,
    alpha_deg: np.ndarray | None = None,
    elevator_deg: np.ndarray | None = None,
    altitude_km: np.ndarray | None = None,
    base: str = "paper",
) -> SweepGrid:
    """A validated sweep grid: the named `base` grid with any breakpoint vector replaced.

    Args:
        mach: Mach breakpoints [-] (2..20).
        alpha_deg: angle-of-attack breakpoints [deg] (-10..10).
        elevator_deg: elevator breakpoints [deg] (-20..20).
        altitude_km: altitude breakpoints [km] (0..86).
        base: ``"paper"`` or ``"coarse"`` (see `grid_by_name`).

    Returns:
        A `SweepGrid` with sorted, unique breakpoints.

    Raises:
        PrahvInputError: values outside the envelope, empty vectors or an unknown base.
    """
    g = grid_by_name(base)
    given = {"mach": mach, "alpha_deg": alpha_deg, "elevator_deg": elevator_deg, "altitude_km": altitude_km}
    out = {}
    for d in DIMS:
        v = g.arrays()[d] if given[d] is None else np.atleast_1d(np.asarray(given[d], dtype=np.float64))
        if v.size == 0:
            raise PrahvInputError(f"{d}: need at least one breakpoint")
        lo, hi, unit = GRID_LIMITS[d]
        check_range(d, v, lo, hi, unit=unit)
        v = np.unique(np.round(v, 12))
        out[d] = tuple(float(x) for x in v)
    return SweepGrid(**out)


def grid_by_name(name: str) -> SweepGrid:
    """Named sweep grids.

    ``paper``: Mach 2:20:1, alpha -10:10:1 deg, elevator -20:20:1 deg, altitude 0:80:5 km
    (19 x 21 x 41 x 17 = 278,103 conditions). ``coarse`` (for CI and the fast ``fit`` model):
    Mach 2:20:3, alpha -10:10:2 deg, elevator -20:20:5 deg, altitude 0:80:20 km
    (7 x 11 x 9 x 5 = 3,465 conditions).

    Args:
        name: ``"paper"`` or ``"coarse"``.

    Returns:
        The `SweepGrid`.

    Example:
        >>> grid_by_name("coarse").shape
        (7, 11, 9, 5)
    """
    if name == "paper":
        specs = (c.PAPER_GRID_MACH, c.PAPER_GRID_ALPHA_DEG, c.PAPER_GRID_ELEVATOR_DEG, c.PAPER_GRID_ALTITUDE_KM)
    elif name == "coarse":
        specs = ((2.0, 20.0, 3.0), (-10.0, 10.0, 2.0), (-20.0, 20.0, 5.0), (0.0, 80.0, 20.0))
    else:
        raise PrahvInputError(f"unknown grid {name!r}; valid: 'paper', 'coarse'")
    return SweepGrid(**{d: tuple(float(x) for x in _arange_inclusive(*s)) for d, s in zip(DIMS, specs)})


# --- chunk evaluators -----------------------------------------------------------------------


def _derived_body_axes(cl, cd, alpha_deg):
    a = np.deg2rad(alpha_deg)
    cn = cl * np.cos(a) + cd * np.sin(a)
    ca = cd * np.cos(a) - cl * np.sin(a)
    return cn, ca


def model_chunk_evaluator(model: AbstractAeroModel) -> ChunkEvaluator:
    """Chunk evaluator for any `AbstractAeroModel` (e.g. the paper model).

    CL, CD, Cm come from the model; CN and CA are the body-axis resolution
    ``CN = CL cos a + CD sin a``, ``CA = CD cos a - CL sin a``. A generic model does not split base
    drag and skin friction, so CA_base and CD_friction are 0 (attribute ``components`` says so).

    Args:
        model: aero model.

    Returns:
        ``evaluate(mach, alpha_deg, elevator_deg, altitude_km) -> {name: (nM, na, nd, nh)}``.
    """
    import jax

    @jax.jit
    def _coeffs(m, a, d, h):
        co = model.coefficients(m, a * units.DEG, d * units.DEG, h * units.KM)
        return co.CL, co.CD, co.Cm

    def evaluate(mach, alpha_deg, elevator_deg, altitude_km):
        m, a, d, h = np.meshgrid(mach, alpha_deg, elevator_deg, altitude_km, indexing="ij")
        cl, cd, cm = (np.asarray(v, dtype=np.float64) for v in _coeffs(*(jnp.asarray(x) for x in (m, a, d, h))))
        cn, ca = _derived_body_axes(cl, cd, a)
        zeros = np.zeros_like(cl)
        return {"CL": cl, "CD": cd, "Cm": cm, "CN": cn, "CA": ca, "CA_base": zeros, "CD_friction": zeros}

    return evaluate


def _get(obj, name):
    if isinstance(obj, Mapping):
        return obj[name]
    return getattr(obj, name)


def panel_chunk_evaluator(model) -> ChunkEvaluator:
    """Chunk evaluator for the panel engine's grid fast path ``panel_grid``.

    Args:
        model: a `PanelAeroModel`.

    Returns:
        ``evaluate(mach, alpha_deg, elevator_deg, altitude_km) -> {name: (nM, na, nd, nh)}`` in SI
        internally (radians, metres), every `DATABASE_VARIABLES` entry filled.
    """
    from ._aero._panel_model import panel_grid

    def evaluate(mach, alpha_deg, elevator_deg, altitude_km):
        out = panel_grid(
            model,
            jnp.asarray(mach, dtype=float),
            jnp.asarray(alpha_deg, dtype=float) * units.DEG,
            jnp.asarray(elevator_deg, dtype=float) * units.DEG,
            jnp.asarray(altitude_km, dtype=float) * units.KM,
        )
        return {k: np.asarray(_get(out, k), dtype=np.float64) for k in DATABASE_VARIABLES}

    return evaluate


# --- the sweep ------------------------------------------------------------------------------


def _chunks(n_mach: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(i, min(i + chunk_size, n_mach)) for i in range(0, n_mach, chunk_size)]


def _manifest(grid: SweepGrid, chunk_size: int, attrs: Mapping) -> dict:
    return {
        "format": FORMAT_VERSION,
        "grid": grid.as_dict(),
        "chunk_size": int(chunk_size),
        "attrs": json.loads(json.dumps(_jsonable_attrs(attrs), sort_keys=True)),
    }


def _jsonable_attrs(attrs: Mapping) -> dict:
    out = {}
    for k, v in attrs.items():
        if isinstance(v, (np.generic,)):
            v = v.item()
        if isinstance(v, np.ndarray):
            v = v.tolist()
        out[str(k)] = v
    return out


def _netcdf_attrs(attrs: Mapping) -> dict:
    """Attributes NetCDF can store: numbers and strings; anything else as a JSON string."""
    out = {}
    for k, v in _jsonable_attrs(attrs).items():
        if isinstance(v, bool):
            out[k] = int(v)
        elif isinstance(v, (int, float, str)):
            out[k] = v
        else:
            out[k + "_json"] = json.dumps(v, sort_keys=True)
    return out


def _partial_dir(path: Path) -> Path:
    return path.with_name(path.name + ".partial")


def _save_chunk(folder: Path, index: int, values: Mapping[str, np.ndarray]) -> None:
    target = folder / f"chunk_{index:05d}.npz"
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **{k: np.asarray(values[k], dtype=np.float64) for k in DATABASE_VARIABLES})
            f.flush()
            os.fsync(f.fileno())


def _load_chunk(folder: Path, index: int, expected_shape) -> dict[str, np.ndarray] | None:
    target = folder / f"chunk_{index:05d}.npz"
    if not target.exists():
        return None
    try:
        with np.load(target) as z:
            out = {k: np.array(z[k]) for k in DATABASE_VARIABLES}
    except Exception:  # noqa: BLE001 - a damaged chunk is recomputed
        return None
    if any(v.shape != expected_shape for v in out.values()):
        return None
    return out


def build_dataset(grid: SweepGrid, values: Mapping[str, np.ndarray], attrs: Mapping):
    """Assemble the `xarray.Dataset` of a sweep.

    Args:
        grid: breakpoints.
        values: name -> (nM, na, nd, nh) arrays for every `DATABASE_VARIABLES` entry.
        attrs: dataset attributes (numbers/strings; others stored as ``<name>_json``).

    Returns:
        The dataset (float64).
    """
    import xarray as xr

    coords = {d: (d, v) for d, v in grid.arrays().items()}
    ds = xr.Dataset(
        {k: (DIMS, np.asarray(values[k], dtype=np.float64)) for k in DATABASE_VARIABLES},
        coords=coords,
        attrs=_netcdf_attrs(attrs),
    )
    ds["mach"].attrs["units"] = "1"
    ds["alpha_deg"].attrs["units"] = "degree"
    ds["elevator_deg"].attrs["units"] = "degree"
    ds["altitude_km"].attrs["units"] = "km"
    descriptions = {
        "CL": "lift coefficient on S_ref",
        "CD": "drag coefficient on S_ref (pressure + base + friction)",
        "Cm": "pitching-moment coefficient about the centre of mass on S_ref L_ref, nose-up positive",
        "CN": "normal-force coefficient (body z) on S_ref",
        "CA": "axial-force coefficient (body -x) on S_ref, base drag included",
        "CA_base": "base-drag axial coefficient -Cp0 S_base / S_ref",
        "CD_friction": "skin-friction drag coefficient (Eq. 6)",
    }
    for k, text in descriptions.items():
        ds[k].attrs["long_name"] = text
        ds[k].attrs["units"] = "1"
    return ds


def run_sweep(
    evaluate_chunk: ChunkEvaluator,
    grid: SweepGrid,
    *,
    attrs: Mapping | None = None,
    path: str | os.PathLike | None = None,
    mat_path: str | os.PathLike | None = None,
    chunk_size: int = 1,
    force: bool = False,
    progress: bool = True,
    chunk_delay: float = 0.0,
    report: dict | None = None,
):
    """Evaluate `evaluate_chunk` over `grid`, chunk by chunk, optionally resumable on disk.

    Args:
        evaluate_chunk: ``f(mach, alpha_deg, elevator_deg, altitude_km) -> {name: array}`` with
            arrays of shape (len(mach), n_alpha, n_elevator, n_altitude); inputs in Mach [-],
            [deg], [deg], [km].
        grid: the breakpoints.
        attrs: attributes describing the model (S_ref_m2, L_ref_m, x_cg, geometry, ...); they
            enter the checkpoint manifest, so a rerun with other inputs never mixes chunks.
        path: NetCDF output (h5netcdf). With a path the sweep checkpoints to ``path.partial/``.
        mat_path: optional MATLAB ``.mat`` output (layout in the module docstring).
        chunk_size: Mach breakpoints per chunk.
        force: overwrite existing outputs and discard a mismatched checkpoint.
        progress: show a tqdm progress bar on stderr.
        chunk_delay: seconds to sleep after each chunk (throttling; tests use it to interrupt).
        report: when a dict is given it receives ``chunks``, ``chunks_resumed`` and
            ``chunk_seconds`` (wall time of each computed chunk, first one including compilation).

    Returns:
        The `xarray.Dataset`.

    Raises:
        PrahvInputError: an output exists without `force`, or a checkpoint of other inputs.

    Example:
        >>> from prahv_jax import paper_model
        >>> ds = run_sweep(model_chunk_evaluator(paper_model()), grid_by_name("coarse"), progress=False)
        >>> ds["CL"].dims
        ('mach', 'alpha_deg', 'elevator_deg', 'altitude_km')
    """
    if chunk_size < 1:
        raise PrahvInputError(f"chunk_size must be >= 1, got {chunk_size}")
    attrs = dict(attrs or {})
    attrs.setdefault("prahv_database_format", FORMAT_VERSION)
    # JAX's float precision enters the manifest, so a float32 checkpoint never resumes a float64 run.
    attrs.setdefault("compute_dtype", jnp.dtype(jnp.result_type(float)).name)
    out_path = Path(path) if path is not None else None
    mat = Path(mat_path) if mat_path is not None else None
    for p in (out_path, mat):
        if p is not None:
            check_overwrite(p, force=force)
    manifest = _manifest(grid, chunk_size, attrs)
    folder = None
    if out_path is not None:
        folder = _partial_dir(out_path)
        mfile = folder / "manifest.json"
        if folder.exists():
            try:
                old = json.loads(mfile.read_text())
            except (OSError, ValueError):
                old = None
            if old != manifest:
                if not force:
                    raise PrahvInputError(
                        f"{folder} holds a checkpoint of a sweep with other inputs; rerun the same command "
                        "to resume it, delete the folder, or pass --force (force=True) to start over"
                    )
                shutil.rmtree(folder)
        folder.mkdir(parents=True, exist_ok=True)
        if not mfile.exists():
            atomic_write_text(mfile, json.dumps(manifest, sort_keys=True, indent=1))
    arrays = grid.arrays()
    shape = grid.shape
    values = {k: np.empty(shape, dtype=np.float64) for k in DATABASE_VARIABLES}
    blocks = _chunks(shape[0], chunk_size)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(blocks), desc="sweep", unit="chunk", leave=False)
    resumed, seconds = 0, []
    try:
        for index, (i0, i1) in enumerate(blocks):
            cshape = (i1 - i0,) + shape[1:]
            chunk = _load_chunk(folder, index, cshape) if folder is not None else None
            if chunk is not None:
                resumed += 1
            else:
                t0 = time.perf_counter()
                raw = evaluate_chunk(arrays["mach"][i0:i1], arrays["alpha_deg"], arrays["elevator_deg"], arrays["altitude_km"])
                chunk = {k: np.asarray(raw[k], dtype=np.float64).reshape(cshape) for k in DATABASE_VARIABLES}
                seconds.append(time.perf_counter() - t0)
                bad = [k for k in DATABASE_VARIABLES if not np.all(np.isfinite(chunk[k]))]
                if bad:
                    raise PrahvFailure(
                        f"the model returned non-finite {', '.join(bad)} for Mach "
                        f"{arrays['mach'][i0]:g}..{arrays['mach'][i1 - 1]:g}; nothing was written for this chunk"
                    )
                if folder is not None:
                    _save_chunk(folder, index, chunk)
                if chunk_delay > 0:
                    time.sleep(chunk_delay)
            for k in DATABASE_VARIABLES:
                values[k][i0:i1] = chunk[k]
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    if report is not None:
        report.update(chunks=len(blocks), chunks_resumed=resumed, chunk_seconds=seconds)
    ds = build_dataset(grid, values, attrs)
    if out_path is not None:
        save_netcdf(ds, out_path, force=True)
    if mat is not None:
        save_mat(ds, mat, force=True)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
    return ds


def save_netcdf(ds, path: str | os.PathLike, *, force: bool = False) -> Path:
    """Write a database to NetCDF-4 (h5netcdf engine) atomically.

    Args:
        ds: the dataset.
        path: output file.
        force: overwrite an existing file.

    Returns:
        The path.
    """
    p = check_overwrite(path, force=force)
    with atomic_path(p) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")
    return p


def save_mat(ds, path: str | os.PathLike, *, force: bool = False) -> Path:
    """Write a database as a MATLAB ``.mat`` file for Simulink n-D lookup tables, atomically.

    Args:
        ds: the dataset.
        path: output file.
        force: overwrite an existing file.

    Returns:
        The path.
    """
    import scipy.io

    p = check_overwrite(path, force=force)
    content = {d: np.asarray(ds[d].values, dtype=np.float64)[None, :] for d in DIMS}
    for k in DATABASE_VARIABLES:
        content[k] = np.asarray(ds[k].transpose(*DIMS).values, dtype=np.float64)
    content["layout"] = MAT_LAYOUT
    info = {}
    for k, v in ds.attrs.items():
        key = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in str(k))[:63]
        info[key] = v
    content["info"] = info
    with atomic_path(p) as tmp:
        with open(tmp, "wb") as f:
            scipy.io.savemat(f, content, do_compression=True, oned_as="row")
    return p


def load_database(path: str | os.PathLike):
    """Open a prahv aero database (NetCDF) into memory and check it is one.

    Args:
        path: a file written by `run_sweep` / ``prahv sweep``.

    Returns:
        The `xarray.Dataset` (loaded, file closed).

    Raises:
        PrahvInputError: missing, unreadable or foreign file (not a prahv database).

    Example:
        >>> ds = load_database("paper.nc")   # doctest: +SKIP
    """
    import xarray as xr

    p = Path(path)
    if not p.is_file():
        raise PrahvInputError(f"database file {p} does not exist")
    try:
        with xr.open_dataset(p, engine="h5netcdf") as f:
            ds = f.load()
    except Exception as exc:  # noqa: BLE001 - any reader failure is a bad input file
        raise PrahvInputError(f"{p} is not a readable NetCDF-4 file ({type(exc).__name__})") from None
    if "prahv_database_format" not in ds.attrs:
        raise PrahvInputError(f"{p} is not a prahv aero database (no prahv_database_format attribute)")
    missing = [d for d in DIMS if d not in ds.dims] + [v for v in ("CL", "CD", "Cm") if v not in ds]
    if missing:
        raise PrahvInputError(f"{p} is not a complete prahv aero database (missing {missing})")
    return ds


def database_hash(grid: SweepGrid, attrs: Mapping) -> str:
    """Short SHA-256 of a sweep's inputs (grid and model attributes), e.g. for cache keys.

    Args:
        grid: breakpoints.
        attrs: model attributes.

    Returns:
        16 hex digits.
    """
    text = json.dumps({"grid": grid.as_dict(), "attrs": _jsonable_attrs(attrs)}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
