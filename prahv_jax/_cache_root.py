"""The one cache-root setting of the package: ``$PRAHV_CACHE_DIR``.

Cached fits (`prahv_jax._models`) live in `cache_root()`, JAX's persistent compilation cache and
the serialised glide programs (`prahv_jax._trajectory._compile_cache`) in ``cache_root()/jax``;
each part is kept within a size budget (`prahv_jax._result_cache`,
`prahv_jax._trajectory._program_store`, `_xla_cache`). Every part is keyed by the code's
fingerprint (`prahv_jax._source_fingerprint`) besides its inputs (JAX's cache by JAX's own key):
an entry written by other code is never served.
"""

from __future__ import annotations

import os
from pathlib import Path

#: The cache files kept directly in `cache_root()`, by file-name pattern: the Eq. 8 fits
#: (`prahv_jax._models`), the 6-DOF tables and their fits (`prahv_jax._six_dof._fitted_aero`) and
#: the glide plans of the 6-DOF loop (`prahv_jax._six_dof._workflow`). Each is keyed by a hash of
#: its inputs and of the code's fingerprint, a few kB to 1.4 MB, kept within
#: `prahv_jax._result_cache.DEFAULT_RESULT_CACHE_MAX_BYTES`; ``prahv cache`` reports and clears them.
CACHE_FILE_PATTERNS = ("fit-*.json", "six-dof-tables-*.nc", "six-dof-fit-*.json", "plan-*.json")


def cache_root() -> Path:
    """``$PRAHV_CACHE_DIR``, else ``$XDG_CACHE_HOME/prahv_jax``, else ``~/.cache/prahv_jax`` [path].

    Example:
        >>> cache_root().name in ("prahv_jax",) or "PRAHV_CACHE_DIR" in os.environ
        True
    """
    if os.environ.get("PRAHV_CACHE_DIR"):
        return Path(os.environ["PRAHV_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "prahv_jax"
