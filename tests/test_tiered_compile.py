"""Tiered compilation in `ProgramCache`: a level-0 program first, level 1 compiled in the background.

The level-1 compile is held back by a gate (a wrapped `compile_lowered`) wherever a test looks at
the level-0 state, so what it sees does not depend on how fast the background thread is. Exit
safety and JAX's persistent cache are checked in fresh processes (a process that ends while a
daemon thread is inside XLA aborts unless the exit handler waits; JAX's cache is global state).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from prahv_jax._trajectory import _background_compile as bc
from prahv_jax._trajectory import _compile_cache as cc
from prahv_jax._trajectory._compile_cache import XLA_COMPILER_OPTIONS, XLA_FIRST_TIER_OPTIONS, ProgramCache

ROOT = Path(__file__).resolve().parents[1]


def _run(a):
    m = a @ a.T + jnp.eye(a.shape[0])
    return {"chol": jnp.linalg.cholesky(m), "trig": jnp.sum(jnp.sin(a) * jnp.exp(-a * a))}


def _expected(a):
    m = a @ a.T + np.eye(a.shape[0])
    return np.linalg.cholesky(m), np.sum(np.sin(a) * np.exp(-a * a))  # a second method: NumPy


@pytest.fixture
def gated(monkeypatch):
    """`compile_lowered` recording its options; level-1 compiles wait for ``gate.set()``."""
    gate, calls, real = threading.Event(), [], cc.compile_lowered

    def recording(lowered, *, options=None):
        calls.append(options)
        if options is None:  # the level-1 compile (XLA_COMPILER_OPTIONS)
            assert gate.wait(60)
        return real(lowered, options=options)

    monkeypatch.setattr(cc, "compile_lowered", recording)
    yield gate, calls
    gate.set()


def _check(out, a):
    chol, trig = _expected(a)
    np.testing.assert_allclose(np.asarray(out["chol"]), chol, rtol=1e-13)
    np.testing.assert_allclose(float(out["trig"]), trig, rtol=1e-13)


@pytest.mark.skipif(jax.default_backend() != "cpu", reason="the tier options are XLA:CPU options")
def test_level0_first_then_level1_swapped_under_the_same_callable(gated):
    gate, calls = gated
    a = np.linspace(-0.5, 1.5, 16).reshape(4, 4)
    programs = ProgramCache()
    program = programs.compiled(_run, ("tiered",), None, (a,), tiered=True)
    assert programs.tiers() == [0] and calls == [XLA_FIRST_TIER_OPTIONS]
    assert XLA_FIRST_TIER_OPTIONS["xla_backend_optimization_level"] == 0 and XLA_COMPILER_OPTIONS["xla_backend_optimization_level"] == 1
    quick = program.executable
    pinned = program.pinned()  # one solve's calls: the executable held now, whatever is swapped in later
    out0 = program(a)
    assert not programs._background.busy()  # run once: the level-1 compile waits for a second use
    program(a)  # the second call starts it
    assert programs._background.busy() and not programs.wait(0.05)  # (held by the gate)
    gate.set()
    assert programs.wait(60) and programs.tiers() == [1] and calls == [XLA_FIRST_TIER_OPTIONS, None]
    assert program.executable is not quick  # the callable returned before now runs level 1
    _check(pinned(a), a)
    assert pinned.executable is quick and program.tier == 1  # the pinned callable still runs level 0
    out1 = program(a)
    _check(out0, a)
    _check(out1, a)
    np.testing.assert_allclose(np.asarray(out0["chol"]), np.asarray(out1["chol"]), rtol=1e-14)
    assert programs.compiled(_run, ("tiered",), None, (a,), tiered=True) is program and len(calls) == 2  # no compile again


def test_a_program_run_once_costs_no_level1_compile_unless_waited_for(gated):
    gate, calls = gated
    gate.set()
    a = np.linspace(-0.5, 1.5, 9).reshape(3, 3)
    programs = ProgramCache()
    once = programs.compiled(_run, ("once",), None, (a,), tiered=True)
    once(a)
    del programs, once  # a cache nobody keeps (solve_glide(programs=None)): nothing compiles in the background
    assert calls == [XLA_FIRST_TIER_OPTIONS]
    programs = ProgramCache()
    programs.compiled(_run, ("waited",), None, (a,), tiered=True)(a)
    assert programs.wait(60) and programs.tiers() == [1]  # wait() compiles it now
    assert calls == [XLA_FIRST_TIER_OPTIONS] * 2 + [None]


def test_after_finish_at_exit_only_wait_or_exit_compiles_level1(gated):
    gate, calls = gated
    gate.set()
    a = np.linspace(-0.5, 1.5, 9).reshape(3, 3)
    programs = ProgramCache()
    programs.finish_at_exit()  # a command that solves once (prahv glide): level 1 after its output
    program = programs.compiled(_run, ("command",), None, (a,), tiered=True)
    for _ in range(3):
        program(a)
    assert not programs._background.busy() and calls == [XLA_FIRST_TIER_OPTIONS]
    assert programs.wait(60) and programs.tiers() == [1]


def test_untiered_cache_compiles_once_at_level1(gated):
    gate, calls = gated
    gate.set()  # the one compile runs on the caller's thread
    a = np.linspace(-0.5, 1.5, 9).reshape(3, 3)
    programs = ProgramCache(tiered=False)
    program = programs.compiled(_run, ("untiered",), None, (a,), tiered=True)
    assert calls == [None] and programs.tiers() == [1] and not programs._background.busy()
    _check(program(a), a)
    tiered = ProgramCache()  # a program that does not ask for tiering (long execution: a re-simulation, a queue)
    tiered.compiled(_run, ("long",), None, (a,))
    assert calls == [None, None] and tiered.tiers() == [1]


@pytest.mark.skipif(jax.default_backend() != "cpu", reason="the tier options are XLA:CPU options")
def test_only_the_level1_executable_is_written_and_loaded(gated, tmp_path, monkeypatch):
    gate, calls = gated
    written, real_write = [], cc._write_executable
    monkeypatch.setattr(cc, "_write_executable", lambda file, exe, **kw: (written.append(exe), real_write(file, exe, **kw)))
    a = np.linspace(-0.5, 1.5, 9).reshape(3, 3)
    store = tmp_path / "prahv_programs"
    programs = ProgramCache(tmp_path)
    program = programs.compiled(_run, ("stored",), None, (a,), tiered=True)
    assert program.tier == 0 and list(store.glob("*.jaxexport")) and not list(store.glob("*.xlaexe"))
    _check(program(a), a)
    _check(program(a), a)  # the level-1 compile starts (held by the gate): still nothing written
    assert program.tier == 0 and not list(store.glob("*.xlaexe"))
    gate.set()
    assert programs.wait(60)
    assert program.tier == 1 and written == [program.executable] and len(list(store.glob("*.xlaexe"))) == 1
    # a new cache (a warm process) loads that executable: level 1 at once, nothing compiled
    again = ProgramCache(tmp_path)
    loaded = again.compiled(_run, ("stored",), None, (a,), tiered=True)
    assert loaded.tier == 1 and calls == [XLA_FIRST_TIER_OPTIONS, None] and not again._background.busy()
    _check(loaded(a), a)


_EXIT_SCRIPT = """
import json, sys, time
import jax, jax.numpy as jnp, numpy as np
jax.config.update("jax_enable_x64", True)
from prahv_jax._trajectory import _background_compile as bc, _compile_cache as cc
folder, wait_s, finish = sys.argv[1], float(sys.argv[2]), sys.argv[3].startswith("finish")
bc.EXIT_WAIT_SECONDS = wait_s
if sys.argv[3] == "finish-held":  # the level-1 compiles do not end before a Ctrl-C, however loaded the machine
    real_compile = cc.compile_lowered
    def held(lowered, *, options=None):
        if options is None:
            time.sleep(300)
        return real_compile(lowered, options=options)
    cc.compile_lowered = held
