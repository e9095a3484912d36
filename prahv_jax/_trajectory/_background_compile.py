"""Background compiles of `ProgramCache`'s tiered compile, and the process exit they must not crash.

A `TieredProgram` is the callable `ProgramCache.compiled` returns: it runs whichever executable it
holds now, so the level-1 executable a background compile swaps in serves the callers that hold
it from their next call. `BackgroundCompiles` runs one cache's level-1 compiles one at a time on
a daemon thread (XLA releases the GIL while it compiles).

Exit: a daemon thread still inside an XLA compile when the interpreter finalises aborts the whole
process (SIGABRT, "FATAL: exception not rethrown": Python ends the thread with ``pthread_exit``
when it asks for the GIL back, and the unwinding dies in XLA's C++ frames; measured with jaxlib
0.10.2 / Python 3.11). So `_exit_handler`, registered with `atexit` when the first level-1
compile is deferred (after the CLI's own handler, so it runs before it), drops the pending
compiles and waits for the running one, which ends whole (a compile cannot be interrupted);
`BackgroundCompiles.finish_at_exit` registers a handler that runs all of its compiles instead.
A wait says so in one stderr line with its expected length (`exit_wait_message`), and Ctrl-C
skips it: the process ends at once (``os._exit``, status 130) once no file is half written
(`BackgroundCompiles.writing`), instead of a traceback and, at a second Ctrl-C, the abort above.
The set of workers it looks at is process state by nature (there is one interpreter exit per
process); it holds them weakly.
Hand-written: neither JAX nor the standard library has a background compile or an exit-safe
daemon thread for C++ work.
"""

from __future__ import annotations

import atexit
import collections
import functools
import os
import signal
import sys
import threading
import time
import weakref

import jax


class TieredProgram:
    """A structure's compiled program: the executable its calls run now, and that executable's tier.

    Each call reads `executable`, so a caller holding this object runs the level-1 executable
    from the call after the background compile swapped it in (not only new `ProgramCache.compiled`
    calls). ``tier``: 0 (`XLA_FIRST_TIER_OPTIONS`, a level-1 compile deferred, pending or dropped)
    or 1. `on_call` (``(program, outputs, n) -> None``) runs after the first and the second call
    dispatched (``n`` = 1, 2), then never again. ``compile_seconds``: how long the first
    executable took to compile [s] (0 when unknown), for the exit wait's estimate.
    """

    __slots__ = ("executable", "tier", "compile_seconds", "_on_call", "_calls", "_lock", "__weakref__")

    def __init__(self, executable, tier: int, on_call=None, *, compile_seconds: float = 0.0):
        self.executable = executable
        self.tier = tier
        self.compile_seconds = float(compile_seconds)
        self._on_call = on_call
        self._calls = 0
        self._lock = threading.Lock()

    def __call__(self, *args):
        return self._run(self.executable, args)

    def pinned(self):
        """This program bound to the executable it holds now (the call hooks still run).

        The calls of one host-driven solve (`_glide._solve_in_rounds`) must run one executable: a
        level-1 swap between two rounds changes the rounding, hence the later iterates (and the
        optimum within the tolerances), so the rounds would no longer equal the one-program solve.
        """
        executable = self.executable

        def call(*args):
            return self._run(executable, args)

        call.executable = executable
        return call

    def _run(self, executable, args):
        out = executable(*jax.tree_util.tree_leaves(args))
        if self._on_call is not None:
            with self._lock:
                hook, self._calls = self._on_call, self._calls + 1
                n = self._calls
                if n >= 2:
                    self._on_call = None
            if hook is not None and n <= 2:
                hook(self, out, n)
        return out


#: How long the exit handler waits for background compiles [s]: the one inside XLA at exit (and,
#: after `ProgramCache.finish_at_exit`, the queued ones) normally ends well before; past it the
#: process ends without teardown (`_exit_handler`).
EXIT_WAIT_SECONDS = 60.0

#: A level-1 compile takes about this many times its level-0 compile (the glide solver's programs:
#: 7.5-9.0 s against 3.9-4.4 s of CPU, benchmarks/README.md, tier5 session) [-].
LEVEL1_COMPILE_RATIO = 2.0

_ACTIVE: weakref.WeakSet = weakref.WeakSet()  # the `BackgroundCompiles` that have held a job (stated in docs/architecture.md)


