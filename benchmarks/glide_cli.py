"""``prahv glide`` as a user runs it: whole-command wall and CPU time per run, with the command's own stage breakdown.

Each run is a fresh process (``python -m prahv_jax.cli glide ... --json``), so start-up (Python,
JAX, the package) is included. The first run with an empty ``--fresh`` cache folder measures a
fresh cache (for ``--model panel``: the panel database sweep and fit, every compile); later runs
measure the warm cache. CPU time is the child's user + system time (``resource.getrusage``):
on a machine shared with other jobs it is the steadier figure (wall time grows with the load).
The command runs in a scratch folder, so ``PYTHONPATH`` alone says which checkout is measured
(``python -m`` would otherwise put the current folder first).

Usage::

    python benchmarks/glide_cli.py [--model paper] [--case "B(30,10-5,5)"] [--runs 3] [--fresh] [-- extra glide options]

Prints one JSON line per run: ``run``, ``wall_s``, ``cpu_s``, ``load_average`` (1 min, at the start), ``exit``,
``main_thread_run_delay_s`` (how long the command's main thread waited for a CPU while runnable, from Linux
schedstat) and ``wall_less_run_delay_s`` (wall minus that: on a shared machine an upper bound of the idle
wall time, since waits on the command's other threads, themselves delayed, stay in it),
``converged``, ``path_length_m``, ``panel_resim_path_length_m`` (panel only), ``timings`` (the command's
stages: start-up, imports, model, problem, solve and verification with the solver's load/compile and run
and the re-simulation, panel check, report; wall and CPU seconds; the CPU of a stage includes the
program-prefetch thread's) and ``versions`` (jax, jaxlib, numpy, ml_dtypes).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import threading
import time


def _main_thread_run_delay(pid: int) -> float | None:
    """Seconds the process's main thread has waited for a CPU while runnable (Linux schedstat) [s]."""
    try:
        with open(f"/proc/{pid}/task/{pid}/schedstat") as f:
            return int(f.read().split()[1]) * 1e-9
    except (OSError, ValueError, IndexError):
        return None


def _run_once(cmd: list[str], env: dict) -> dict:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load = os.getloadavg()[0]
    t0 = time.perf_counter()
    delay = None
    with tempfile.TemporaryDirectory(prefix="prahv-glide-cli-cwd-") as cwd:
        with subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd) as proc:
            # the main thread's run delay, sampled every 20 ms until the command ends (the last sample
            # is at most 20 ms old); the pipes are drained on threads meanwhile
            texts: dict[str, str] = {}
            pumps = [threading.Thread(target=lambda k=k, f=f: texts.__setitem__(k, f.read()))
                     for k, f in (("out", proc.stdout), ("err", proc.stderr))]
            for t in pumps:
                t.start()
            while proc.poll() is None:
                delay = _main_thread_run_delay(proc.pid) or delay
                time.sleep(0.02)
            for t in pumps:
                t.join()
    stdout, stderr = texts.get("out", ""), texts.get("err", "")
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    try:
        out = json.loads(stdout.strip().splitlines()[-1])
    except (IndexError, json.JSONDecodeError):
        out = {}
    return {"wall_s": round(wall, 3), "cpu_s": round(cpu, 3), "load_average": load, "exit": proc.returncode,
            "main_thread_run_delay_s": None if delay is None else round(delay, 3),
            "wall_less_run_delay_s": None if delay is None else round(wall - delay, 3),
            "converged": out.get("converged"), "path_length_m": out.get("path_length_m"),
            "panel_resim_path_length_m": out.get("panel_resim_path_length_m"), "timings": out.get("timings"),
            "stderr_tail": stderr.strip().splitlines()[-3:] if proc.returncode else None}


def _versions() -> dict:
    """Installed versions of what the start-up time depends on (ml_dtypes: see the README's glide_cli section)."""
    from importlib import metadata

    out = {}
    for name in ("jax", "jaxlib", "numpy", "ml_dtypes"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="paper")
    ap.add_argument("--case", default="B(30,10-5,5)")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--fresh", action="store_true", help="start from an empty cache folder (PRAHV_CACHE_DIR)")
    ap.add_argument("extra", nargs="*", help="further prahv glide options (after --)")
    args = ap.parse_args()
    env = dict(os.environ)
    tmp = None
    if args.fresh:
        tmp = tempfile.TemporaryDirectory(prefix="prahv-glide-cli-")
        env["PRAHV_CACHE_DIR"] = tmp.name
    cmd = [sys.executable, "-m", "prahv_jax.cli", "glide", "--model", args.model, "--case", args.case, "--json", *args.extra]
    versions = _versions()
    for i in range(args.runs):
        print(json.dumps({"run": i + 1, "model": args.model, "case": args.case, "fresh_cache": bool(args.fresh and i == 0),
                          **_run_once(cmd, env), "versions": versions}), flush=True)
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
