"""The cached results in `cache_root()` kept within a size budget, least recently used first.

The fits, 6-DOF tables and plans (`prahv_jax._cache_root.CACHE_FILE_PATTERNS`) are keyed by their
inputs and by the code's fingerprint (`prahv_jax._source_fingerprint`), so every change of the
code leaves the previous code's entries behind, never to be read by this code again (a 6-DOF
table file is 1.4 MB). A writer calls `bound_result_cache` after each write: the folder's cache
files beyond `DEFAULT_RESULT_CACHE_MAX_BYTES` are removed, least recently used first, never the
one just written; a reader `touch`-es the entry it serves (its recency). Each file is its own
entry (`prahv_jax._disk_budget`, which also makes it safe beside other processes: a reader that
loses a race recomputes its entry). The scan lists one folder of a few dozen files, after a
computation of seconds, so it runs on every write.
"""

from __future__ import annotations

import fnmatch
import os
from pathlib import Path

from ._cache_root import CACHE_FILE_PATTERNS
from ._disk_budget import CacheEntry, check_budget, evict_least_recent, scan_entries
from ._disk_budget import touch as touch  # the readers' recency stamp, re-exported for them

DEFAULT_RESULT_CACHE_MAX_BYTES: int = 128 * 2**20
"""Budget of the cached results in the cache root [bytes]: about 90 versions of the 6-DOF tables."""


def result_entry_key(name: str) -> str | None:
    """The entry a file name in the cache root belongs to: itself when it is a cached result
    (`CACHE_FILE_PATTERNS`), else None (temporaries, the ``jax`` folder, foreign files).

    Example:
        >>> result_entry_key("fit-paper-0123456789abcdef.json"), result_entry_key(".fit-x.json.tmp1")
        ('fit-paper-0123456789abcdef.json', None)
    """
    return name if any(fnmatch.fnmatchcase(name, p) for p in CACHE_FILE_PATTERNS) else None


def bound_result_cache(written: str | os.PathLike, *, max_bytes: int = DEFAULT_RESULT_CACHE_MAX_BYTES) -> list[CacheEntry]:
    """Keep the cached results beside `written` within `max_bytes` (module docstring).

    Args:
        written: the cache file just written (never removed; it counts towards the total).
        max_bytes: the budget [bytes].

    Returns:
        The entries removed, least recently used first.

    Example:
        >>> bound_result_cache("/nonexistent/fit-paper-0.json")
        []
    """
    max_bytes = check_budget("max_bytes", max_bytes)
    p = Path(written)
    return evict_least_recent(scan_entries(p.parent, result_entry_key), max_bytes, keep=[p.name])
