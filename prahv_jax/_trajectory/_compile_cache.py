"""Compiled glide solvers: a `ProgramCache` the caller owns, and JAX's persistent XLA cache.

The whole interior-point solve is one XLA program (`solve_glide`). Building it costs Python
tracing (diffrax, the nested forward-mode derivatives) plus the XLA compile; the solve itself is
shorter. Three layers keep repeated structures cheap, none of them hidden global state:

* in memory: a `ProgramCache` object holds the compiled programs of the structures it has seen;
  a homotopy or a sweep that passes the same object re-solves one structure with new arrays --
  compiled once. Its owner decides its lifetime (`solve_by_continuation` makes one per call
  unless given one);
* on disk, under ``folder/prahv_programs`` of a `ProgramCache(folder)`, two files per structure:
  the compiled executable itself (``.xlaexe``, `jax.experimental.serialize_executable`; loaded
  without tracing, lowering or an XLA cache look-up: the fast path of a warm process) and the
  traced and lowered program (``.jaxexport``, `jax.export`; portable, the fallback when the
  executable is missing or was built on another machine: it is lowered and compiled, which JAX's
  persistent cache makes a disk read);
* JAX's persistent compilation cache (the XLA compile of a program seen before is read from
  disk) is JAX's global setting: an *application* turns it on explicitly with
  `enable_compilation_cache` (the CLI, ``prahv reproduce``, benchmarks); library code never
  does. The one documented cache-root setting is ``$PRAHV_CACHE_DIR`` (`cache_root`): JAX's
  cache and the program store live in ``cache_root()/jax``.

A solver program that has to be compiled (nothing in memory, no executable on disk; its
`ProgramCache.compiled` call says ``tiered=True``: `solve_glide`, `solve_ocp`) is compiled in two
tiers (``ProgramCache(tiered=True)``, the default, on CPU): first with LLVM optimisation level 0
(`XLA_FIRST_TIER_OPTIONS`), returned at once; then with level 1 (`XLA_COMPILER_OPTIONS`) from the
same lowered program on a daemon thread, started when the program is used again (its second call
or `ProgramCache.wait`; after `ProgramCache.finish_at_exit`, the CLI's choice, at exit only).
So the first solve keeps the CPU, and a program run once from a cache nobody keeps
(``solve_glide(programs=None)``) costs no level-1 compile (started at the first call, such
compiles made two test files take 37 % more CPU than untiered; deferred, 11 % less). The level-1
executable replaces the level-0 one under the same callable (its next call runs it) and is the
only one written to disk, so a warm process always loads the fast program. Other programs are
compiled once at level 1: their execution is long beside their compile (tiered, the footprint's
work queue ran 1.4x longer, the panel-engine check of ``prahv glide --model panel`` 3.9x).
JAX's persistent cache keeps the tiers apart (the compile options enter its key; tested). At interpreter exit a
compile still inside XLA is waited for (a daemon thread there would abort the process:
`_background_compile`) and written whole; the pending ones are dropped. Hand-written: JAX has no
tiered or background compile of its own. The glide's whole solver (B(30,10-5,5), 10 x 4 x 4,
2026-12-16 fifth session, machine loaded 4.6-7 on 2 cores, CPU time; ``benchmarks/solver_profile.py
[--first-tier]``): XLA compile 3.9-5.0 s at level 0 against 7.5-9.7 s at level 1, the solve
0.52-0.61 s against 0.20-0.28 s; in ``benchmarks/glide_vs_collocation.py`` compile + first solve
7.1-8.2 s wall tiered against 9.2-12.7 s untiered in the same minutes (load 3.3-3.9;
benchmarks/README.md).

A command that knows what it is about to run can name it (`ProgramCache.prefetch` with a hint,
e.g. the CLI's subcommand and options): the executables the same hint used last time are then
deserialised on a background thread (XLA releases the GIL) while the command imports and builds
its problem, and `ProgramCache.compiled` takes them when their key comes up.

The disk key hashes everything the program depends on that is not an input
  array: the static part of the transcription and the solver options (their reprs), the input
  shapes and dtypes, the x64 flag and backend, and the code's fingerprint (this package's source
  and the versions of the libraries it computes with: `prahv_jax._source_fingerprint`; any code
  change invalidates every entry); an executable's
  file name adds the machine (backend platform and version, device kind, the CPU's model and
  feature flags). A missing, stale or unreadable entry is simply rebuilt; entries are written
  atomically, and the store is kept within ``max_disk_bytes`` (least recently used keys evicted
  first: `_program_store`), JAX's cache within ``enable_compilation_cache(max_bytes=...)``
  (`_xla_cache`). Executables are Python pickles (as JAX's own `serialize_executable` is): the
  cache folder must be as trusted as the code, as JAX's persistent cache is.
"""