class BackgroundCompiles:
    """The level-1 compiles of one `ProgramCache`, run one at a time on a daemon thread.

    A job is deferred (`defer`) until it is released: by its program's second call (`release`),
    or by `wait` and, after `finish_at_exit`, the exit handler, which release them all -- so a
    program run once from a cache nobody keeps costs no level-1 compile. A job holds its program
    weakly unless its executable is to be written to disk: the program of a structure its
    in-memory cache dropped (evicted, or the cache itself collected) is not compiled. The thread
    starts with the first released job and ends when none is queued. At exit `_exit_handler`
    drops the deferred and queued jobs (unless `finish_all`) and waits for the one inside XLA.
    """

    def __init__(self):
        self._cond = threading.Condition()
        self._deferred: list = []  # (program reference, job) waiting for `release`
        self._jobs: collections.deque = collections.deque()  # released, waiting for the thread
        self._thread: threading.Thread | None = None
        self.closing = False  # set at exit: no more jobs; deferred and queued ones are dropped
        self.finish_all = False  # `ProgramCache.finish_at_exit`: the exit handler runs every job
        self.writing = threading.Lock()  # held by a job while it writes a file: Ctrl-C at exit waits for it
        self._running: tuple | None = None  # (start [s, monotonic], program) of the job on the thread

    def defer(self, program: TieredProgram, job, *, keep: bool = False) -> None:
        """Hold ``job(program)`` (it swaps in and stores the level-1 executable) until `release`.

        Args:
            program: the level-0 program the job replaces.
            job: ``(program) -> None``.
            keep: hold `program` strongly (its executable is written to disk: worth compiling
                after the cache is gone).
        """
        with self._cond:
            if not self.closing:
                self._deferred.append(((lambda: program) if keep else weakref.ref(program), job))
                _register_exit_handler()
                _ACTIVE.add(self)

    def release(self, program: TieredProgram | None = None) -> None:
        """Queue the deferred job of `program` (None: every deferred job) and start the thread."""
        with self._cond:
            if self.closing and not self.finish_all:
                return
            keep = []
            for ref, job in self._deferred:
                target = ref()
                if target is None:
                    continue  # its program is gone: nothing to compile
                (self._jobs if program is None or target is program else keep).append((ref, job))
            self._deferred = keep
            if self._jobs and self._thread is None:
                self._thread = threading.Thread(target=self._work, name="prahv-level1-compile", daemon=True)
                self._thread.start()

    def _work(self) -> None:
        while True:
            with self._cond:
                if self.closing and not self.finish_all:
                    self._jobs.clear()
                if not self._jobs:
                    self._thread = None
                    self._cond.notify_all()
                    return
                ref, job = self._jobs.popleft()
            program = ref()
            if program is not None:
                self._running = (time.monotonic(), program)
                try:
                    job(program)
                except Exception:  # a failed level-1 compile leaves the level-0 program in place
                    pass
                self._running = None
            del program, job  # (the job holds the first call's outputs)

    def finish_at_exit(self) -> None:
        """Run every job at exit, after the output, and none before (`ProgramCache.finish_at_exit`).

        The exit handler registered here holds this object, so its jobs run even when their cache
        was dropped before the exit (the CLI's cache is a local of its command).
        """
        with self._cond:
            self.finish_all = True
        _ACTIVE.add(self)
        atexit.register(_finish, [self])

    def close(self) -> None:
        """Take no more jobs; the deferred and queued ones are dropped unless `finish_all` (at exit)."""
        with self._cond:
            self.closing = True
            if not self.finish_all:
                self._deferred.clear()

    def busy(self) -> bool:
        """Whether a released job is queued or running."""
        with self._cond:
            return self._thread is not None

    def expected_seconds(self) -> float:
        """How long the compiles the exit handler will wait for should still take [s] (an estimate).

        `LEVEL1_COMPILE_RATIO` times each program's level-0 compile, less the time the running one
        has had; the deferred and queued ones count only after `finish_at_exit` (else they are
        dropped at exit).
        """
        with self._cond:
            running = self._running
            waiting = [ref() for ref, _ in (*self._jobs, *self._deferred)] if self.finish_all else []
        total = sum(LEVEL1_COMPILE_RATIO * p.compile_seconds for p in waiting if p is not None)
        if running is not None:
            start, program = running
            total += max(LEVEL1_COMPILE_RATIO * program.compile_seconds - (time.monotonic() - start), 0.0)
        return total

    def wait(self, timeout: float | None = None) -> bool:
        """Release every deferred job and wait until none is queued or running.

        Args:
            timeout: at most this long [s]; None waits as long as the compiles take.

        Returns:
            True when none is left, False when `timeout` passed first.
        """
        self.release()
        with self._cond:
            thread = self._thread
            if not self._cond.wait_for(lambda: self._thread is None, timeout):
                return False
        if thread is not None:  # its last Python lines, so that nothing runs once the interpreter tears down
            thread.join(timeout)
        return True


@functools.lru_cache(maxsize=1)
def _register_exit_handler() -> None:
    """Register `_exit_handler` with `atexit`, once per process (at the first deferred job)."""
    atexit.register(_exit_handler)


