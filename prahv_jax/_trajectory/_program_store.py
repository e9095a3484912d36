"""The program store of a `ProgramCache` on disk, kept within a size budget.

Layout of ``folder/prahv_programs`` (`program_store_folder`): per program key (64 hex digits) the
compiled executable of each machine that built it, ``KEY-MACHINE.xlaexe``, and the exported
program, ``KEY.jaxexport``; ``hints/*.json`` lists the keys a command used last time
(`ProgramCache.prefetch`).

Every key hashes this package's source, so a code change or an upgrade leaves all the old
entries unused for good. The store is therefore bounded: after each entry it writes
(`write_entry`), it is pruned to its budget (`ProgramCache(max_disk_bytes=...)`, default
`DEFAULT_MAX_DISK_BYTES`, 512 MiB: ~120 glide solvers of ~4 MB; a store of a few days' work on
this project's machine held 390 MB) by `prune_program_store`: whole keys -- every executable and
the exported program of a key together -- least recently used first, never the key just
written; then the hint files none of whose keys is left, and temporary files of writes
interrupted more than `STALE_TEMPORARY_SECONDS` ago. A key's recency is its files' mtime, which
`read_entry` refreshes when an entry is used (a read alone changes no mtime).

Other processes may read and prune the same store at the same time: a file removed under a reader
makes `read_entry` return None, and the caller rebuilds the entry, as it does for one never
written; files another process removed first are skipped. The eviction itself is
`prahv_jax._disk_budget`'s, shared with JAX's persistent cache (`_xla_cache`).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from .._atomic import atomic_write_bytes
from .._disk_budget import entry_totals, evict_least_recent, remove_files, scan_entries, stale_temporary_files, touch

PROGRAMS_SUBDIR = "prahv_programs"
HINTS_SUBDIR = "hints"

#: Default size budget of a program store [bytes] (`ProgramCache`'s ``max_disk_bytes``).
DEFAULT_MAX_DISK_BYTES = 512 * 2**20

#: A temporary file of an atomic write older than this is an interrupted write's, removed when the
#: store is pruned [s] (a younger one may be another process's write in progress).
STALE_TEMPORARY_SECONDS = 3600.0

_SUFFIXES = (".xlaexe", ".jaxexport")


def program_store_folder(folder: str | os.PathLike) -> Path:
    """The program store of a cache folder (`ProgramCache(folder)`): ``folder/prahv_programs`` [path]."""
    return Path(folder) / PROGRAMS_SUBDIR


def entry_key(name: str) -> str | None:
    """The program key a store file name belongs to, or None (a hint, a temporary file, anything else).

    Args:
        name: the file name (no folder).

    Example:
        >>> entry_key("ab12-58d4df91193448b6.xlaexe"), entry_key("ab12.jaxexport"), entry_key(".ab12.jaxexport.x.tmp")
        ('ab12', 'ab12', None)
    """
    if name.startswith(".") or not name.endswith(_SUFFIXES):
        return None
    return name.rsplit(".", 1)[0].split("-", 1)[0]


def read_entry(file: str | os.PathLike) -> bytes | None:
    """The bytes of a store file, marked as used now; None when it is missing or unreadable.

    Args:
        file: the file.
    """
    try:
        data = Path(file).read_bytes()
    except OSError:  # never written, or evicted by another process: the caller rebuilds it
        return None
    touch(file)
    return data


def write_entry(file: str | os.PathLike, data: bytes, *, max_bytes: int) -> None:
    """Write a store file atomically, then prune the store to `max_bytes`, keeping the file's key.

    Args:
        file: the file, in the store folder.
        data: its contents.
        max_bytes: the store's budget [bytes].

    Raises:
        PrahvInputError: the file cannot be written (the caller decides whether that matters).
    """
    file = Path(file)
    atomic_write_bytes(file, data)
    key = entry_key(file.name)
    prune_program_store(file.parent, max_bytes=max_bytes, keep=() if key is None else (key,))


def _hint_files(store: Path) -> list[Path]:
    """The hint files of a store (not the temporary files of hints being written)."""
    try:
        return [h for h in (store / HINTS_SUBDIR).glob("*.json") if not h.name.startswith(".")]
    except OSError:  # no hints folder (or one removed meanwhile)
        return []


def _hint_keys(file: Path) -> list[str] | None:
    """The keys a hint file lists, or None when it is unreadable or not such a list."""
    try:
        keys = json.loads(file.read_text())
    except (OSError, ValueError):
        return None
    return [str(k) for k in keys] if isinstance(keys, list) else None


def _older(file: Path, t: float) -> bool:
    """Whether `file` was last written before `t` [s since the epoch] (a hint another process wrote
    after the scan may list a key the scan did not see)."""
    try:
        return file.stat().st_mtime < t - 1.0
    except OSError:
        return False


def _removed(entries: int = 0, files: int = 0, size: int = 0) -> dict:
    return {"entries": entries, "files": files, "bytes": size}


def prune_program_store(store: str | os.PathLike, *, max_bytes: int, keep=()) -> dict:
    """Prune a program store to `max_bytes`: least recently used keys first, then orphan hints and stale temporaries.

    Args:
        store: the store folder (`program_store_folder`).
        max_bytes: the budget of the entries [bytes] (hints and temporary files are not counted).
        keep: keys never removed (the entry just written).

    Returns:
        What was removed: ``entries`` (keys) [-], ``files`` [-] and ``bytes`` [bytes].

    Example:
        >>> prune_program_store("/nonexistent", max_bytes=0)
        {'entries': 0, 'files': 0, 'bytes': 0}
    """
    store = Path(store)
    scanned = time.time()
    entries = scan_entries(store, entry_key)
    evicted = evict_least_recent(entries, max_bytes, keep=keep)
    removed = entry_totals(evicted)
    left = {e.key for e in entries} - {e.key for e in evicted}
    hints = store / HINTS_SUBDIR
    orphans = [h for h in _hint_files(store) if not set(_hint_keys(h) or ()) & left and _older(h, scanned)]
    stale = stale_temporary_files(store, older_than=STALE_TEMPORARY_SECONDS)
    stale += stale_temporary_files(hints, older_than=STALE_TEMPORARY_SECONDS)
    n, b = remove_files(orphans + stale)
    return _removed(removed["entries"], removed["files"] + n, removed["bytes"] + b)


def program_store_usage(store: str | os.PathLike) -> dict:
    """What a program store holds.

    Args:
        store: the store folder (`program_store_folder`).

    Returns:
        ``folder``; ``entries`` (keys), ``executables``, ``exported``, ``hints`` and ``files``
        (everything, hints and temporaries included) [-]; ``bytes`` (everything) [bytes].
    """
    store = Path(store)
    entries = scan_entries(store, entry_key)
    names = [os.path.basename(f) for e in entries for f in e.files]
    hints = store / HINTS_SUBDIR
    hint_files = _hint_files(store)
    extra = stale_temporary_files(store, older_than=-1.0) + stale_temporary_files(hints, older_than=-1.0) + hint_files
    extra_size = 0
    for f in extra:
        try:
            extra_size += f.stat().st_size
        except OSError:
            continue
    return {
        "folder": str(store),
        "entries": len(entries),
        "executables": sum(n.endswith(".xlaexe") for n in names),
        "exported": sum(n.endswith(".jaxexport") for n in names),
        "hints": len(hint_files),
        "files": len(names) + len(extra),
        "bytes": sum(e.size for e in entries) + extra_size,
    }


def clear_program_store(store: str | os.PathLike) -> dict:
    """Remove every entry, hint and temporary file of a program store (the folders stay).

    Args:
        store: the store folder (`program_store_folder`).

    Returns:
        What was removed: ``entries`` (keys) [-], ``files`` [-] and ``bytes`` [bytes].
    """
    store = Path(store)
    entries = scan_entries(store, entry_key)
    hints = store / HINTS_SUBDIR
    files = [f for e in entries for f in e.files]
    files += stale_temporary_files(store, older_than=-1.0) + stale_temporary_files(hints, older_than=-1.0)
    files += _hint_files(store)
    n, b = remove_files(files)
    return _removed(len(entries), n, b)
