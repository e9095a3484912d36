"""Stage "design": the gradient-based design studies (minimum-drag nose, geometry recovery, glide)."""

from __future__ import annotations

import importlib

import numpy as np

from ._context import Context, one_line, verdict


def _optional(module: str, name: str):
    try:
        return getattr(importlib.import_module(module, __package__), name)
    except (ImportError, AttributeError):
        return None


def _plot_nose(path, studies: dict):
    from ._figures import _plt, _save

    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=110)
    for name, r in studies.items():
        curve = r.get("curve")
        if curve:
            if isinstance(curve, dict):
                n, cd = np.asarray(curve["exponent"]), np.asarray(curve["cd"])
            else:
                n = np.asarray([p["exponent"] if isinstance(p, dict) else p[0] for p in curve])
                cd = np.asarray([p["cd"] if isinstance(p, dict) else p[1] for p in curve])
            line, = ax.plot(n, cd, "-o", ms=3, label=f"{name}")
            ax.plot([r["exponent"]], [r["cd"]], "*", ms=14, color=line.get_color(), label=f"{name} optimum n = {r['exponent']:.3f}")
    ax.axvline(0.69, color="k", ls=":", lw=1, label="Mason & Lee 1994: ~0.69")
    ax.axvline(0.75, color="grey", ls="--", lw=1, label="NACA TR-1306 tests: 0.75")
    ax.set_xlabel("nose exponent n [-]")
    ax.set_ylabel("CD [-] (Mach 10, 30 km, alpha 0)")
    ax.set_title("Minimum-drag nose exponent")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def stage_design(ctx: Context) -> None:
    """Run each available design study on its quick settings and report the plain-data results.

    Args:
        ctx: run context.
    """
    sec = ctx.report.section("Design studies (gradients from shape to trim and glide)")
    quick = ctx.settings.design_quick
    sec.text("Studies beyond the paper, made possible by the differentiable chain: every gradient is exact (autodiff) and "
             "checked against central differences. Run here on the studies' quick settings." if quick else
             "Studies beyond the paper, made possible by the differentiable chain (exact gradients, checked against central differences).")
    errors = []
    wanted = ctx.settings.design_studies
    compare = _optional(".._design._nose", "compare_pressure_models") if "nose" in wanted else None
    if compare is not None:
        try:
            res = compare(quick=quick)
            studies = res["studies"]
            rows = []
            for name, r in studies.items():
                rows.append([name, r["exponent"], r["cd"], r.get("iterations"), r.get("gradient_fd_rel_error"), 0.69,
                             verdict(r["exponent"], 0.69, rtol=0.1, note="pressure model and blunt tip move the optimum")])
            sec.table(["pressure model", "optimal n [-]", "CD at optimum [-]", "Newton iterations", "gradient vs FD rel. error",
                       "literature n (Mason & Lee)", "verdict (10%)"], rows, caption="Minimum-drag nose exponent at Mach 10, 30 km, alpha 0")
            if res.get("explanation"):
                sec.text(str(res["explanation"]))
            plot = _optional("..plotting._design", "plot_nose_exponent")
            png = None
            if plot is not None:
                try:
                    png = plot(studies, ctx.path("figures/design_nose_exponent.png"), force=True)
                except Exception:  # noqa: BLE001 - fall back to the report's own figure
                    png = None
            if png is None:
                png = _plot_nose(ctx.path("figures/design_nose_exponent.png"), studies)
            ctx.add_figure(sec, png, "CD against the nose exponent n with the optimum of each pressure model and the literature values")
        except Exception as exc:  # noqa: BLE001
            errors.append(f"minimum-drag nose: {one_line(exc)}")
    recover = _optional(".._design._calibrate", "recover_geometry") if "calibrate" in wanted else None
    if recover is not None:
        try:
            r = recover(quick=quick)
            rows = [[k, r["rms_before"].get(k), r["rms_after"].get(k),
                     "lower after the fit" if r["rms_after"].get(k, 0) <= r["rms_before"].get(k, 0) else "higher after the fit"]
                    for k in r["rms_before"]]
            sec.table(["coefficient", "RMS mismatch before (paper refs)", "RMS mismatch after", "verdict"], rows,
                      caption="Recovering the paper's unpublished geometry: panel model fitted to Eq. 9")
            init = r.get("initial_parameters", {})
            plaus = r.get("plausibility") or {}
            rows = [[k, init.get(k), v, plaus.get(k, "") if isinstance(plaus, dict) else ""] for k, v in r["parameters"].items()]
            sec.table(["parameter", "project default", "recovered", "plausibility"], rows, caption="Recovered geometry parameters")
            if isinstance(plaus, str):
                sec.text(plaus)
            plot = _optional("..plotting._design", "plot_calibration")
            if plot is not None:
                png = plot(r, ctx.path("figures/design_calibration.png"), force=True)
                ctx.add_figure(sec, png, "Geometry recovery: RMS mismatch to Eq. 9 before and after the fit, and the cost history")
        except Exception as exc:  # noqa: BLE001
            errors.append(f"geometry recovery: {one_line(exc)}")
    glide = _optional(".._design._glide", "longer_glide") if "glide" in wanted else None
    if glide is not None:
        try:
            r = glide(quick=quick)
            b, o = r.get("baseline", {}), r.get("optimum", {})
            rows = [["path length [km]", b.get("path_km"), o.get("path_km")]]
            for k in sorted(set(b.get("design", {})) | set(o.get("design", {}))) if isinstance(b.get("design"), dict) else []:
                rows.append([k, b["design"].get(k), o.get("design", {}).get(k)])
            sec.table(["quantity", "baseline", "optimum"], rows,
                      caption="A longer glide: B(30,10-5,5) energy-state path length over nose exponent and fin size")
            sec.text(f"Gain {r.get('gain_percent', float('nan')):.3g}% (converged: {r.get('converged')}); gradient against central "
                     f"differences: relative error {r.get('gradient_fd_rel_error', float('nan')):.2g}. {r.get('method', '') or r.get('note', '')}")
            plot = _optional("..plotting._design", "plot_glide")
            if plot is not None:
                png = plot(r, ctx.path("figures/design_longer_glide.png"), force=True)
                ctx.add_figure(sec, png, "Longer glide: path-length history and trimmed alpha/elevator of the baseline and the optimum")
        except Exception as exc:  # noqa: BLE001
            errors.append(f"longer glide: {one_line(exc)}")
    if "glide" not in wanted:
        sec.text("The longer-glide study (B(30,10-5,5) path length over fin size and nose exponent) runs in the full report only.")
    if compare is None and recover is None and glide is None:
        raise RuntimeError("no design study found in prahv_jax._design")
    if errors:
        raise RuntimeError("; ".join(errors))