from __future__ import annotations

import concurrent.futures
import functools
import hashlib
import json
import os
import pickle
import threading
import time
from pathlib import Path

import jax
import numpy as np

from .._atomic import atomic_write_bytes
from .._cache_root import cache_root
from .._disk_budget import check_budget
from .._source_fingerprint import source_fingerprint
from ._background_compile import BackgroundCompiles, TieredProgram
from ._program_store import DEFAULT_MAX_DISK_BYTES, HINTS_SUBDIR, PROGRAMS_SUBDIR, read_entry, write_entry
from ._xla_cache import DEFAULT_XLA_CACHE_MAX_BYTES, bound_xla_cache

_EXECUTABLE_FORMAT = 1


def compilation_cache_dir() -> str:
    """The folder of JAX's persistent cache and of the program store: ``cache_root()/jax`` [path]."""
    return str(cache_root() / "jax")


def enable_compilation_cache(path: str | None = None, *, max_bytes: int = DEFAULT_XLA_CACHE_MAX_BYTES) -> str:
    """Turn on JAX's persistent compilation cache (an application's explicit choice; it sets ``jax.config``).

    Call it once at the start of a program (the CLI and ``prahv reproduce`` do); pass the returned
    folder to `ProgramCache` to keep serialised programs beside it. Every compile is persisted
    (no minimum compile time): a fresh process otherwise compiles each small program and eager
    operation again, ~25 ms apiece, which added up to ~1 s of a warm ``prahv glide``. JAX's
    entries are kept within `max_bytes`: the folder is pruned here, least recently used first, at
    most once an hour (`_xla_cache.bound_xla_cache`; JAX's own ``jax_compilation_cache_max_size``
    costs every compile a scan of the whole folder: `_xla_cache`).

    Args:
        path: cache folder; default `compilation_cache_dir` (``$PRAHV_CACHE_DIR/jax`` or
            ``~/.cache/prahv_jax/jax``).
        max_bytes: size budget of JAX's entries in it [bytes] (default 512 MiB; the program
            store beside them has its own: `ProgramCache`).

    Returns:
        The folder.

    Example:
        >>> import prahv_jax as pj
        >>> folder = pj.enable_compilation_cache()  # doctest: +SKIP
        >>> programs = pj.ProgramCache(folder)      # doctest: +SKIP
    """
    max_bytes = check_budget("max_bytes", max_bytes)
    path = path or compilation_cache_dir()
    os.makedirs(path, exist_ok=True)
    bound_xla_cache(path, max_bytes=max_bytes)
    jax.config.update("jax_compilation_cache_dir", path)
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", -1)
    return path


def _program_key(static, options, treedef, leaves) -> str:
    h = hashlib.sha256(source_fingerprint().encode())
    h.update(repr(static).encode())
    h.update(repr(options).encode())
    h.update(str(treedef).encode())
    for x in leaves:
        h.update(f"{np.shape(x)}{np.dtype(x.dtype).str};".encode())
    h.update(f"x64={jax.config.jax_enable_x64};{jax.default_backend()}".encode())
    return h.hexdigest()


@functools.lru_cache(maxsize=1)
def _machine_fingerprint() -> str:
    """Hash of what a compiled executable depends on beyond its program: backend, device, host CPU."""
    device = jax.devices()[0]
    h = hashlib.sha256(f"{device.platform};{device.device_kind};{device.client.platform_version};".encode())
    try:
        with open("/proc/cpuinfo") as f:  # the CPU model and feature flags XLA compiled for
            lines = [ln for ln in f if ln.startswith(("model name", "flags"))][:2]
        h.update("".join(lines).encode())
    except OSError:
        import platform

        h.update(f"{platform.machine()};{platform.processor()}".encode())
    return h.hexdigest()[:16]


