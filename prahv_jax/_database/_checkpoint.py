"""The sweep's checkpoint store: a manifest of the inputs and one atomically written file per chunk.

A sweep with ``path=FILE.nc`` keeps ``FILE.nc.partial/manifest.json`` (every input that determines
the result, and the fingerprint of the code that writes the chunks, `SOURCE_KEY`: chunks of other
code are never resumed, `prahv_jax._checkpoint_state`) and ``chunk_NNNNN.npz`` files;
`database_hash` is the short hash of the same inputs (without the code: a cache keyed by it adds
the code itself, as `prahv_jax._models.fitted_panel_model` does).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .._atomic import atomic_path
from .._checkpoint_state import SOURCE_KEY
from .._source_fingerprint import source_fingerprint
from ._grid import SweepGrid
from ._layout import DATABASE_VARIABLES, FORMAT_VERSION, _jsonable_attrs

def _chunks(n_mach: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(i, min(i + chunk_size, n_mach)) for i in range(0, n_mach, chunk_size)]


def _manifest(grid: SweepGrid, chunk_size: int, attrs: Mapping) -> dict:
    return {
        "format": FORMAT_VERSION,
        "grid": grid.as_dict(),
        "chunk_size": int(chunk_size),
        "attrs": json.loads(json.dumps(_jsonable_attrs(attrs), sort_keys=True)),
        SOURCE_KEY: source_fingerprint(),
    }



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
