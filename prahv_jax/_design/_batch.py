"""Design batches: a family of geometries, each with its own aero database, alone or over many processes.

A batch is a list of `GeometryParams` (an outer product of varied fields, `geometry_family`, or
an explicit list, `family_from_json`) and one sweep grid. `run_design_batch` writes
``OUT_DIR/geometry_NNNNN.nc`` per geometry (the same database `prahv sweep` writes for that shape,
with `run_sweep`'s chunk checkpoints, so an interrupted geometry resumes mid-sweep) and
``OUT_DIR/batch.json``, the index: every geometry's parameters, file and input hash.

Several processes (`prahv_jax._distributed.Cluster`): geometry g is computed, swept and written
by process ``g % N`` alone, so each file is assembled by the process that computed it (no central
assembly of 10,000 files) and is bitwise the file a single process writes; process 0 writes the
index once every process reports its geometries done. A geometry whose file already exists
with the same inputs is not recomputed (a rerun after an interruption does only what is
missing, with any N).

The code is part of the inputs: the index's digest and each file's ``batch_input_hash`` include
the code's fingerprint (`prahv_jax._source_fingerprint.source_fingerprint`), which the index and
the files also record (``source_fingerprint``, ``prahv_jax_source_fingerprint``). A batch folder
or a geometry file written by other code is refused with a message that says so, or recomputed
with ``force``: one batch never mixes two codes' databases.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from .. import constants as c
from .._atomic import atomic_write_text
from .._database import panel_chunk_evaluator, run_sweep
from .._distributed import Cluster, input_digest, single_process
from .._errors import PrahvInputError
from .._geometry._parameters import GeometryParams, validate_params
from .._models import panel_attrs, panel_model
from .._source_fingerprint import source_fingerprint
from .._version import __version__

BATCH_FORMAT: int = 1
INDEX_NAME: str = "batch.json"

_FLOAT_FIELDS = tuple(f.name for f in dataclasses.fields(GeometryParams) if f.name != "fin_layout")


def geometry_file_name(index: int) -> str:
    """``geometry_NNNNN.nc``: the database file of geometry `index` in a batch folder."""
    return f"geometry_{index:05d}.nc"


def geometry_family(vary: Mapping[str, Sequence[float]], *, base: GeometryParams | None = None) -> list[GeometryParams]:
    """The outer product of varied geometry fields around a base shape.

    Args:
        vary: field name of `GeometryParams` -> values, in the field's SI unit (lengths [m],
            ``fin_sweep`` [rad], ratios and ``n`` [-]); the first field varies slowest.
        base: the shape the other fields come from (default the paper vehicle).

    Returns:
        The geometries, each checked with `validate_params`.

    Raises:
        PrahvInputError: an unknown field, an empty value list, or an invalid shape.

    Example:
        >>> [g.n for g in geometry_family({"n": [0.6, 0.75]})]
        [0.6, 0.75]
    """
    base = GeometryParams() if base is None else base
    names = list(vary)
    for name in names:
        if name not in _FLOAT_FIELDS:
            raise PrahvInputError(f"unknown geometry field {name!r}; valid: {', '.join(_FLOAT_FIELDS)}")
        if len(vary[name]) == 0:
            raise PrahvInputError(f"{name}: need at least one value")
    family = []
    for values in itertools.product(*(vary[n] for n in names)):
        family.append(validate_params(dataclasses.replace(base, **{n: float(v) for n, v in zip(names, values)})))
    if not family:
        raise PrahvInputError("an empty design batch: give at least one geometry")
    return family


def family_from_json(path: str | os.PathLike) -> list[GeometryParams]:
    """Geometries from a JSON file: a list of objects of `GeometryParams` fields (SI units).

    Each object overrides the paper vehicle's fields, e.g. ``[{"n": 0.6}, {"n": 0.7, "fin_span": 0.6}]``.

    Raises:
        PrahvInputError: an unreadable file, not a non-empty list of objects, unknown fields,
            non-numbers or an invalid shape.

    Example:
        >>> family = family_from_json("family.json")  # doctest: +SKIP
    """
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise PrahvInputError(f"cannot read the geometry family {p}: {type(exc).__name__}") from None
    if not isinstance(data, list) or not data or not all(isinstance(d, dict) for d in data):
        raise PrahvInputError(f"{p}: expected a non-empty JSON list of objects of geometry fields")
    out = []
    for i, d in enumerate(data):
        unknown = sorted(set(d) - set(_FLOAT_FIELDS))
        if unknown:
            raise PrahvInputError(f"{p}: geometry {i}: unknown field(s) {', '.join(unknown)}; valid: {', '.join(_FLOAT_FIELDS)}")
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in d.values()):
            raise PrahvInputError(f"{p}: geometry {i}: every value must be a finite number")
        out.append(validate_params(dataclasses.replace(GeometryParams(), **{k: float(v) for k, v in d.items()})))
    return out


def _geometry_dict(params: GeometryParams) -> dict:
    return {f: float(np.asarray(getattr(params, f))) for f in _FLOAT_FIELDS}


def _index_header(grid, settings: Mapping) -> dict:
    return {"format": BATCH_FORMAT, "grid": grid.as_dict(), "settings": dict(settings)}


def _existing_state(path: Path, expected_hash: str) -> tuple[str, str]:
    """What `path` holds, and the code fingerprint it records: ``same`` (a readable database of
    exactly these inputs, attribute ``batch_input_hash``), ``other_code`` (a database written by
    other code) or ``other``."""
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            code = str(ds.attrs.get("prahv_jax_source_fingerprint", ""))
            if str(ds.attrs.get("batch_input_hash", "")) == expected_hash:
                return "same", code
    except Exception:  # noqa: BLE001 - an unreadable file is not a finished geometry
        return "other", ""
    return ("other_code" if code != source_fingerprint() else "other"), code


def _other_code(fingerprint) -> str:
    return (f"written by other prahv_jax code (source fingerprint {str(fingerprint)[:12] or 'none'}, "
            f"this code's {source_fingerprint()[:12]})")


def run_design_batch(
    family: Sequence[GeometryParams],
    grid,
    *,
    out_dir: str | os.PathLike,
    resolution: str = "coarse",
    pressure_model: str = "dahlem-buck",
    x_cg: float = c.PAPER_XCG_FRACTION,
    chunk_size: int = 1,
    force: bool = False,
    cluster: Cluster | None = None,
    progress: bool = False,
) -> dict:
    """Sweep every geometry of a family into its own database file; several processes share the family.

    Args:
        family: the geometries (`geometry_family`, `family_from_json`).
        grid: the sweep grid (`make_grid`, `grid_by_name`), the same for every geometry.
        out_dir: folder of the batch (shared by all processes); created if missing.
        resolution: panel mesh resolution (``coarse``, ``default``, ``fine``).
        pressure_model: pressure-model name.
        x_cg: centre of mass as a fraction of the body length [-].
        chunk_size: Mach breakpoints per checkpoint chunk of each sweep.
        force: overwrite geometry files of other inputs and an index of another batch.
        cluster: this process's place in the job (default: alone).
        progress: progress bar per sweep.

    Returns:
        A summary: ``geometries``, ``computed`` and ``resumed`` (this process's), ``files``
        (this process's), ``index`` (path of batch.json, process 0 only) and ``seconds``.

    Raises:
        PrahvInputError: an empty family, a folder holding another batch (without `force`),
            or a geometry file of other inputs (without `force`); on every process alike.

    Example:
        >>> from prahv_jax import grid_by_name
        >>> s = run_design_batch(geometry_family({"n": [0.6, 0.8]}), grid_by_name("coarse"), out_dir="batch")  # doctest: +SKIP
    """
    cluster = single_process() if cluster is None else cluster
    if len(family) == 0:
        raise PrahvInputError("an empty design batch: give at least one geometry")
    t0 = time.perf_counter()
    folder = Path(out_dir)
    settings = {"resolution": resolution, "pressure_model": pressure_model, "x_cg": float(x_cg), "chunk_size": int(chunk_size)}
    header = _index_header(grid, settings)
    geometries = [_geometry_dict(p) for p in family]
    dtype = jnp.dtype(jnp.result_type(float)).name
    code = source_fingerprint()
    digest = input_digest({"header": header, "geometries": geometries, "version": __version__, "dtype": dtype, "code": code})

    def prepare():
        if folder.exists() and not folder.is_dir():
            raise PrahvInputError(f"--out-dir {folder} is a file, not a folder")
        index = folder / INDEX_NAME
        if index.exists() and not force:
            try:
                old = json.loads(index.read_text())
                same, old_code = old.get("digest") == digest, old.get("source_fingerprint")
            except (OSError, ValueError, AttributeError):
                same, old_code = False, code
            if not same and old_code != code:
                raise PrahvInputError(f"{folder} holds a design batch {_other_code(old_code)}: its databases cannot be "
                                      "mixed with this code's; choose another --out-dir or pass --force to recompute them")
            if not same:
                raise PrahvInputError(f"{folder} holds another design batch ({INDEX_NAME}); choose another --out-dir or pass --force")
        folder.mkdir(parents=True, exist_ok=True)

    cluster.on_leader("batch-prepare", prepare, digest=digest)
    computed, resumed, files = [], [], []

    def sweep_geometry(g: int) -> None:
        path = folder / geometry_file_name(g)
        files.append(str(path))
        expected = input_digest({"header": header, "geometry": geometries[g], "version": __version__, "dtype": dtype, "code": code})
        state, old_code = _existing_state(path, expected) if path.exists() else ("absent", "")
        if state == "same":
            resumed.append(g)
            return
        if state == "other_code" and not force:
            raise PrahvInputError(f"{path} holds a database {_other_code(old_code)}; pass --force to recompute it")
        if path.exists() and not force:
            raise PrahvInputError(f"{path} holds a database of other inputs; pass --force to overwrite it")
        model = panel_model(resolution=resolution, x_cg=x_cg, pressure_model=pressure_model, params=family[g])
        attrs = panel_attrs(model, resolution=resolution, pressure_model=pressure_model, x_cg=x_cg, params=family[g])
        attrs["creation_inputs"] = {"command": "design batch", "batch_index": g, **settings}
        attrs["batch_input_hash"] = expected
        run_sweep(panel_chunk_evaluator(model), grid, attrs=attrs, path=path, chunk_size=chunk_size,
                  force=force, progress=progress)
        computed.append(g)

    cluster.each("batch-geometries", len(family), sweep_geometry, leader_first=True)

    def write_index() -> Path:
        entries = [{"index": g, "file": geometry_file_name(g), "geometry": geometries[g]} for g in range(len(family))]
        missing = [e["file"] for e in entries if not (folder / e["file"]).is_file()]
        if missing:
            raise PrahvInputError(
                f"process 0 cannot see {len(missing)} geometry file(s) the others wrote ({missing[0]}, ...): "
                "--out-dir must be one folder shared by every process"
            )
        index_path = folder / INDEX_NAME
        atomic_write_text(index_path, json.dumps({**header, "digest": digest, "source_fingerprint": code, "geometries": entries}, indent=1))
        return index_path

    index_path = cluster.on_leader("batch-index", write_index)
    return {
        "geometries": len(family),
        "computed": computed,
        "resumed": resumed,
        "files": files,
        "index": None if index_path is None else str(index_path),
        "seconds": time.perf_counter() - t0,
    }
