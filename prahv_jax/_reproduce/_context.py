"""Shared state of a `prahv reproduce` run: settings, stage results and the stage runner.

A stage is a function ``stage(ctx) -> None`` that computes its results, writes its files and
figures into ``ctx.out`` and appends one report section. The runner times it, prints one line
per stage on stderr and turns any exception into a recorded failure (message in the report,
traceback in ``logs/<stage>.txt``) so the remaining stages still run.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any, Callable

from .._atomic import atomic_write_text
from ._report import Report, Section


@dataclasses.dataclass(frozen=True)
class Settings:
    """What a run computes (full paper or the quick smoke-test settings).

    Attributes:
        quick: the quick settings are in use.
        resolution: mesh resolution name of the panel model ("coarse" or "default").
        grid: database grid name ("paper": 278,103 conditions; "coarse": 3,465).
        glide_cases: Table 3 cases solved without a heating limit.
        glide_heating_case: the heating-constrained case (None: skipped).
        glide_elevator_limit_deg: also solve each case with this |elevator| limit [deg] (None: no).
        glide_segments: shooting segments per glide.
        glide_intervals: control intervals per segment.
        glide_steps: integration steps per control interval.
        design_quick: run the design studies on their small settings.
        glide_verify: re-simulate each optimum with PCHIP alpha and an adaptive solver.
        glide_workers: worker processes solving glide cases side by side (compilation-bound).
        design_studies: which design studies run ("nose", "calibrate", "glide").
    """

    quick: bool
    resolution: str
    grid: str
    glide_cases: tuple[str, ...]
    glide_heating_case: str | None
    glide_elevator_limit_deg: float | None
    glide_segments: int
    glide_intervals: int
    glide_steps: int
    design_quick: bool
    glide_verify: bool = True
    glide_workers: int = 1
    design_studies: tuple[str, ...] = ("nose", "calibrate", "glide")


def settings_for(quick: bool) -> Settings:
    """The run settings: the full paper (``quick=False``) or the quick smoke test.

    Args:
        quick: small settings (coarse mesh and grid, one glide case, short design studies).

    Returns:
        `Settings`.

    Example:
        >>> settings_for(True).grid
        'coarse'
    """
    from .. import constants as c
    from .._trajectory._problem import TABLE3_CASES

    if quick:
        return Settings(
            quick=True, resolution="coarse", grid="coarse", glide_cases=(TABLE3_CASES[0],), glide_heating_case=None,
            glide_elevator_limit_deg=None, glide_segments=4, glide_intervals=2, glide_steps=2, design_quick=True,
            glide_verify=False, design_studies=("nose", "calibrate"),
        )
    del c
    return Settings(
        quick=False, resolution="default", grid="paper", glide_cases=tuple(TABLE3_CASES), glide_heating_case="B(50,10-5,3)",
        glide_elevator_limit_deg=None, glide_segments=10, glide_intervals=4, glide_steps=4, design_quick=True,
        glide_workers=max(1, min(2, os.cpu_count() or 1)),
    )


@dataclasses.dataclass
class StageResult:
    """Outcome of one stage.

    Attributes:
        name: stage name. ok: it finished without an exception. seconds: wall time [s].
        error: one-line error message (failed stages). skipped: reason when not run.
    """

    name: str
    ok: bool
    seconds: float
    error: str = ""
    skipped: str = ""


@dataclasses.dataclass
class Context:
    """Mutable state passed from stage to stage (results other stages need, files, figures).

    Attributes:
        out: output folder. settings: `Settings`. report: the `Report` being built.
        force: overwrite existing files. progress: print stage lines and bars on stderr.
        results: plain-data results by key (e.g. "database", "fit", "eq12") for later stages.
        files: data files written, (path relative to out, description).
        figures: figure paths relative to out.
        stages: `StageResult` of each stage run so far.
        not_reproduced: one line per paper result a stage computed but could not reproduce
            (listed in the report's summary; not a stage failure).
    """

    out: Path
    settings: Settings
    report: Report
    force: bool = False
    progress: bool = True
    results: dict[str, Any] = dataclasses.field(default_factory=dict)
    files: list[tuple[str, str]] = dataclasses.field(default_factory=list)
    figures: list[str] = dataclasses.field(default_factory=list)
    stages: list[StageResult] = dataclasses.field(default_factory=list)
    not_reproduced: list[str] = dataclasses.field(default_factory=list)

    def path(self, name: str) -> Path:
        """Absolute path of a file in the output folder (sub-folders created)."""
        p = self.out / name
        p.parent.mkdir(parents=True, exist_ok=True)
        return p

    def add_file(self, path, description: str) -> None:
        """Record a data file written into the output folder."""
        self.files.append((str(Path(path).resolve().relative_to(self.out.resolve())), description))

    def add_figure(self, section: Section, path, caption: str) -> None:
        """Add a PNG to a report section (path relative to the output folder)."""
        rel = str(Path(path).resolve().relative_to(self.out.resolve()))
        self.figures.append(rel)
        section.figure(rel, caption)

    def log(self, message: str) -> None:
        """One progress line on stderr (when progress is on)."""
        if self.progress:
            print(f"[reproduce] {message}", file=sys.stderr, flush=True)

    def failed(self, name: str) -> bool:
        """True when the stage `name` ran and failed (or was skipped)."""
        return any(s.name == name and not s.ok for s in self.stages)


def one_line(exc: BaseException) -> str:
    """An exception as one line: ``Type: message`` (first line of the message)."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".strip()


def run_stage(ctx: Context, name: str, title: str, stage: Callable[[Context], None], *, needs: tuple[str, ...] = ()) -> StageResult:
    """Run one stage, timing it and recording any failure instead of raising.

    Args:
        ctx: the run context.
        name: short stage name (also the log file name).
        title: report section title used for a failure notice.
        stage: ``stage(ctx)``.
        needs: stages whose failure means this one is skipped.

    Returns:
        The `StageResult` (also appended to ``ctx.stages``).
    """
    missing = [n for n in needs if ctx.failed(n)]
    if missing:
        res = StageResult(name, False, 0.0, skipped=f"skipped: needs {', '.join(missing)}, which failed")
        ctx.stages.append(res)
        ctx.report.section(title).text(f"**Stage `{name}` was {res.skipped}.**")
        ctx.log(f"{name}: {res.skipped}")
        return res
    ctx.log(f"{name} ...")
    n_sections = len(ctx.report.sections)
    t0 = time.perf_counter()
    try:
        stage(ctx)
        res = StageResult(name, True, time.perf_counter() - t0)
        ctx.log(f"{name}: done in {res.seconds:.1f} s")
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - a failed stage must not end the run
        seconds = time.perf_counter() - t0
        msg = one_line(exc)
        try:
            atomic_write_text(ctx.path(f"logs/{name}.txt"), "".join(traceback.format_exception(exc)))
        except OSError:
            pass
        res = StageResult(name, False, seconds, error=msg)
        section = ctx.report.sections[-1] if len(ctx.report.sections) > n_sections else ctx.report.section(title)
        section.text(f"**Stage `{name}` FAILED after {seconds:.1f} s:** `{msg}` (traceback in `logs/{name}.txt`); "
                     "what is above this line in the section was computed before the failure.")
        ctx.log(f"{name}: FAILED after {seconds:.1f} s: {msg}")
    ctx.stages.append(res)
    return res


def relative_difference(project, paper):
    """(project - paper) / |paper|, or None where the paper value is 0 or a value is missing."""
    try:
        p, q = float(project), float(paper)
    except (TypeError, ValueError):
        return None
    if q == 0.0 or p != p or q != q:
        return None
    return (p - q) / abs(q)


def verdict(project, paper, *, rtol: float = 0.02, note: str = "") -> str:
    """A one-line verdict for a table row comparing a project value with the paper's.

    Args:
        project: the value computed in this run.
        paper: the paper's value.
        rtol: relative difference below which the row "agrees" [-].
        note: text appended when the row does not agree (the reason).

    Returns:
        e.g. ``"agrees (+0.18%)"`` or ``"differs (+25%): fins chosen, not given"``.

    Example:
        >>> verdict(1.001, 1.0)
        'agrees (+0.10%)'
    """
    if project is None:
        return "not computed"
    r = relative_difference(project, paper)
    if r is None:
        try:
            same = abs(float(project) - float(paper)) <= 1e-12
        except (TypeError, ValueError):
            return "—"
        return "agrees (both 0)" if same else ("differs (paper prints 0)" + (f": {note}" if note else ""))
    pct = 100.0 * r
    text = f"{pct:+.2f}%" if abs(pct) < 10 else f"{pct:+.0f}%"
    if abs(r) <= rtol:
        return f"agrees ({text})"
    return f"differs ({text})" + (f": {note}" if note else "")
