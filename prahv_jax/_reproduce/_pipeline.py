"""The whole paper from one call: mesh -> aero -> database and fit -> heating -> stability -> glide -> design.

`reproduce(out, quick=...)` runs every stage in order into the folder `out` and writes
``report.md`` and ``report.html`` (every paper table beside the project's values with a one-line
verdict per row), PNG figures under ``figures/`` and the data files (NetCDF and MATLAB
database, STL mesh, glide NetCDF). Every number in the report is computed in that run; the
paper's values come from `prahv_jax.constants` and the paper-model modules and are labelled as
the paper's. A stage that fails is recorded in the report with its error message (traceback in
``logs/``) and the run goes on; the result says which stages failed.
"""

from __future__ import annotations

import datetime
import os
import platform
import time
from pathlib import Path

from .._errors import PrahvInputError
from ._context import Context, run_stage, settings_for
from ._report import Report

STAGES: tuple[tuple[str, str, str, tuple[str, ...]], ...] = (
    ("mesh", "Geometry: Table 1 and Fig. 3b", "._stage_mesh:stage_mesh", ()),
    ("aero", "Panel aerodynamics: Fig. 4 conditions", "._stage_aero:stage_aero", ()),
    ("database", "Aero database and fitted model: Eq. 8-9, Table 2, Figs. 5-7", "._stage_database:stage_database", ()),
    ("heating", "Nose heating: Eq. 10, Figs. 9a and 9b", "._stage_heating:stage_heating", ()),
    ("stability", "Stability: trim angle, Eq. 12, poles, Fig. 10", "._stage_stability:stage_stability", ()),
    ("six_dof", "Beyond the paper: mass properties from the geometry, the Eq. 12 point revisited",
     "._stage_six_dof:stage_six_dof", ()),
    ("gnc", "Beyond the paper: 6-DOF autopilot, closed-loop glide, Monte Carlo", "._stage_gnc:stage_gnc", ()),
    ("glide", "Glide trajectories: Table 3, Figs. 12 and 13", "._stage_glide:stage_glide", ()),
    ("design", "Design studies (gradients from shape to trim and glide)", "._stage_design:stage_design", ()),
    ("validation", "Validation: pressure methods, friction and the default choice", "._stage_validation:stage_validation", ()),
)
"""(name, report section title, "module:function", stages it needs) in run order."""

STAGE_NAMES: tuple[str, ...] = tuple(s[0] for s in STAGES)
"""Names of the stages, in run order."""


def _load(spec: str):
    import importlib

    mod, fn = spec.split(":")
    return getattr(importlib.import_module(mod, __package__), fn)


