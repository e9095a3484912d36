"""What keeping the on-disk caches within a budget costs, against JAX's own bound.

On fake caches in a temporary folder (files of the real names; ``--entries`` JAX entries of 2 kB,
``--programs`` program keys of an executable and an exported program), each measured as the best
CPU time (``time.process_time``) of ``--repeat`` runs:

* ``jax_lru_put``: one entry written by JAX's least-recently-used cache with a size limit
  (``jax_compilation_cache_max_size``, ``jax._src.lru_cache.LRUCache``: it lists the folder and
  reads every entry's stamp, under a file lock, at each write), and ``jax_put_unbounded`` the
  same write without a limit (JAX's default);
* ``jax_lru_get``, ``jax_get_unbounded``: one cache hit with and without the limit (the limit
  also writes a stamp at each read);
* ``xla_prune_scan``: `prune_xla_cache` with nothing to remove (what `enable_compilation_cache`
  costs once an hour per folder), ``xla_bound_not_due``: `bound_xla_cache` in the other calls;
* ``store_write_prune``: the pruning of a program store after one write (`write_entry` less
  the write itself), ``store_read_touch``: the mtime refresh of a read.

Usage::

    PYTHONPATH=$PWD python benchmarks/cache_budget.py [--entries 6800] [--programs 235] [--repeat 5]

Prints one JSON line per measurement: ``name``, ``cpu_ms``, ``entries``. JAX's bounded cache needs
the ``filelock`` package (the ``bench`` extra).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path


def _best(fn, repeat: int) -> float:
    """Best CPU time of `fn()` over `repeat` runs [ms]."""
    best = float("inf")
    for _ in range(repeat):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return 1000.0 * best


def _fake_xla(folder: Path, n: int) -> None:
    stamp = time.time_ns().to_bytes(8, "little")
    for i in range(n):
        (folder / f"jit_f-{i:064x}-cache").write_bytes(b"\0" * 2048)
        (folder / f"jit_f-{i:064x}-atime").write_bytes(stamp)


def _fake_store(store: Path, n: int) -> None:
    store.mkdir(parents=True)
    for i in range(n):
        (store / f"{i:064x}-58d4df91193448b6.xlaexe").write_bytes(b"\0" * 4096)
        (store / f"{i:064x}.jaxexport").write_bytes(b"\0" * 1024)


def main() -> None:
    """Build the fake caches, time each operation, print the JSON lines."""
    from jax._src.lru_cache import LRUCache

    from prahv_jax._disk_budget import touch
    from prahv_jax._trajectory._program_store import prune_program_store
    from prahv_jax._trajectory._xla_cache import bound_xla_cache, prune_xla_cache

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--entries", type=int, default=6800, help="JAX cache entries (this machine's cache had 6,813)")
    ap.add_argument("--programs", type=int, default=235, help="program-store keys (this machine's store had 235)")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "jax"
        folder.mkdir()
        _fake_xla(folder, args.entries)
        _fake_store(folder / "prahv_programs", args.programs)
        value = b"\1" * 2048
        bounded, unbounded = LRUCache(str(folder), max_size=2**40), LRUCache(str(folder), max_size=-1)
        counter = iter(range(10**6))
        exe = next((folder / "prahv_programs").glob("*.xlaexe"))
        out = {
            "jax_lru_put": _best(lambda: bounded.put(f"new-{next(counter)}", value), args.repeat),
            "jax_put_unbounded": _best(lambda: unbounded.put(f"new-{next(counter)}", value), args.repeat),
            "jax_lru_get": _best(lambda: bounded.get(f"jit_f-{7:064x}"), args.repeat),
            "jax_get_unbounded": _best(lambda: unbounded.get(f"jit_f-{7:064x}"), args.repeat),
            "xla_prune_scan": _best(lambda: prune_xla_cache(folder, max_bytes=2**40), args.repeat),
            "xla_bound_not_due": _best(lambda: bound_xla_cache(folder, max_bytes=2**40), args.repeat),
            "store_write_prune": _best(lambda: prune_program_store(folder / "prahv_programs", max_bytes=2**40, keep=("0",)),
                                       args.repeat),
            "store_read_touch": _best(lambda: touch(exe), args.repeat),
        }
        for name, ms in out.items():
            n = args.programs if name.startswith("store") else args.entries
            print(json.dumps({"name": name, "cpu_ms": round(ms, 3), "entries": n, "load": round(os.getloadavg()[0], 2)}))


if __name__ == "__main__":
    main()
