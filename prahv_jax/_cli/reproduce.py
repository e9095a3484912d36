"""``prahv reproduce``: the whole paper from one command, into a report with figures and data files."""

from __future__ import annotations

from ._common import add_force_flag, add_json_flag


def register(subparsers) -> None:
    """Add the ``reproduce`` subcommand."""
    p = subparsers.add_parser(
        "reproduce",
        help="rebuild every result of the paper into DIR/report.md, report.html, figures and data files",
        description="Mesh -> panel aerodynamics -> aero database over the paper's envelope, fit and statistics -> "
        "heating -> trim, linearisation, stability -> 6-DOF mass properties, autopilot and Monte Carlo -> all glide "
        "cases -> design studies -> validation of the pressure and friction methods. Writes DIR/report.md and DIR/report.html "
        "(every paper table beside the project's values, one verdict per row), DIR/figures/*.png and the data files. "
        "Exit status 1 if any stage failed (its section in the report says why).",
    )
    p.add_argument("--out", required=True, help="output folder (must be empty unless --force)")
    p.add_argument("--quick", action="store_true", help="coarse mesh and grid, one glide case: about 2 minutes (smoke test)")
    p.add_argument("--stages", help="comma-separated subset of stages to run (mesh,aero,database,heating,stability,six_dof,gnc,glide,design,validation; default all)")
    p.add_argument("--no-progress", action="store_true", help="no stage lines or progress bars on stderr")
    p.add_argument("--no-compilation-cache", action="store_true", help="do not use JAX's persistent compilation cache")
    add_force_flag(p)
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args) -> dict:
    """Run the pipeline; returns ok, report paths, stage times, failed stages, figures and files."""
    from .._errors import PrahvInputError
    from .._reproduce._pipeline import STAGE_NAMES, reproduce
    from ._checks import check_outputs

    stages = None
    if args.stages is not None:
        stages = tuple(s.strip() for s in args.stages.split(","))
        if not all(stages):
            raise PrahvInputError(
                f"--stages: expected comma-separated names from {', '.join(STAGE_NAMES)}, got {args.stages!r} "
                "(leave --stages out to run every stage)"
            )
        unknown = [s for s in stages if s not in STAGE_NAMES]
        if unknown:
            raise PrahvInputError(f"--stages: unknown stage(s) {', '.join(unknown)}; valid: {', '.join(STAGE_NAMES)}")
    check_outputs({"--out": args.out}, force=args.force, folders=("--out",))
    if not args.no_compilation_cache:
        try:
            from .._trajectory._compile_cache import enable_compilation_cache

            enable_compilation_cache()
        except (ImportError, OSError):
            pass
    result = reproduce(args.out, quick=args.quick, force=args.force, progress=not args.no_progress, stages=stages)
    import sys

    for line in result.get("not_reproduced", []):
        print(f"prahv: note: not reproduced: {line}", file=sys.stderr)
    if not result["ok"]:
        print(f"prahv: failed: stage(s) {', '.join(result['failed'])} failed; see {result['report_md']}", file=sys.stderr)
        args.exit_status = 1
    return result