def big(x):  # a level-1 compile of a few seconds
    for i in range(150):
        x = jnp.sin(x * (1.0 + 1e-3 * i)) + jnp.tanh(x @ x.T)[:, : x.shape[1]]
    return x
def small(x):
    return jnp.cos(x) * 2.0
programs = cc.ProgramCache(folder)
if finish:
    programs.finish_at_exit()
x = np.full((6, 6), 0.1)
big_program = programs.compiled(big, ("exit-big",), None, (x,), tiered=True)
out = [big_program(x) for _ in range(2)]  # level 0; the second call starts the level-1 compile on the thread
small_program = programs.compiled(small, ("exit-small",), None, (x,), tiered=True)
out2 = [small_program(x) for _ in range(2)]  # its level-1 compile queued behind
once = programs.compiled(jnp.sin, ("exit-once",), None, (x,), tiered=True)(x)  # run once: its level-1 compile deferred
print(json.dumps({"tiers": programs.tiers(), "busy": programs._background.busy(), "t_end": time.time()}), flush=True)
del programs, big_program, small_program, out, out2  # the cache is gone before exit: its stored programs' compiles are kept all the same
"""


def _exit_run(folder: Path, wait_s: float, mode: str = "default") -> tuple[subprocess.CompletedProcess, float, dict]:
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run([sys.executable, "-c", _EXIT_SCRIPT, str(folder), str(wait_s), mode], capture_output=True, text=True,
                          env=env, cwd=folder, timeout=300)
    t_exit = time.time()
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "FATAL" not in proc.stderr and "Traceback" not in proc.stderr, proc.stderr[-2000:]
    line = json.loads(proc.stdout.strip().splitlines()[-1])
    return proc, t_exit - line["t_end"], line


@pytest.mark.skipif(jax.default_backend() != "cpu", reason="the tier options are XLA:CPU options")
def test_exit_while_a_background_compile_runs(tmp_path):
    # the default: the compile inside XLA ends whole (and is written), the queued one is dropped
    proc, delay, line = _exit_run(tmp_path, bc.EXIT_WAIT_SECONDS)
    assert line["tiers"] == [0, 0, 0] and line["busy"]
    names = sorted(p.name.split("-")[0] for p in (tmp_path / "prahv_programs").glob("*.xlaexe"))
    exported = sorted(p.name.split(".")[0] for p in (tmp_path / "prahv_programs").glob("*.jaxexport"))
    assert len(exported) == 3 and len(names) == 1 and names[0] in exported
    assert delay < 60.0
    assert proc.stderr.count("letting a background XLA compile end before exit (about ") == 1  # the wait says so
    # past EXIT_WAIT_SECONDS the process ends at once without teardown (status 0), nothing half written
    other = tmp_path / "second"
    other.mkdir()
    proc, delay, line = _exit_run(other, 0.0)
    assert "ending the process without teardown" in proc.stderr
    assert delay < 10.0
    assert not list((other / "prahv_programs").glob("*.xlaexe")) and not list((other / "prahv_programs").glob(".*.tmp*"))


_SECONDS_MESSAGE = r"\(about \d+ s; Ctrl-C skips it\)"
_STORING = re.compile(r"prahv: storing the optimised solver for the next run " + _SECONDS_MESSAGE)


def test_exit_wait_message_estimates_the_wait():
    program = bc.TieredProgram(None, 0, compile_seconds=3.0)
    bg = bc.BackgroundCompiles()
    bg._deferred.append((lambda: program, None))
    assert bg.expected_seconds() == 0.0  # a deferred compile is dropped at exit ...
    bg._running = (time.monotonic() - 1.0, program)  # ... the running one is waited for: 2 x 3 s, 1 s of it done
    assert 4.9 < bg.expected_seconds() <= 5.0 and bc.LEVEL1_COMPILE_RATIO == 2.0
    assert bc.exit_wait_message([bg]) == "prahv_jax: letting a background XLA compile end before exit (about 5 s; Ctrl-C skips it)"
    bg.finish_all = True  # after finish_at_exit the deferred one is compiled too
    assert bc.exit_wait_message([bg]) == "prahv: storing the optimised solver for the next run (about 11 s; Ctrl-C skips it)"
    bg._running = (time.monotonic() - 60.0, program)  # a compile past its estimate: still "about 1 s", not 0 or less
    bg._deferred.clear()
    assert bc.exit_wait_message([bg]).endswith("(about 1 s; Ctrl-C skips it)")


@pytest.mark.skipif(jax.default_backend() != "cpu", reason="the tier options are XLA:CPU options")
def test_exit_wait_is_announced_and_ctrl_c_skips_it(tmp_path):
    # after finish_at_exit (the CLI): the output, then one stderr line, then the compiles; Ctrl-C
    # (SIGINT, sent once the line is out: the handler is set before it is printed; the level-1
    # compiles are held so that they cannot end first) ends the process at once, status 130, no
    # traceback, nothing written; the next run compiles and stores all (no SIGINT, no hold)
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, "-c", _EXIT_SCRIPT, str(tmp_path), str(bc.EXIT_WAIT_SECONDS), "finish-held"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    try:
        first = proc.stderr.readline()
        assert _STORING.fullmatch(first.strip()), first
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130 and err == "prahv: skipped (the next run compiles it again)\n", (proc.returncode, err[-2000:])
    assert json.loads(out.strip().splitlines()[-1])["tiers"] == [0, 0, 0]  # the output came before, whole
    store = tmp_path / "prahv_programs"
    assert not list(store.glob("*.xlaexe")) and not list(store.glob(".*"))  # skipped; no temporary file left
    # the next run: the queued and the deferred compiles run at exit: all three are written
    proc, _, _ = _exit_run(tmp_path, bc.EXIT_WAIT_SECONDS, "finish")
    assert len(list(store.glob("*.xlaexe"))) == 3 and len(_STORING.findall(proc.stderr)) == 1
    # and the one after loads them: nothing to wait for, nothing said
    proc, _, line = _exit_run(tmp_path, bc.EXIT_WAIT_SECONDS, "finish")
    assert line["tiers"] == [1, 1, 1] and not proc.stderr.strip(), proc.stderr[-2000:]


_JAX_CACHE_SCRIPT = """
import json, sys
from pathlib import Path
import jax, jax.numpy as jnp
from prahv_jax._trajectory._compile_cache import XLA_FIRST_TIER_OPTIONS, compile_lowered, enable_compilation_cache
folder = Path(enable_compilation_cache(sys.argv[1]))
lowered = jax.jit(lambda x: jnp.sin(x) @ jnp.cos(x).T).lower(jnp.ones((5, 5)))
count = lambda: len([p for p in folder.glob("jit_*") if not p.name.endswith("-atime")])
n0 = count()
compile_lowered(lowered, options=XLA_FIRST_TIER_OPTIONS)
n1 = count()
compile_lowered(lowered)
n2 = count()
print(json.dumps([n0, n1, n2]))
"""


def test_jax_persistent_cache_keys_the_tiers_apart(tmp_path):
    # the compile options enter JAX's cache key: a level-0 entry is never loaded for a level-1 compile
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run([sys.executable, "-c", _JAX_CACHE_SCRIPT, str(tmp_path)], capture_output=True, text=True, env=env,
                          cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    n0, n1, n2 = json.loads(proc.stdout.strip().splitlines()[-1])
    assert (n1 - n0, n2 - n1) == (1, 1)


def test_drop_pending_compiles_leaves_nothing_for_exit(monkeypatch):
    # a worker held for exit (`finish_at_exit`) and one deferred job: after the drop the exit
    # handler has nothing to wait for, and the worker takes no new job (the process's other
    # workers are out of its reach here: a registry of this one alone)
    import weakref

    monkeypatch.setattr(bc, "_ACTIVE", weakref.WeakSet())
    bg = bc.BackgroundCompiles()
    bg.finish_at_exit()
    program = bc.TieredProgram(None, 0)
    bg.defer(program, lambda p: None, keep=True)
    bc.drop_pending_compiles()
    assert not bg.finish_all and bg.closing and not bg._deferred and not bg.busy()
    bg.defer(program, lambda p: None)
    assert not bg._deferred