def _exit_handler() -> None:
    """Let background compiles end before the interpreter tears down (an `atexit` handler).

    A daemon thread still inside an XLA compile when the interpreter finalises aborts the process
    (SIGABRT, "FATAL: exception not rethrown": the thread dies in C++ frames when it asks for the
    GIL back). So at exit the queued compiles are dropped -- nothing of them is written -- and the
    one running is waited for (it ends whole and is written, atomically, when its cache has a
    folder); after `ProgramCache.finish_at_exit` every queued compile is run first. Output is
    flushed before the wait, and one stderr line (`exit_wait_message`) says how long it should
    take. Should the wait pass `EXIT_WAIT_SECONDS`, the process ends at once without teardown
    (``os._exit``; status 1 after an uncaught exception, else 0). Ctrl-C (SIGINT, unless ignored)
    during the wait ends it the same way with status 130, after any file being written is complete
    (`BackgroundCompiles.writing`); what was not compiled is compiled by the next run. (JAX's own
    persistent-cache entry of an abandoned level-1 compile may be cut short; it is never read: the
    next level-1 compile of that program removes its entries first, `_compile_cache._fresh_compile`.)
    """
    _finish(list(_ACTIVE))


def drop_pending_compiles() -> None:
    """Drop every level-1 compile of this process not yet inside XLA: deferred, queued or held for exit.

    The level-0 programs stay in use, and a compile already running still ends at exit (it cannot
    be interrupted). For a process that will not run its programs again: a test session
    (``tests/conftest.py``), where the compiles that in-process ``prahv glide`` tests hold for exit
    (`BackgroundCompiles.finish_at_exit`) made a worker wait ~10-25 s after its last test. (No
    example: it acts on the whole process.)
    """
    for bg in list(_ACTIVE):
        with bg._cond:
            bg.finish_all = False
            bg.closing = True
            bg._deferred.clear()
            bg._jobs.clear()


def exit_wait_message(pending: list) -> str:
    """The stderr line the exit handler prints before it waits for `pending` (`BackgroundCompiles`).

    After `BackgroundCompiles.finish_at_exit` (the CLI's ``prahv glide``) it names what is stored;
    else it is the library's line for the one compile left running.

    Args:
        pending: the workers the handler waits for.

    Returns:
        The line, without its newline, with the expected wait [s] (`BackgroundCompiles.expected_seconds`).

    Example:
        >>> bg = BackgroundCompiles()
        >>> bg.finish_all = True
        >>> bg._deferred.append((lambda: TieredProgram(None, 0, compile_seconds=2.4), None))
        >>> exit_wait_message([bg])
        'prahv: storing the optimised solver for the next run (about 5 s; Ctrl-C skips it)'
    """
    seconds = max(1, round(sum(bg.expected_seconds() for bg in pending)))
    if any(bg.finish_all for bg in pending):
        return f"prahv: storing the optimised solver for the next run (about {seconds} s; Ctrl-C skips it)"
    return f"prahv_jax: letting a background XLA compile end before exit (about {seconds} s; Ctrl-C skips it)"


def _skip_on_interrupt(pending: list):
    """A SIGINT handler for the exit wait: end the process now, once no file of `pending` is half written."""

    started = []

    def skip(signum, frame):
        if started:  # a second Ctrl-C while a write ends: the first is on its way out
            return
        started.append(signum)
        for bg in pending:
            bg.writing.acquire()  # a write in progress ends first (milliseconds); none starts after it
        print("prahv: skipped (the next run compiles it again)", file=sys.stderr, flush=True)
        os._exit(130)

    return skip


def _finish(pending: list) -> None:
    """Close `pending` (`BackgroundCompiles`), flush the output and wait for their compiles (`_exit_handler`)."""
    pending = [bg for bg in pending if bg.busy() or (bg.finish_all and bg._deferred)]
    if not pending:
        return
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):
            pass
    for bg in pending:
        bg.close()
    handle = threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN
    previous = signal.signal(signal.SIGINT, _skip_on_interrupt(pending)) if handle else None
    try:
        print(exit_wait_message(pending), file=sys.stderr, flush=True)
        deadline = time.monotonic() + EXIT_WAIT_SECONDS
        for bg in pending:  # (`wait` releases the deferred jobs of a `finish_all` cache; the others were dropped)
            if not bg.wait(max(0.0, deadline - time.monotonic())):
                print(f"prahv_jax: a background XLA compile was still running {EXIT_WAIT_SECONDS:.0f} s after exit began; "
                      "ending the process without teardown", file=sys.stderr, flush=True)
                os._exit(1 if getattr(sys, "last_value", None) is not None else 0)
    finally:
        if handle:  # (None: a handler not set from Python; the default is the closest)
            signal.signal(signal.SIGINT, signal.default_int_handler if previous is None else previous)
