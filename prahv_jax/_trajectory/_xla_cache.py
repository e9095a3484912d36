"""JAX's persistent compilation cache, kept within a size budget, and the cache folder it shares.

`enable_compilation_cache` points JAX's cache at a folder (``cache_root()/jax``), where JAX writes
one file per compiled program, ``NAME-HASH-cache`` (and ``NAME-HASH-atime`` beside it when JAX's
own eviction is on); the program store (`_program_store`) lives in its ``prahv_programs``
sub-folder. JAX never removes an entry by default, so the folder grew without bound (6,800
entries, 290 MB, after a few days of this project's tests and benchmarks).

Why not JAX's own bound, ``jax_compilation_cache_max_size``: on every entry it writes, JAX's
least-recently-used cache (``jax._src.lru_cache``) lists the whole folder and reads every entry's
``-atime`` stamp under a file lock: 17-28 us per entry, 0.12-0.19 s per compile written into this
machine's 6,800-entry cache (2026-12-16, 2 cores loaded), and a test run that enables the cache
writes hundreds of compiles; worse, the entries of a cache written without it (every existing
one) have no stamp, on which its eviction raises, so that no new entry is written at all. Instead
`bound_xla_cache` (called by `enable_compilation_cache`) prunes the folder when an application
turns the cache on, at most once per `PRUNE_INTERVAL_SECONDS` per folder unless the budget is
smaller than last time (a stamp file's mtime and text: one ``stat`` and one small read
otherwise), with the program store's eviction (`prahv_jax._disk_budget`):
whole entries, least recently used first, to `DEFAULT_XLA_CACHE_MAX_BYTES` (512 MiB) by default.
JAX's reads do not touch its files, so an entry's recency is the later of its mtime and atime:
under Linux's default ``relatime`` a read sets the atime when it is older than the mtime or than
a day, so the order is good to a day (by write time only on a ``noatime`` mount). The folder can
therefore exceed its budget by what one interval of compiles adds. A JAX process that reads an
entry while another prunes it gets a read error, which JAX reports as a warning before it
compiles the program afresh (and writes it again).
"""

from __future__ import annotations

import os
import time
from pathlib import Path

from .._disk_budget import CacheEntry, entry_totals, evict_least_recent, remove_files, scan_entries
from ._program_store import DEFAULT_MAX_DISK_BYTES, entry_key, program_store_folder, prune_program_store

#: Default size budget of JAX's persistent cache [bytes] (`enable_compilation_cache`).
DEFAULT_XLA_CACHE_MAX_BYTES = 512 * 2**20

#: `bound_xla_cache` prunes a folder at most once per this interval [s].
PRUNE_INTERVAL_SECONDS = 3600.0

_STAMP = ".prahv_pruned"
_SUFFIXES = ("-cache", "-atime")


def xla_entry_key(name: str) -> str | None:
    """The JAX cache entry a file name belongs to (``NAME-HASH``), or None for any other file.

    Args:
        name: the file name (no folder).

    Example:
        >>> xla_entry_key("jit_f-0a1b-cache"), xla_entry_key("jit_f-0a1b-atime"), xla_entry_key(".lockfile")
        ('jit_f-0a1b', 'jit_f-0a1b', None)
    """
    if name.startswith(".") or not name.endswith(_SUFFIXES):
        return None
    return name[: -len("-cache")]


def _xla_entries(folder) -> list[CacheEntry]:
    return scan_entries(folder, xla_entry_key, use_atime=True)


def prune_xla_cache(folder: str | os.PathLike, *, max_bytes: int) -> dict:
    """Prune JAX's persistent cache in `folder` to `max_bytes`, least recently used entries first.

    Args:
        folder: the cache folder (``jax_compilation_cache_dir``).
        max_bytes: the budget [bytes].

    Returns:
        What was removed: ``entries`` [-], ``files`` [-] and ``bytes`` [bytes].

    Example:
        >>> prune_xla_cache("/nonexistent", max_bytes=0)
        {'entries': 0, 'files': 0, 'bytes': 0}
    """
    return entry_totals(evict_least_recent(_xla_entries(folder), max_bytes))


