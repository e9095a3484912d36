"""Size budgets for cache folders: files grouped into entries, the least recently used evicted first.

A cache entry is one or more files that belong together (the program store's executable and
exported program of one key; JAX's ``-cache`` file and its ``-atime`` stamp); its recency is the
newest modification time of its files, which the readers refresh when they use an entry
(`touch`: reading a file does not change its mtime, and its atime is unreliable under
``relatime``/``noatime`` mounts). `evict_least_recent` removes whole entries, oldest first, until
the folder is within its budget, never one named in ``keep`` (the entry just written).

Every step tolerates other processes working in the same folder: a file that vanishes between the
listing and its ``stat`` or its removal is skipped (another process evicted it first), and a
reader that loses the race finds the entry missing and rebuilds it, as it does for an entry never
written. Hand-written: the standard library has no size-bounded folder, `diskcache` keeps its
entries in an SQLite database rather than as the plain files that `jax.export` and
`serialize_executable` read, and JAX's own least-recently-used cache (``jax._src.lru_cache``) is
private and knows only its own file layout.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Iterable
from pathlib import Path

from ._errors import PrahvInputError


@dataclasses.dataclass(frozen=True)
class CacheEntry:
    """Files of one cache entry, evicted together.

    Attributes:
        key: the entry's name in its folder [-].
        files: its files' paths (strings: a folder of thousands of entries is listed in half the time).
        size: their total size [bytes].
        used: when it was last used: the newest modification time of its files (or access
            time: `scan_entries`) [s since the epoch].
    """

    key: str
    files: tuple[str, ...]
    size: int
    used: float


def check_budget(name: str, value) -> int:
    """A size budget as an int, or a one-line error.

    Args:
        name: the option's name, for the message.
        value: the budget [bytes]: a whole number, 0 or more.

    Raises:
        PrahvInputError: `value` is not a whole number of bytes, or is negative.

    Example:
        >>> check_budget("max_bytes", 2**20)
        1048576
    """
    if isinstance(value, bool) or not hasattr(value, "__index__"):
        raise PrahvInputError(f"{name} must be a whole number of bytes, got {value!r}")
    if int(value) < 0:
        raise PrahvInputError(f"{name} must be 0 or more bytes, got {int(value)}")
    return int(value)


def touch(path: str | os.PathLike) -> None:
    """Mark a cache file as used now (its mtime); a file another process removed is left alone.

    Args:
        path: the file.
    """
    try:
        os.utime(path)
    except OSError:  # evicted meanwhile, or a read-only cache: recency is only a hint
        pass


def scan_entries(folder: str | os.PathLike, key_of: Callable[[str], str | None], *, use_atime: bool = False) -> list[CacheEntry]:
    """The entries of `folder` (not recursive), grouped by ``key_of(file name)``.

    Args:
        folder: the cache folder (a missing one has no entries).
        key_of: the entry a file name belongs to, or None for a file that is no entry's.
        use_atime: a file's recency is the later of its mtime and its atime (for a cache whose
            reader does not `touch` it: under Linux's default ``relatime`` a read sets the atime
            when it is older than the mtime or than a day, so recency is then good to a day).

    Returns:
        The entries, least recently used first.
    """
    groups: dict[str, list[tuple[Path, int, float]]] = {}
    try:
        listing = list(os.scandir(folder))
    except OSError:
        return []
    for item in listing:
        key = key_of(item.name)
        if key is None:
            continue
        try:
            if not item.is_file(follow_symlinks=False):
                continue
            st = item.stat(follow_symlinks=False)
        except OSError:  # removed by another process since the listing
            continue
        used = max(st.st_mtime, st.st_atime) if use_atime else st.st_mtime
        groups.setdefault(key, []).append((item.path, st.st_size, used))
    entries = [
        CacheEntry(key, tuple(f for f, _, _ in files), sum(s for _, s, _ in files), max(m for _, _, m in files))
        for key, files in groups.items()
    ]
    return sorted(entries, key=lambda e: (e.used, e.key))


def entry_totals(entries: Iterable[CacheEntry]) -> dict:
    """``entries`` [-], ``files`` [-] and ``bytes`` [bytes] of a list of entries (what a prune removed, what a folder holds).

    Example:
        >>> entry_totals([CacheEntry("k", ("a", "b"), 10, 0.0)])
        {'entries': 1, 'files': 2, 'bytes': 10}
    """
    entries = list(entries)
    return {"entries": len(entries), "files": sum(len(e.files) for e in entries), "bytes": sum(e.size for e in entries)}


def remove_files(paths: Iterable[str | os.PathLike]) -> tuple[int, int]:
    """Remove files, skipping those already gone or not removable.

    Args:
        paths: the files.

    Returns:
        ``(files, size)``: how many were removed [-] and their total size [bytes].
    """
    count = size = 0
    for p in paths:
        try:
            n = os.stat(p, follow_symlinks=False).st_size
            os.unlink(p)
        except OSError:  # gone already (another process), or not ours to remove
            continue
        count += 1
        size += n
    return count, size


def evict_least_recent(entries: list[CacheEntry], max_bytes: int, *, keep: Iterable[str] = ()) -> list[CacheEntry]:
    """Remove whole entries, least recently used first, until their total is within `max_bytes`.

    Args:
        entries: the folder's entries (`scan_entries`).
        max_bytes: the budget [bytes].
        keep: keys never removed (the entry just written); they count towards the total.

    Returns:
        The entries removed, in the order they were.
    """
    keep = set(keep)
    total = sum(e.size for e in entries)
    removed = []
    for entry in sorted(entries, key=lambda e: (e.used, e.key)):
        if total <= max_bytes:
            break
        if entry.key in keep:
            continue
        remove_files(entry.files)
        total -= entry.size  # a file another process removed first is gone all the same
        removed.append(entry)
    return removed


def stale_temporary_files(folder: str | os.PathLike, *, older_than: float) -> list[Path]:
    """Temporary files of interrupted atomic writes (`prahv_jax._atomic`: ``.NAME.*.tmp*``) in `folder`.

    Args:
        folder: the folder (not recursive).
        older_than: only those last modified longer ago than this [s] (a younger one may be
            another process's write in progress).

    Returns:
        Their paths.
    """
    out = []
    now = time.time()
    try:
        listing = list(os.scandir(folder))
    except OSError:
        return out
    for item in listing:
        if not (item.name.startswith(".") and ".tmp" in item.name):
            continue
        try:
            if item.is_file(follow_symlinks=False) and now - item.stat(follow_symlinks=False).st_mtime > older_than:
                out.append(Path(item.path))
        except OSError:
            continue
    return out


def folder_usage(folder: str | os.PathLike, *, exclude: Iterable[str | os.PathLike] = ()) -> tuple[int, int]:
    """Total size and number of the files under `folder`, recursively.

    Args:
        folder: the folder (a missing one is empty).
        exclude: sub-folders not counted.

    Returns:
        ``(files, size)``: their number [-] and total size [bytes].
    """
    skip = {os.path.abspath(p) for p in exclude}
    count = size = 0
    for top, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if os.path.abspath(os.path.join(top, d)) not in skip]
        for name in files:
            try:
                size += os.stat(os.path.join(top, name), follow_symlinks=False).st_size
            except OSError:
                continue
            count += 1
    return count, size