#: XLA options of the solver programs: the classic elemental emitter for fused kernels instead
#: of the MLIR fusion emitters, and LLVM optimisation level 1 instead of 2, compile the glide's
#: solve in ~57 % of the CPU time (15.0 -> 10.3 -> 8.6 s) and run it no slower (benchmarks/README.md,
#: solver speed, 2026-12-16 fourth session). The executable a `ProgramCache` keeps for good (and
#: the only one it writes to disk).
XLA_COMPILER_OPTIONS = {"xla_cpu_use_fusion_emitters": False, "xla_backend_optimization_level": 1}

#: XLA options of the first tier of a tiered compile (`ProgramCache`): LLVM optimisation level 0
#: compiles the glide's whole solver in about half the time of level 1 (4.1 vs 6.3 s wall idle;
#: 3.9-5.0 vs 7.5-9.7 s CPU loaded) and solves it 1.5-2.5x slower (0.50 vs 0.34 s wall idle; 0.52-0.61
#: vs 0.20-0.28 s CPU): the program of a first solve, until level 1 is compiled.
XLA_FIRST_TIER_OPTIONS = {**XLA_COMPILER_OPTIONS, "xla_backend_optimization_level": 0}


def compile_lowered(lowered, *, options: dict | None = None):
    """``lowered.compile()`` with XLA `options` on CPU (a backend or XLA version that refuses them
    compiles with its defaults).

    Args:
        lowered: a `jax.stages.Lowered`.
        options: XLA compiler options; default `XLA_COMPILER_OPTIONS` (`XLA_FIRST_TIER_OPTIONS`:
            the quick first tier).
    """
    if jax.default_backend() == "cpu":
        try:
            return lowered.compile(compiler_options=XLA_COMPILER_OPTIONS if options is None else options)
        except Exception:  # an XLA without the option: the default compile below
            pass
    return lowered.compile()


@functools.lru_cache(maxsize=1)
def _initialize_lapack() -> None:
    """Give the CPU backend's LAPACK kernels their function pointers (once per process).

    JAX does it when it first lowers a linear-algebra operation; a deserialised executable is
    never lowered, and running one that calls LAPACK before that crashes the process. Lowering
    one small Cholesky (no compile) does it through the public API.
    """
    import jax.numpy as jnp

    jax.jit(jnp.linalg.cholesky).lower(jax.ShapeDtypeStruct((2, 2), jnp.float32))


def _read_executable(file: Path):
    """The compiled program serialised in `file`, loaded, or None (missing, stale or unreadable)."""
    from jax.experimental import serialize_executable

    blob = read_entry(file)  # (marks it used: the store evicts the least recently used first)
    if blob is None:
        return None
    try:
        fmt, payload, in_tree, out_tree = pickle.loads(blob)
        if fmt != _EXECUTABLE_FORMAT:
            return None
        compiled = serialize_executable.deserialize_and_load(payload, in_tree, out_tree)
    except Exception:  # damaged, or from another jaxlib: rebuilt by the caller
        return None
    try:
        _initialize_lapack()
    except Exception:  # never run an executable whose LAPACK calls could crash: rebuilt (lowering initialises)
        return None
    return compiled


def _serialisable_lowering(exported, leaves, key: str):
    """Lower an exported program so that its level-1 compile can be serialised (`_fresh_compile`).

    The program is lowered under a name of its own (``prahv_<key>``, which enters JAX's cache
    key), so that `_fresh_compile` can find and remove JAX's persistent entries of it.

    Returns:
        ``(lowered, name)``.
    """

    def call(*args):
        return exported.call(*args)

    call.__name__ = call.__qualname__ = f"prahv_{key[:32]}"
    return jax.jit(call).lower(*leaves), call.__name__


