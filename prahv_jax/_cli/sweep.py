"""``prahv sweep``: evaluate an aero model over a Mach x alpha x elevator x altitude grid.

Writes a NetCDF database (and optionally a MATLAB .mat file); resumable after an interruption:
rerun the same command and it continues from the chunks already written. Runs over several
processes with ``--coordinator HOST:PORT --num-processes N --process-id I`` (or under srun/mpirun):
the chunks are shared out, process 0 writes the files (docs/cluster.md).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from .._errors import PrahvInputError
from .._resources import DEFAULT_LIMITS, GIB
from ._checks import check_outputs, refuse_ignored
from ._cluster import add_cluster_flags, cluster_from_args, cluster_report
from ._common import add_force_flag, add_grid_flags, add_json_flag, finite_float, grid_ranges

RESOLUTIONS = ("coarse", "default", "fine")


def register(subparsers) -> None:
    """Add the ``sweep`` subcommand."""
    p = subparsers.add_parser(
        "sweep",
        help="aero database over Mach x alpha x elevator x altitude (NetCDF / .mat)",
        description="Sweep an aero model over a grid and save it as NetCDF (and .mat). "
        "Ranges are start:stop:step (inclusive) or comma lists; they replace the --grid's vectors.",
    )
    p.add_argument("--grid", choices=("paper", "coarse"), default="paper", help="base grid (default paper: 278,103 conditions)")
    add_grid_flags(p)
    p.add_argument("--out", required=True, help="output NetCDF file (.nc)")
    p.add_argument("--mat", help="also write a MATLAB .mat file (Simulink n-D lookup-table layout)")
    p.add_argument("--model", choices=("panel", "paper"), default="panel", help="model to sweep (default panel)")
    p.add_argument("--resolution", choices=RESOLUTIONS, default="default", help="panel mesh resolution")
    p.add_argument("--cp-model", default="dahlem-buck", help="panel pressure model (default dahlem-buck)")
    p.add_argument("--x-cg", type=float, default=0.7, help="centre of mass as a fraction of the body length (0.5..0.9)")
    p.add_argument("--chunk-size", type=int, default=1, help="Mach breakpoints per checkpoint chunk (default 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--max-conditions", type=finite_float, default=DEFAULT_LIMITS.max_conditions,
                   help=f"refuse grids of more conditions (default {DEFAULT_LIMITS.max_conditions:.3g})")
    p.add_argument("--max-memory-gb", type=finite_float, default=DEFAULT_LIMITS.max_memory_bytes / GIB,
                   help=f"refuse sweeps estimated to need more memory [GiB] (default {DEFAULT_LIMITS.max_memory_bytes / GIB:g})")
    p.add_argument("--max-hours", type=finite_float, default=DEFAULT_LIMITS.max_seconds / 3600,
                   help=f"refuse sweeps estimated to take longer [h] (default {DEFAULT_LIMITS.max_seconds / 3600:g})")
    add_cluster_flags(p)
    add_force_flag(p)
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args) -> dict:
    """Run the sweep; returns conditions, triangles, seconds, compile_seconds, path."""
    from .._database import make_grid, run_sweep
    from .._checkpoint_state import inspect_checkpoint, partial_path, refuse_stale
    from .._validation import check_range

    limits = sweep_limits(args)
    grid = make_grid(
        base=args.grid,
        **grid_ranges(args),
        max_conditions=sys.maxsize,  # the estimate below applies --max-conditions with the full estimate
    )
    if args.chunk_size < 1:
        raise PrahvInputError(f"--chunk-size must be >= 1, got {args.chunk_size}")
    check_range("--x-cg", args.x_cg, 0.5, 0.9)
    if args.model == "paper":
        refuse_ignored(args, ("--cp-model", "--resolution"), because="with --model paper (a fitted polynomial, no mesh)")
    check_model_envelope(args.model, grid)
    check_outputs({"--out": args.out, "--mat": args.mat}, force=args.force,
                  suffixes={"--out": (".nc",), "--mat": (".mat",)})
    check_sweep_resources(args, grid, limits)
    if not args.force:  # stale state explained before the model is built (run_sweep's process 0 clears it with --force)
        refuse_stale(inspect_checkpoint(partial_path(args.out), None))
    t0 = time.perf_counter()
    cluster = cluster_from_args(args)  # before any JAX computation
    # process 0 builds the model (compiling its programs into the shared cache) and hands it to the others
    # through the output folder: they load it (~0.01 s) instead of building it again (~0.8 s of CPU)
    out = Path(args.out)
    model, attrs, triangles = cluster.share("sweep-model", lambda: _sweep_model(args), path=out.with_name(f".{out.name}.model.pkl"))
    evaluate = _chunk_evaluator(args.model, model)
    attrs["creation_inputs"] = {
        "grid": args.grid, "model": args.model, "resolution": args.resolution, "cp_model": args.cp_model,
        "x_cg": args.x_cg, "chunk_size": args.chunk_size,
        "precision": "float32" if getattr(args, "float32", False) else "float64",
    }
    report: dict = {}
    run_sweep(
        evaluate, grid, attrs=attrs, path=args.out, mat_path=args.mat, chunk_size=args.chunk_size,
        force=args.force, progress=not args.no_progress, report=report, limits=limits, cluster=cluster,
    )
    seconds = time.perf_counter() - t0
    cs = report.get("chunk_seconds", [])
    compile_s = max(cs[0] - float(np.median(cs[1:])), 0.0) if len(cs) > 1 else (cs[0] if cs else 0.0)
    return {
        **cluster_report(cluster),
        "conditions": grid.size,
        "shape": list(grid.shape),
        "triangles": triangles,
        "seconds": seconds,
        "compile_seconds": compile_s,
        "chunks": report.get("chunks"),
        "chunks_resumed": report.get("chunks_resumed"),
        "chunks_computed": report.get("chunks_computed"),
        "path": str(args.out),
        "mat_path": None if args.mat is None else str(args.mat),
    }


def _chunk_evaluator(kind: str, model):
    """The chunk evaluator of `run_sweep` for a model of `_sweep_model` (``kind``: ``paper`` or ``panel``)."""
    from .._database import model_chunk_evaluator, panel_chunk_evaluator

    return model_chunk_evaluator(model) if kind == "paper" else panel_chunk_evaluator(model)


def _sweep_model(args):
    """The model the flags name: (model, database attributes, triangles)."""
    from .._version import __version__
    from .._model_resolver import aero_model_by_name
    from .._source_fingerprint import source_fingerprint

    if args.model == "paper":
        from .. import constants as c

        model = aero_model_by_name("paper", x_cg=args.x_cg)
        attrs = {
            "model": "paper", "S_ref_m2": model.s_ref, "L_ref_m": model.l_ref, "x_cg": c.PAPER_XCG_FRACTION,
            "components": "CL CD Cm CN CA (CA_base and CD_friction not modelled: 0)",
            "prahv_jax_version": __version__, "prahv_jax_source_fingerprint": source_fingerprint(),
        }
        triangles = 0
    else:
        from .._aero._pressure import pressure_model_from_name
        from .._models import panel_attrs

        pressure_model_from_name(args.cp_model)  # validates the name
        model = aero_model_by_name("panel", resolution=args.resolution, x_cg=args.x_cg, pressure_model=args.cp_model)
        attrs = panel_attrs(model, resolution=args.resolution, pressure_model=args.cp_model, x_cg=args.x_cg)
        triangles = int(attrs.get("triangles", 0))
    return model, attrs, triangles


def check_model_envelope(model: str, grid) -> None:
    """Refuse grid breakpoints outside the envelope of the model being swept (paper: 0-80 km)."""
    from .._envelope import check_inside

    if model == "paper":
        from .._fit._paper import PAPER_ENVELOPE as envelope
    else:
        from .._aero._conditions import PANEL_ENVELOPE as envelope
    check_inside(envelope, model=model, mach=grid.mach, alpha_deg=grid.alpha_deg, elevator_deg=grid.elevator_deg,
                 altitude_km=grid.altitude_km)


def sweep_limits(args):
    """The `Limits` of ``--max-conditions``, ``--max-memory-gb``, ``--max-hours`` (each > 0, finite)."""
    from .._resources import Limits
    from .._validation import check_positive

    for flag in ("--max-conditions", "--max-memory-gb", "--max-hours"):
        check_positive(flag, getattr(args, flag[2:].replace("-", "_")))
    return Limits(max_conditions=int(args.max_conditions), max_memory_bytes=int(args.max_memory_gb * GIB),
                  max_seconds=float(args.max_hours) * 3600.0)


def check_sweep_resources(args, grid, limits) -> None:
    """Estimate memory, disk and time from the grid alone; refuse above the limits (exit 2)."""
    from .._resources import CLI_LIMIT_OPTIONS, check_estimate, estimate_sweep

    triangles = {"coarse": 2_544, "default": 15_088, "fine": 85_488}.get(getattr(args, "resolution", "default"), 15_088)  # benchmarks/README.md, mesh
    est = estimate_sweep(grid.shape, chunk_size=args.chunk_size, model=args.model, triangles=triangles,
                         to_file=True, mat=args.mat is not None)
    check_estimate(est, what="sweep", limits=limits, path=args.out, options=CLI_LIMIT_OPTIONS)
