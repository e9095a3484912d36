"""``prahv cache``: what the on-disk caches hold; clearing and pruning them.

* ``prahv cache info [--json]``: the cache root (``$PRAHV_CACHE_DIR``, else
  ``$XDG_CACHE_HOME/prahv_jax``, else ``~/.cache/prahv_jax``) and the size and entry count of each
  part: ``programs`` (the serialised solver programs, ``ROOT/jax/prahv_programs``), ``xla``
  (JAX's persistent compilation cache, ``ROOT/jax``) and ``other`` (the fits, 6-DOF tables and
  plans in ``ROOT``: `prahv_jax._cache_root.CACHE_FILE_PATTERNS`), each with its budget ``max_bytes``.
* ``prahv cache clear [--programs] [--xla] [--other] [--all]``: removes the named parts (every
  part when none is named); asks nothing and prints what it removed. Only files of the caches'
  own layouts are removed, whatever else the folder holds.
* ``prahv cache prune [--max-bytes N]``: the program store and JAX's cache within their default
  budgets (512 MiB each), or within N bytes together (``512M``, ``2G`` and plain byte counts
  accepted), least recently used entries first, then the hints of removed programs and the
  temporary files of interrupted writes.

The same bounds hold without this command: a `ProgramCache` prunes its store after each write,
`enable_compilation_cache` prunes JAX's cache, at most once an hour
(`prahv_jax._trajectory._program_store`, `prahv_jax._trajectory._xla_cache`), and the writers of
the fits, tables and plans keep them within theirs after each write (`prahv_jax._result_cache`).
"""

from __future__ import annotations

import argparse
import re

from ._common import add_json_flag

_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([KMGT]?)(?:i?B)?\s*$", re.IGNORECASE)


def byte_size(text: str) -> int:
    """argparse type: a size in bytes, plain or with a binary suffix (``512M``, ``2G``, ``1.5GiB``) [bytes]."""
    m = _SIZE.match(text)
    if not m:
        raise argparse.ArgumentTypeError(f"expected a size in bytes such as 1073741824, 512M or 2G, got {text!r}")
    return int(float(m.group(1)) * _UNITS[m.group(2).upper()])


def register(subparsers) -> None:
    """Add the ``cache`` subcommand and its actions."""
    p = subparsers.add_parser(
        "cache",
        help="the on-disk caches (compiled programs, JAX's XLA cache, fits): info, clear, prune",
        description="Report, clear or prune the caches under $PRAHV_CACHE_DIR (default ~/.cache/prahv_jax).",
    )
    sub = p.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True
    i = sub.add_parser("info", help="the cache root and the size and entry count of each part")
    add_json_flag(i)
    i.set_defaults(func=run_info, _fast_exit=True)
    c = sub.add_parser("clear", help="remove cache parts (all when none is named); asks nothing")
    c.add_argument("--programs", action="store_true", help="the serialised solver programs")
    c.add_argument("--xla", action="store_true", help="JAX's persistent compilation cache")
    c.add_argument("--other", action="store_true", help="the cached fits, 6-DOF tables and plans")
    c.add_argument("--all", action="store_true", help="every part (the default)")
    add_json_flag(c)
    c.set_defaults(func=run_clear, _fast_exit=True)
    r = sub.add_parser("prune", help="keep the program store and JAX's cache within their size budgets")
    r.add_argument("--max-bytes", type=byte_size, default=None,
                   help="budget of the two together, e.g. 1G (default: 512 MiB each)")
    add_json_flag(r)
    r.set_defaults(func=run_prune, _fast_exit=True)


def _folders():
    """``(root, compile-cache folder, program store)``."""
    from .._cache_root import cache_root
    from .._trajectory._compile_cache import compilation_cache_dir
    from .._trajectory._program_store import program_store_folder

    root = cache_root()
    folder = compilation_cache_dir()
    return root, folder, program_store_folder(folder)


def _other_files(root) -> list:
    """The cache files in the root (`CACHE_FILE_PATTERNS`) and the temporaries of their writes."""
    from .._cache_root import CACHE_FILE_PATTERNS

    files = [f for pattern in CACHE_FILE_PATTERNS for f in root.glob(pattern) if f.is_file()]
    temporaries = [f for pattern in CACHE_FILE_PATTERNS for f in root.glob("." + pattern.split("*")[0] + "*.tmp*")]
    return files + [f for f in temporaries if f.is_file()]


def _sizes(files) -> int:
    total = 0
    for f in files:
        try:
            total += f.stat().st_size
        except OSError:  # removed meanwhile
            continue
    return total


def run_info(args) -> dict:
    """The cache root and what each part holds."""
    from .._result_cache import DEFAULT_RESULT_CACHE_MAX_BYTES
    from .._trajectory._program_store import DEFAULT_MAX_DISK_BYTES, program_store_usage
    from .._trajectory._xla_cache import DEFAULT_XLA_CACHE_MAX_BYTES, xla_cache_usage

    root, folder, store = _folders()
    programs = {**program_store_usage(store), "max_bytes": DEFAULT_MAX_DISK_BYTES}
    xla = {**xla_cache_usage(folder), "max_bytes": DEFAULT_XLA_CACHE_MAX_BYTES}
    other = _other_files(root)
    other = {"folder": str(root), "files": len(other), "bytes": _sizes(other), "max_bytes": DEFAULT_RESULT_CACHE_MAX_BYTES}
    return {"root": str(root), "exists": root.is_dir(), "programs": programs, "xla": xla, "other": other,
            "total_bytes": programs["bytes"] + xla["bytes"] + other["bytes"]}


def run_clear(args) -> dict:
    """Remove the chosen parts; what was removed."""
    from .._disk_budget import remove_files
    from .._trajectory._program_store import clear_program_store
    from .._trajectory._xla_cache import clear_xla_cache

    root, folder, store = _folders()
    parts = [name for name in ("programs", "xla", "other") if getattr(args, name)]
    if args.all or not parts:
        parts = ["programs", "xla", "other"]
    removed = {}
    if "programs" in parts:
        removed["programs"] = clear_program_store(store)
    if "xla" in parts:
        removed["xla"] = clear_xla_cache(folder)
    if "other" in parts:
        files = _other_files(root)
        n, b = remove_files(files)
        removed["other"] = {"entries": n, "files": n, "bytes": b}
    return {"root": str(root), "removed": removed,
            "removed_files": sum(r["files"] for r in removed.values()),
            "removed_bytes": sum(r["bytes"] for r in removed.values())}


def run_prune(args) -> dict:
    """Prune the program store and JAX's cache; what was removed and what is left."""
    from .._trajectory._program_store import program_store_usage
    from .._trajectory._xla_cache import prune_cache_folder, xla_cache_usage

    root, folder, store = _folders()
    removed = prune_cache_folder(folder, max_bytes=args.max_bytes)
    return {"root": str(root), "max_bytes": args.max_bytes, "removed": removed,
            "removed_files": sum(r["files"] for r in removed.values()),
            "removed_bytes": sum(r["bytes"] for r in removed.values()),
            "remaining_bytes": program_store_usage(store)["bytes"] + xla_cache_usage(folder)["bytes"]}