def _fresh_compile(lowered, name: str):
    """The level-1 compile of `lowered` (`_serialisable_lowering`), fresh so that it serialises.

    An executable that JAX's persistent cache *loaded* serialises without its machine code (its
    reload fails with "Function ... not found"), so the compile must be a fresh one: JAX's
    persistent entries of the program's name, if any, are removed first. (A level-0 compile of
    the same program has an entry of its own -- the compile options enter JAX's cache key -- and
    is removed with the rest: it can never be loaded in place of the level-1 program.)
    """
    cache_dir = jax.config.jax_compilation_cache_dir
    if cache_dir:
        try:
            for entry in Path(cache_dir).glob(f"jit_{name}-*"):
                entry.unlink(missing_ok=True)
        except OSError:  # a remote or unreadable cache folder: the compile may then be a reload
            pass
    return compile_lowered(lowered)


def _write_executable(file: Path, compiled, *, max_bytes: int) -> None:
    """Serialise a compiled program to `file` (atomically, the store then pruned to `max_bytes` [bytes]);
    a program that cannot be serialised is skipped."""
    from jax.experimental import serialize_executable

    try:
        payload, in_tree, out_tree = serialize_executable.serialize(compiled)
        write_entry(file, pickle.dumps((_EXECUTABLE_FORMAT, payload, in_tree, out_tree)), max_bytes=max_bytes)
    except Exception:  # unserialisable or unwritable: the next run lowers the exported program instead
        pass