def _check_out(out: Path, force: bool) -> None:
    if out.exists() and not out.is_dir():
        raise PrahvInputError(f"--out {out} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise PrahvInputError(f"--out {out} is not empty; pass --force (force=True) to overwrite its files, or choose another folder")
    for parent in out.parents:  # the nearest existing ancestor must be a folder
        if parent.exists():
            if not parent.is_dir():
                raise PrahvInputError(f"--out {out}: {parent} is a file, not a folder")
            break


def reproduce(
    out: str | os.PathLike,
    *,
    quick: bool = False,
    force: bool = False,
    progress: bool = True,
    stages: tuple[str, ...] | None = None,
) -> dict:
    """Run the whole paper pipeline into `out` and write ``report.md`` / ``report.html``.

    Args:
        out: output folder (created; must be empty unless `force`).
        quick: small settings (coarse mesh and grid, one glide case): about 2 minutes on 2 cores,
            against about 10 for the full run.
        force: overwrite the files of an earlier run in `out`.
        progress: one line per stage (with its wall time [s]) and progress bars on stderr.
        stages: run only these stages (names in `STAGE_NAMES`); default all.

    Returns:
        dict with ``ok`` (no stage failed), ``report_md``, ``report_html``, ``stages`` (name,
        ok, seconds [s], error), ``failed`` (names), ``not_reproduced`` (one line per paper result
        computed but not reproduced, e.g. a constrained glide that did not converge), ``figures`` and ``files`` (paths relative
        to `out`), ``seconds`` (total wall time [s]) and ``quick``.

    Raises:
        PrahvInputError: `out` is a non-empty folder and `force` is False, or an unknown stage.

    Example:
        >>> result = reproduce("out", quick=True)          # doctest: +SKIP
        >>> result["ok"], result["report_md"]              # doctest: +SKIP
        (True, 'out/report.md')
    """
    from .._source_fingerprint import source_fingerprint
    from .._version import __version__

    out = Path(out)
    if stages is not None:
        unknown = [s for s in stages if s not in STAGE_NAMES]
        if unknown:
            raise PrahvInputError(f"unknown stage(s) {', '.join(unknown)}; valid: {', '.join(STAGE_NAMES)}")
    _check_out(out, force)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:  # read-only disk, no permission
        raise PrahvInputError(f"--out {out}: cannot create the folder ({exc.strerror or exc})") from None
    settings = settings_for(quick)
    report = Report(title="PRAHV reproduction report" + (" (quick settings)" if quick else ""))
    ctx = Context(out=out, settings=settings, report=report, force=force, progress=progress)
    t0 = time.perf_counter()
    started = datetime.datetime.now(datetime.timezone.utc)
    for name, title, spec, needs in STAGES:
        if stages is not None and name not in stages:
            continue
        run_stage(ctx, name, title, _load(spec), needs=needs)
    total = time.perf_counter() - t0
    failed = [s.name for s in ctx.stages if not s.ok]
    # preamble, summary first, data files last
    import jax

    report.preamble += [
        f"Generated by `prahv reproduce{' --quick' if quick else ''}` (prahv_jax {__version__}, source fingerprint {source_fingerprint()[:12]}) on "
        f"{started.strftime('%Y-%m-%d %H:%M UTC')}, {platform.machine()} with {os.cpu_count()} CPU cores, JAX {jax.__version__} "
        f"on {jax.devices()[0].platform}, {'float64' if jax.config.jax_enable_x64 else 'float32'}; total wall time {total:.0f} s.",
        "Every number below was computed in this run. Columns and rows marked 'paper' are the paper's printed values "
        "(from prahv_jax.constants and the paper-model modules); everything else is the project's. Conventions: SI and radians "
        "inside; tables show degrees, km and Mach where the paper does.",
        f"Settings: mesh '{settings.resolution}', database grid '{settings.grid}', glide cases {', '.join(settings.glide_cases)}"
        + (f" and {settings.glide_heating_case} with Q_max" if settings.glide_heating_case else "") + ".",
    ]
    summary = report.section("Summary: stages")
    summary.table(["stage", "status", "wall time [s]", "message"],
                  [[s.name, "ok" if s.ok else ("skipped" if s.skipped else "FAILED"), s.seconds, s.error or s.skipped] for s in ctx.stages],
                  caption="Stages of this run")
    if failed:
        summary.text(f"**{len(failed)} stage(s) failed: {', '.join(failed)}.** Their sections say why; `prahv reproduce` exits with status 1.")
    if ctx.not_reproduced:
        summary.text("**Paper results not reproduced in this run** (see their sections): " + "; ".join(ctx.not_reproduced) + ".")
    report.sections.insert(0, report.sections.pop())
    files = report.section("Data files")
    files.table(["file", "content"], ctx.files + [("figures/", f"{len(ctx.figures)} PNG figures"), ("report.md, report.html", "this report")],
                caption="Files written into the output folder")
    md, html_ = report.write(out)
    return {
        "ok": not failed,
        "report_md": str(md),
        "report_html": str(html_),
        "stages": [{"name": s.name, "ok": s.ok, "seconds": s.seconds, "error": s.error or s.skipped} for s in ctx.stages],
        "failed": failed,
        "not_reproduced": list(ctx.not_reproduced),
        "figures": list(ctx.figures),
        "files": [f for f, _ in ctx.files],
        "seconds": total,
        "quick": quick,
    }
