"""Compiled glide solvers: an in-process cache, JAX's persistent XLA cache and serialised programs.

The whole interior-point solve is one XLA program (`solve_glide`). Building it costs Python
tracing (diffrax, the nested forward-mode derivatives) plus the XLA compile; the solve itself is
shorter. Three layers keep repeated structures cheap:

* in-process: a homotopy or a sweep re-solves one structure with new arrays -- compiled once;
* `enable_compilation_cache` turns on JAX's persistent compilation cache (the XLA compile of a
  program seen before is read from disk) and, beside it, a store of serialised programs
  (`jax.export`): the traced and lowered solver of a structure seen before is deserialised
  instead of traced again. Its key hashes everything the program depends on that is not an input
  array: the static part of the transcription and the solver options (their reprs), the input
  shapes and dtypes, the x64 flag and backend, the versions of jax, jaxlib, diffrax and equinox,
  and the source of this package (any code change invalidates every entry). A missing, stale or
  unreadable entry is simply rebuilt; entries are written atomically.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import jax
import numpy as np

_COMPILED: dict = {}
"""In-process cache of compiled solvers: a homotopy re-solves the same structure with new arrays."""

_PROGRAMS_SUBDIR = "prahv_programs"


def enable_compilation_cache(path: str | None = None) -> str:
    """Turn on JAX's persistent compilation cache (default ``~/.cache/prahv_jax/jax``) and the program store.

    Args:
        path: cache folder; default ``$PRAHV_JAX_CACHE`` or ``~/.cache/prahv_jax/jax``.

    Returns:
        The folder.

    Example:
        >>> import prahv_jax as pj
        >>> folder = pj.enable_compilation_cache()  # doctest: +SKIP
    """
    path = path or os.environ.get("PRAHV_JAX_CACHE") or os.path.join(os.path.expanduser("~"), ".cache", "prahv_jax", "jax")
    os.makedirs(path, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", -1)
    return path


@functools.lru_cache(maxsize=1)
def _environment_fingerprint() -> str:
    """Hash of this package's source and the versions of the libraries the programs come from."""
    import diffrax
    import equinox
    import jaxlib

    h = hashlib.sha256()
    for mod in (jax, jaxlib, diffrax, equinox):
        h.update(f"{mod.__name__}={getattr(mod, '__version__', '?')};".encode())
    root = Path(__file__).resolve().parents[1]
    for f in sorted(root.rglob("*.py")):
        h.update(str(f.relative_to(root)).encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _program_key(static, options, treedef, leaves) -> str:
    h = hashlib.sha256(_environment_fingerprint().encode())
    h.update(repr(static).encode())
    h.update(repr(options).encode())
    h.update(str(treedef).encode())
    for x in leaves:
        h.update(f"{np.shape(x)}{np.dtype(x.dtype).str};".encode())
    h.update(f"x64={jax.config.jax_enable_x64};{jax.default_backend()}".encode())
    return h.hexdigest()


def _program_store() -> Path | None:
    """Folder of serialised programs, or None when the persistent cache is off (or serialisation unavailable)."""
    base = jax.config.jax_compilation_cache_dir
    if not base:
        return None
    try:
        import flatbuffers  # noqa: F401  (jax.export serialisation needs it)
    except ImportError:
        return None
    return Path(base) / _PROGRAMS_SUBDIR


def _exported_program(run_flat, leaves, key: str):
    """The `jax.export.Exported` of ``run_flat(*leaves)``: deserialised from the store when it holds it."""
    from .._atomic import atomic_write_bytes

    store = _program_store()
    file = None if store is None else store / f"{key}.jaxexport"
    if file is not None and file.exists():
        try:
            return jax.export.deserialize(bytearray(file.read_bytes()))
        except Exception:  # stale or damaged entry: rebuild it below
            pass
    exported = jax.export.export(jax.jit(run_flat))(*leaves)
    if file is not None:
        try:
            atomic_write_bytes(file, exported.serialize())
        except Exception:  # an unwritable cache costs the next run a trace, nothing else
            pass
    return exported


def compiled_solver(run, static, options, args):
    """Compile ``run(*args)`` once per (transcription structure, options, argument shapes).

    Args:
        run: ``(*args) -> pytree`` of arrays in builtin containers (tuples, lists, dicts), so a
            serialised program can rebuild its output structure.
        static: the static part of the transcription (hashable; part of the key).
        options: solver options (hashable).
        args: example arguments (pytrees of arrays; None leaves allowed).

    Returns:
        A callable ``(*args) -> pytree`` running the compiled program.
    """
    leaves, treedef = jax.tree_util.tree_flatten(args)

    def run_flat(*lv):
        return run(*jax.tree_util.tree_unflatten(treedef, lv))

    try:
        key = (static, options, treedef, tuple((np.shape(x), np.dtype(x.dtype).str) for x in leaves))
        hash(key)
    except TypeError:  # an unhashable static part: no caching at all
        compiled = jax.jit(run_flat).lower(*leaves).compile()
        return lambda *a: compiled(*jax.tree_util.tree_leaves(a))
    if key not in _COMPILED:
        if len(_COMPILED) >= 16:
            _COMPILED.pop(next(iter(_COMPILED)))
        if _program_store() is not None:
            exported = _exported_program(run_flat, leaves, _program_key(static, options, treedef, leaves))
            _COMPILED[key] = jax.jit(exported.call).lower(*leaves).compile()
        else:
            _COMPILED[key] = jax.jit(run_flat).lower(*leaves).compile()
    compiled = _COMPILED[key]
    return lambda *a: compiled(*jax.tree_util.tree_leaves(a))
