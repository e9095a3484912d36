"""The closed-loop Monte Carlo in blocks of runs: alone or over several processes, resumable (issue 20).

Run i's dispersions are row i of `draw_dispersions` (``jax.random.key(seed)``, all runs): with
JAX's partitionable threefry (the default, checked here) each row depends on (seed, i) alone, not
on the number of runs, so every process draws the same numbers for the runs it flies. The runs are
cut into blocks of `block_runs`, the same blocks for any number of processes; block b is flown
by process ``b % N`` (`Cluster.each`) as one jitted, vmapped call of the Monte Carlo's
`flight_statistics`, the same program with the same inputs in every process, so each block's
numbers are bitwise those of a run alone. With a checkpoint folder (``OUT.partial/``, shared by
the processes) each block is written atomically as it ends; process 0 joins the blocks in run
order and removes the folder. An interrupted Monte Carlo resumes from the blocks on disk, with
any number of processes, when its manifest matches: the inputs, the closed loop's arrays and the
code's fingerprint (`prahv_jax._source_fingerprint.source_fingerprint`); blocks flown by other
code are refused (or cleared with ``force``), never joined to this code's.

Why blocks of a fixed size and not one call per process: a vmapped program is compiled for its
batch size, and XLA does not promise the same bits for another batch size, so equal blocks are
what makes "the same result for any N" hold by construction.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import equinox as eqx
import jax
import numpy as np

from ._atomic import atomic_path, atomic_write_text
from ._checkpoint_state import SOURCE_KEY, prepare_checkpoint
from ._distributed import Cluster, check_shared_folder, input_digest, single_process
from ._errors import PrahvInputError
from ._six_dof._closed_loop import DEFAULT_STEP
from ._six_dof._monte_carlo import DISPERSION_GROUPS, Dispersions, check_groups, draw_dispersions, flight_statistics
from ._source_fingerprint import source_fingerprint
from ._version import __version__

DEFAULT_BLOCK_RUNS: int = 64
"""Runs per block (one vmapped call, one checkpoint file) [-]."""

_FORMAT = 1


@eqx.filter_jit
def _fly_block(loop, draws, dt, t_final):
    # the Monte Carlo's own per-flight reduction, vmapped over one block's draws
    return jax.vmap(lambda d: flight_statistics(loop, d, dt=dt, t_final=t_final))(draws)


def run_blocks(start: int, stop: int, block_runs: int) -> list[tuple[int, int]]:
    """The blocks ``[(i0, i1), ...]`` of runs ``start..stop-1`` (0-based), `block_runs` each (the last may be shorter)."""
    return [(i, min(i + block_runs, stop)) for i in range(start, stop, block_runs)]


def loop_digest(loop) -> str:
    """SHA-256 (16 hex digits) of a closed loop's arrays (shapes, dtypes and values) [-]."""
    h = hashlib.sha256()
    for leaf in jax.tree_util.tree_leaves(eqx.filter(loop, eqx.is_array)):
        a = np.ascontiguousarray(np.asarray(leaf))
        h.update(f"{a.dtype}{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()[:16]


def monte_carlo_in_blocks(
    loop,
    *,
    runs: int,
    seed: int,
    groups=DISPERSION_GROUPS,
    sigmas: Dispersions = Dispersions(),
    dt: float = DEFAULT_STEP,
    t_final: float | None = None,
    block_runs: int = DEFAULT_BLOCK_RUNS,
    checkpoint: str | os.PathLike | None = None,
    force: bool = False,
    cluster: Cluster | None = None,
    report: dict | None = None,
) -> tuple[dict, dict] | None:
    """N dispersed closed-loop flights, block by block, over this job's processes.

    Args:
        loop: nominal `ClosedLoop` (`nominal_closed_loop`), the same on every process.
        runs: number of flights [-]. seed: `jax.random.key` seed [-].
        groups: active dispersion groups (`DISPERSION_GROUPS`). sigmas: `Dispersions`.
        dt: integration step [s]. t_final: flight time [s] (default the plan's).
        block_runs: runs per block [-] (at most `runs`; a short last block is padded with
            nominal flights, so every block is one compiled program). The result may depend on
            it in the last bits; it does not depend on the number of processes.
        checkpoint: folder for the block files (``OUT.partial`` of the output; shared by every
            process); required with several processes. None keeps the blocks in memory.
        force: clear a checkpoint of other inputs instead of refusing it.
        cluster: this process's place in the job (default alone).
        report: when a dict is given it receives ``blocks`` (all), ``blocks_resumed`` and
            ``blocks_computed`` (this process's).

    Returns:
        On process 0: (per-run statistics: dict of NumPy arrays (runs,), draws: dict of NumPy
        arrays (runs, size)), as `run_monte_carlo` returns them; None on the other processes.

    Raises:
        PrahvInputError: runs or block_runs < 1, a negative seed, unknown groups, several
            processes without a checkpoint folder, stale checkpoint state (without `force`), a
            folder the processes do not share, or processes started with other inputs.

    Example:
        >>> run_blocks(0, 10, 4)
        [(0, 4), (4, 8), (8, 10)]
    """
    cluster = single_process() if cluster is None else cluster
    groups = check_groups(groups)
    for name, v in (("runs", runs), ("block_runs", block_runs)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise PrahvInputError(f"{name} must be a positive integer, got {v!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise PrahvInputError(f"seed must be a non-negative integer, got {seed!r}")
    if not jax.config.jax_threefry_partitionable:
        raise PrahvInputError("the Monte Carlo in blocks needs jax_threefry_partitionable (JAX's default): "
                              "without it a run's draws depend on the number of runs")
    if cluster.distributed and checkpoint is None:
        raise PrahvInputError("a Monte Carlo over several processes needs an output file: its shared checkpoint folder carries the blocks")
    tf = float(loop.guidance.plan.final_time) if t_final is None else float(t_final)
    size = min(int(block_runs), int(runs))  # runs per vmapped call
    blocks = run_blocks(0, int(runs), size)
    manifest = {
        "format": _FORMAT, "kind": "prahv monte carlo blocks",
        "grid": {"runs": int(runs), "block_runs": size},
        "seed": int(seed), "groups": list(groups), "sigmas": {g: sigmas.sigma(g).tolist() for g in DISPERSION_GROUPS},
        "dt_s": float(dt), "t_final_s": tf, "loop": loop_digest(loop), "version": __version__,
        SOURCE_KEY: source_fingerprint(),
        "dtype": np.dtype(jax.numpy.result_type(float)).name,
    }
    folder = None if checkpoint is None else Path(checkpoint)

    def prepare() -> None:
        if folder is None:
            return
        state = prepare_checkpoint(folder, manifest, force=force)
        folder.mkdir(parents=True, exist_ok=True)
        if state.state == "absent" or not (folder / "manifest.json").exists():
            atomic_write_text(folder / "manifest.json", json.dumps(manifest, sort_keys=True, indent=1))

    cluster.on_leader("mc-prepare", prepare, digest=input_digest(manifest))
    if cluster.distributed:
        cluster.everywhere("mc-shared-folder", lambda: check_shared_folder(folder, manifest, cluster))
    draws = {k: np.asarray(v) for k, v in draw_dispersions(jax.random.key(int(seed)), int(runs), groups=groups, sigmas=sigmas).items()}
    kept: dict[int, dict] = {}
    done = {"blocks": len(blocks), "blocks_resumed": 0, "blocks_computed": 0}

    def fly(b: int) -> None:
        i0, i1 = blocks[b]
        if folder is not None and _load_block(folder, b, i1 - i0) is not None:
            done["blocks_resumed"] += 1
            return  # done before the interruption
        done["blocks_computed"] += 1
        n = i1 - i0  # a short last block is padded with nominal flights (zero dispersions): one program for all
        block = {k: np.concatenate([v[i0:i1], np.zeros((size - n,) + v.shape[1:], v.dtype)]) for k, v in draws.items()}
        stats = _fly_block(loop, block, float(dt), tf)
        stats = {k: np.asarray(v, dtype=np.float64)[:n] for k, v in stats.items()}
        if folder is None:
            kept[b] = stats
        else:
            _save_block(folder, b, stats)

    cluster.each("mc-blocks", len(blocks), fly, leader_first=True)

    def assemble() -> dict:
        parts = [kept[b] if folder is None else _load_block(folder, b, i1 - i0) for b, (i0, i1) in enumerate(blocks)]
        missing = [b for b, p in enumerate(parts) if p is None]
        if missing:
            raise PrahvInputError(f"process 0 cannot read block {missing[0]} of {folder}: the checkpoint folder must be shared by every process")
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    stats = cluster.on_leader("mc-assemble", assemble)
    if report is not None:
        report.update(done)
    return None if stats is None else (stats, draws)


def _block_path(folder: Path, index: int) -> Path:
    return folder / f"chunk_{index:05d}.npz"


def _save_block(folder: Path, index: int, stats: dict) -> None:
    with atomic_path(_block_path(folder, index)) as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **stats)
            f.flush()
            os.fsync(f.fileno())


def _load_block(folder: Path, index: int, n: int) -> dict | None:
    path = _block_path(folder, index)
    if not path.exists():
        return None
    try:
        with np.load(path) as z:
            out = {k: np.array(z[k]) for k in z.files}
    except Exception:  # noqa: BLE001 - a damaged block is flown again
        return None
    if not out or any(v.shape != (n,) for v in out.values()):
        return None
    return out