def bound_xla_cache(folder: str | os.PathLike, *, max_bytes: int = DEFAULT_XLA_CACHE_MAX_BYTES,
                    interval: float = PRUNE_INTERVAL_SECONDS) -> dict | None:
    """Prune JAX's persistent cache in `folder` to `max_bytes` unless it was pruned to as little in the last `interval`.

    Args:
        folder: the cache folder.
        max_bytes: the budget [bytes].
        interval: how long a pruning holds [s] (0: prune now); a smaller budget than the last
            one prunes at once.

    Returns:
        What was removed (`prune_xla_cache`), or None when it was not yet due.
    """
    stamp = Path(folder) / _STAMP  # its mtime: when the folder was last pruned; its text: to what budget
    try:
        if time.time() - stamp.stat().st_mtime < interval and int(stamp.read_text() or -1) <= max_bytes:
            return None
    except (OSError, ValueError):  # never pruned, or a damaged stamp (or an unreadable folder: nothing found below)
        pass
    try:
        stamp.write_text(str(int(max_bytes)))
    except OSError:  # a read-only cache: nothing can be removed either
        return None
    return prune_xla_cache(folder, max_bytes=max_bytes)


def xla_cache_usage(folder: str | os.PathLike) -> dict:
    """What JAX's persistent cache in `folder` holds (its sub-folders, the program store among them, not counted).

    Args:
        folder: the cache folder.

    Returns:
        ``folder``; ``entries`` and ``files`` [-]; ``bytes`` [bytes].
    """
    return {"folder": str(folder), **entry_totals(_xla_entries(folder))}


def clear_xla_cache(folder: str | os.PathLike) -> dict:
    """Remove every entry of JAX's persistent cache in `folder`.

    Args:
        folder: the cache folder.

    Returns:
        What was removed: ``entries`` [-], ``files`` [-] and ``bytes`` [bytes].
    """
    entries = _xla_entries(folder)
    n, b = remove_files(f for e in entries for f in e.files)
    return {"entries": len(entries), "files": n, "bytes": b}


def prune_cache_folder(folder: str | os.PathLike, *, max_bytes: int | None = None) -> dict:
    """Prune the program store and JAX's cache of one folder (``prahv cache prune``).

    Args:
        folder: the cache folder (`enable_compilation_cache`'s).
        max_bytes: the budget of the two together, least recently used entries first across
            both [bytes]; None: each within its own default (`DEFAULT_MAX_DISK_BYTES`,
            `DEFAULT_XLA_CACHE_MAX_BYTES`).

    Returns:
        What was removed from each: ``programs`` and ``xla``, each with ``entries`` [-],
        ``files`` [-] and ``bytes`` [bytes].
    """
    store = program_store_folder(folder)
    if max_bytes is None:
        programs = prune_program_store(store, max_bytes=DEFAULT_MAX_DISK_BYTES)
        xla = prune_xla_cache(folder, max_bytes=DEFAULT_XLA_CACHE_MAX_BYTES)
    else:
        tagged = [CacheEntry("p" + e.key, e.files, e.size, e.used) for e in scan_entries(store, entry_key)]
        tagged += [CacheEntry("x" + e.key, e.files, e.size, e.used) for e in _xla_entries(folder)]
        evicted = evict_least_recent(tagged, max_bytes)
        xla = entry_totals([e for e in evicted if e.key[0] == "x"])
        programs = entry_totals([e for e in evicted if e.key[0] == "p"])
        rest = prune_program_store(store, max_bytes=2**62)  # the hints of removed keys, stale temporaries
        programs = {k: programs[k] + rest[k] for k in programs}
    return {"programs": programs, "xla": xla}