class ProgramCache:
    """Compiled glide programs, owned by the caller (in memory; on disk when given a folder).

    A structure it has to compile (not in memory, no executable on disk) whose `compiled` call
    asks for it (the solver programs) is compiled in two tiers when `tiered` (on CPU): a quick
    level-0 executable (`XLA_FIRST_TIER_OPTIONS`) is returned at
    once, and the level-1 one (`XLA_COMPILER_OPTIONS`) is compiled from the same lowered program
    on a background thread (XLA releases the GIL) once the program is used again -- its second
    call, or `wait` -- and swapped in when done, also under callables `compiled` returned before.
    Only the level-1 executable is written to disk. `wait` compiles and waits for the level-1
    programs (a benchmark or sweep that wants the fast program); at exit the pending ones are
    dropped and the running one is waited for (`finish_at_exit` runs them all).

    Args:
        folder: where serialised programs are kept (``folder/prahv_programs``), e.g. the folder
            `enable_compilation_cache` returns; None keeps them in memory only.
        max_entries: compiled programs kept in memory (the oldest is dropped first).
        tiered: compile the fresh structures that ask for it in two tiers (above); False
            compiles every program once, at level 1.
        max_disk_bytes: size budget of the store on disk [bytes] (default 512 MiB): after each
            write the least recently used programs are removed (`_program_store`).

    Example:
        >>> programs = ProgramCache()
        >>> len(programs)
        0
    """

    def __init__(self, folder: str | os.PathLike | None = None, *, max_entries: int = 16, tiered: bool = True,
                 max_disk_bytes: int = DEFAULT_MAX_DISK_BYTES):
        self.folder = None if folder is None else Path(folder)
        self.max_disk_bytes = check_budget("max_disk_bytes", max_disk_bytes)
        self.max_entries = int(max_entries)
        self.tiered = bool(tiered)
        self._compiled: dict = {}
        self._prefetched: dict[str, concurrent.futures.Future] = {}
        self._hint_file: Path | None = None
        self._hint_keys: list[str] = []  # the keys recorded under the hint by the previous run
        self._used_keys: list[str] = []  # the keys this object has used since `prefetch`
        self._lock = threading.Lock()
        self._background = BackgroundCompiles()

    def __len__(self) -> int:
        return len(self._compiled)

    def _store(self) -> Path | None:
        """Folder of serialised programs, or None (no folder, or serialisation unavailable)."""
        if self.folder is None:
            return None
        try:
            import flatbuffers  # noqa: F401  (jax.export serialisation needs it)
        except ImportError:
            return None
        return self.folder / PROGRAMS_SUBDIR

    def _executable_file(self, key: str) -> Path:
        return self._store() / f"{key}-{_machine_fingerprint()}.xlaexe"

    def prefetch(self, hint: str) -> None:
        """Start loading, on a background thread, the executables a previous run with this `hint` used.

        A command that knows what it will run names it (the CLI: the subcommand and the options
        that shape its programs); while the caller goes on (imports, building the problem), the
        executables recorded under the hint last time are deserialised in that order, and
        `compiled` takes each when its key comes up. The keys this object then uses are recorded
        under the hint for the next run. A recorded key that does not come up costs only its
        background load; without a store (no folder) this does nothing.

        Args:
            hint: names what the caller is about to run (any string) [-].
        """
        store = self._store()
        if store is None:
            return
        self._hint_file = store / HINTS_SUBDIR / (hashlib.sha256(f"{source_fingerprint()};{hint}".encode()).hexdigest() + ".json")
        try:
            self._hint_keys = [str(k) for k in json.loads(self._hint_file.read_text())]
        except (OSError, ValueError, TypeError):
            self._hint_keys = []
        files = [(k, self._executable_file(k)) for k in self._hint_keys]  # jax.devices() here, on the caller's thread
        files = [(k, f) for k, f in files if f.exists()]
        if not files:
            return
        pool = concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="prahv-prefetch")
        with self._lock:
            for key, file in files:
                self._prefetched[key] = pool.submit(_read_executable, file)
        pool.shutdown(wait=False)  # the submitted loads still run; the thread ends after the last

    def _record(self, key: str) -> None:
        """Note that `key` was used; rewrite the hint's record when this run departs from it."""
        if self._hint_file is None or key in self._used_keys:
            return
        self._used_keys.append(key)
        if self._hint_keys[: len(self._used_keys)] != self._used_keys:
            try:
                atomic_write_bytes(self._hint_file, json.dumps(self._used_keys).encode())
                self._hint_keys = list(self._used_keys)
            except Exception:  # an unwritable cache costs the next run its prefetch, nothing else
                pass

    def _load_or_compile(self, run_flat, leaves, key: str, tiered: bool) -> TieredProgram:
        """The compiled program of disk key `key`: prefetched, deserialised, or lowered and compiled."""
        with self._lock:
            future = self._prefetched.pop(key, None)
        compiled = None if future is None else future.result()
        file = self._executable_file(key)
        if compiled is None:
            compiled = _read_executable(file)
        if compiled is not None:
            program = TieredProgram(compiled, 1)
        else:
            exported = self._exported_program(run_flat, leaves, key)
            lowered, name = _serialisable_lowering(exported, leaves, key)
            program = self._compile(lowered, name=name, file=file, tiered=tiered)
        self._record(key)
        return program

    def _compile(self, lowered, *, name: str | None = None, file: Path | None = None, tiered: bool) -> TieredProgram:
        """Compile `lowered`: level 0 now and level 1 on the background thread when `tiered`, else level 1.

        With a `file`, the level-1 executable is compiled fresh (`_fresh_compile`, under the
        program's `name`) and serialised there once compiled; a level-0 one is never written.
        """

        def level_one():
            return compile_lowered(lowered) if name is None else _fresh_compile(lowered, name)

        if not tiered or jax.default_backend() != "cpu":  # the tier options are CPU options
            program = TieredProgram(level_one(), 1)
            if file is not None:
                _write_executable(file, program.executable, max_bytes=self.max_disk_bytes)
            return program
        lock, background, max_bytes = self._lock, self._background, self.max_disk_bytes

        def on_call(prog: TieredProgram, out, n: int) -> None:
            if n == 2:  # the program is used again: compile level 1 now (after finish_at_exit: at exit)
                if not background.finish_all:
                    background.release(prog)
                return
            first_out = out  # deferred at the first call; it compiles once that call's execution is over

            def finish(prog: TieredProgram) -> None:
                try:
                    jax.block_until_ready(first_out)
                except Exception:  # outputs the caller deleted or that failed: the compile goes ahead
                    pass
                fast = level_one()
                with lock:
                    prog.executable, prog.tier = fast, 1
                if file is not None:
                    with background.writing:  # (Ctrl-C at exit waits for the write to end)
                        _write_executable(file, fast, max_bytes=max_bytes)

            background.defer(prog, finish, keep=file is not None)

        start = time.perf_counter()
        quick = compile_lowered(lowered, options=XLA_FIRST_TIER_OPTIONS)
        return TieredProgram(quick, 0, on_call=on_call, compile_seconds=time.perf_counter() - start)

    def wait(self, timeout: float | None = None) -> bool:
        """Compile the level-1 programs now and wait for them (and their writes to disk).

        Starts the background compiles still waiting for their program's second call, and waits
        for every one.

        Args:
            timeout: at most this long [s]; None waits as long as they take.

        Returns:
            True when none is left (every program called so far runs its level-1 executable,
            except one whose compile failed; a program never called has none to wait for),
            False when `timeout` passed first.
        """
        return self._background.wait(timeout)

    def finish_at_exit(self) -> None:
        """Compile this cache's level-1 programs at exit, after the output, and only then.

        For a command that solves once and whose next run should load level-1 executables (the
        CLI's ``prahv glide``): a program's second call no longer starts its level-1 compile
        (the rest of the command keeps the CPU); at exit the output is flushed, then every
        pending level-1 compile runs and is stored, the process waiting up to
        `_background_compile.EXIT_WAIT_SECONDS`. `wait` still compiles them at once.
        """
        self._background.finish_at_exit()

    def tiers(self) -> list[int]:
        """The tier (0 or 1) of each program in memory, oldest first [-]."""
        return [p.tier for p in self._compiled.values()]

    def _exported_program(self, run_flat, leaves, key: str):
        """The `jax.export.Exported` of ``run_flat(*leaves)``: deserialised from the store when it holds it."""
        store = self._store()
        file = None if store is None else store / f"{key}.jaxexport"
        blob = None if file is None else read_entry(file)
        if blob is not None:
            try:
                return jax.export.deserialize(bytearray(blob))
            except Exception:  # stale or damaged entry: rebuild it below
                pass
        exported = jax.export.export(jax.jit(run_flat))(*leaves)
        if file is not None:
            try:
                write_entry(file, exported.serialize(), max_bytes=self.max_disk_bytes)
            except Exception:  # an unwritable cache costs the next run a trace, nothing else
                pass
        return exported

    def compiled(self, run, static, options, args, *, tiered: bool = False):
        """Compile ``run(*args)`` once per (transcription structure, options, argument shapes).

        Args:
            run: ``(*args) -> pytree`` of arrays in builtin containers (tuples, lists, dicts), so a
                serialised program can rebuild its output structure.
            static: the static part of the transcription (hashable; part of the key).
            options: solver options (hashable).
            args: example arguments (pytrees of arrays; None leaves allowed).
            tiered: compile it in two tiers when it has to be compiled and the cache is
                `tiered` -- for a program whose execution is short beside its compile (the
                solver programs). Left False, a program is compiled once at level 1: a
                re-simulation, a panel-engine sampling, a batch or a work queue runs 2-4x longer
                at level 0 and would share the CPU with its own level-1 compile
                (benchmarks/README.md).

        Returns:
            A callable ``(*args) -> pytree`` running the compiled program (its level-1 executable
            from the call after the background compile of a tiered cache is done).
        """
        leaves, treedef = jax.tree_util.tree_flatten(args)

        def run_flat(*lv):
            return run(*jax.tree_util.tree_unflatten(treedef, lv))

        try:
            key = (static, options, treedef, tuple((np.shape(x), np.dtype(x.dtype).str) for x in leaves))
            hash(key)
        except TypeError:  # an unhashable static part: no caching at all
            return TieredProgram(compile_lowered(jax.jit(run_flat).lower(*leaves)), 1)
        if key not in self._compiled:
            if len(self._compiled) >= self.max_entries:
                self._compiled.pop(next(iter(self._compiled)))  # (an in-memory program: its pending level-1 compile too)
            tiered = self.tiered and bool(tiered)
            if self._store() is not None:
                self._compiled[key] = self._load_or_compile(run_flat, leaves, _program_key(static, options, treedef, leaves), tiered)
            else:
                self._compiled[key] = self._compile(jax.jit(run_flat).lower(*leaves), tiered=tiered)
        return self._compiled[key]
