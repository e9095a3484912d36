"""Stage "glide": the Table 3 cases and the heating-constrained B(50,10-5,3) (Figs. 12 and 13)."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from .. import constants as c
from .. import units
from ._context import Context, one_line


def _trajectory_arrays(sol) -> dict:
    tr = sol.trajectory
    out = {
        "t": np.asarray(tr["time"]).ravel(),
        "h": np.asarray(tr["altitude"]).ravel(),
        "v": np.asarray(tr["speed"]).ravel(),
        "gamma": np.asarray(tr["flight_path_angle"]).ravel(),
        "alpha": np.asarray(tr["alpha"]).ravel(),
        "elevator": np.asarray(tr["elevator"]).ravel(),
        "heating": np.asarray(tr["heating"]).ravel(),
        "path": np.asarray(tr["path"]).ravel(),
        "range": np.asarray(tr["range"]).ravel(),
    }
    if "alpha_node_time" in tr and "alpha_nodes" in tr:
        out["node_t"], out["node_alpha"] = np.asarray(tr["alpha_node_time"]), np.asarray(tr["alpha_nodes"])
    r = sol.resim
    if r is not None:
        out.update(resim_t=np.asarray(r.time), resim_h=np.asarray(r.altitude), resim_v=np.asarray(r.speed),
                   resim_gamma=np.asarray(r.flight_path_angle), resim_alpha=np.asarray(r.alpha))
    return out


def _write_netcdf(path, trajectories: dict, attrs: dict) -> None:
    import xarray as xr

    from .._atomic import atomic_path

    names = list(trajectories)
    n = max(len(trajectories[k]["t"]) for k in names)
    keys = ("t", "h", "v", "gamma", "alpha", "elevator", "heating", "path", "range")
    units_ = {"t": "s", "h": "m", "v": "m/s", "gamma": "rad", "alpha": "rad", "elevator": "rad", "heating": "W/m^2", "path": "m", "range": "m"}
    long = {"t": "time", "h": "altitude", "v": "speed", "gamma": "flight_path_angle", "alpha": "alpha", "elevator": "trim_elevator",
            "heating": "nose_heating_eq10", "path": "path_length", "range": "downrange"}
    data = {}
    for k in keys:
        arr = np.full((len(names), n), np.nan)
        for i, name in enumerate(names):
            v = np.asarray(trajectories[name][k])
            arr[i, : len(v)] = v
        data[long[k]] = (("case", "point"), arr, {"units": units_[k]})
    data["converged"] = (("case",), np.array([int(bool(trajectories[k].get("converged", True))) for k in names]), {"units": "1"})
    ds = xr.Dataset(data, coords={"case": names, "point": np.arange(n)}, attrs=attrs)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")


def _plot(path, trajectories: dict, *, title: str, q_max: float | None = None):
    from ._figures import plot_glide_cases

    return plot_glide_cases(path, trajectories, title=title, q_max=q_max)


@dataclasses.dataclass
class CaseResult:
    """Plain-data outcome of one glide solve (what `solve_case` returns across processes).

    Attributes:
        label: case label. converged, message: solver outcome. final_time [s], path_length [m],
        range [m], peak_heating [W/m^2], peak_elevator [rad], iterations, compile_seconds [s],
        solve_seconds [s], seconds (wall, with re-simulation) [s]; resim_error: largest relative
        end-state error of the re-simulation [-] or None; trajectory: arrays for plots and NetCDF;
        nearest: when the limit could not be reached, the converged stage at the tightest limit the
        continuation reached (a `CaseResult` whose label names that limit), else None.
    """

    label: str
    converged: bool
    message: str
    final_time: float
    path_length: float
    range: float
    peak_heating: float
    peak_elevator: float
    iterations: int
    compile_seconds: float
    solve_seconds: float
    seconds: float
    resim_error: float | None
    trajectory: dict
    nearest: "CaseResult | None" = None
    envelope_warnings: tuple[str, ...] = ()


def solve_case(spec: dict, programs=None) -> CaseResult:
    """Solve one glide case on the paper model (top-level so worker processes can run it).

    Args:
        spec: ``label, case, q_max [W/m^2] or None, elevator_limit_deg or None, segments,
            intervals, steps, verify, x64, cache_dir``.
        programs: the `ProgramCache` to share between cases solved in one process, or None (one
            for this case, keeping serialised programs in ``cache_dir`` when given).

    Returns:
        A `CaseResult`.
    """
    import jax

    jax.config.update("jax_enable_x64", bool(spec.get("x64", True)))
    from .._trajectory._compile_cache import ProgramCache, enable_compilation_cache

    if programs is None:  # untiered, as in `_run_cases` below
        programs = ProgramCache(enable_compilation_cache(spec["cache_dir"]) if spec.get("cache_dir") else None, tiered=False)
    from .._fit._paper import paper_model
    from .._trajectory._continuation import solve_by_continuation
    from .._trajectory._problem import glide_problem

    t0 = time.perf_counter()
    prob = glide_problem(paper_model(), spec["case"], q_max_w_m2=spec["q_max"], elevator_limit_deg=spec["elevator_limit_deg"])
    # limited cases are reached from the unlimited optimum (homotopies in the elevator limit and Q_max)
    sol = solve_by_continuation(prob, n_segments=spec["segments"], intervals_per_segment=spec["intervals"],
                                steps_per_interval=spec["steps"], verify=spec["verify"], programs=programs)
    nearest = None
    if sol.nearest_feasible is not None:
        edge = sol.nearest_feasible
        p = edge.transcription.problem
        # the limit the continuation lowered last: Q_max when there is one, else the elevator limit
        limit = (f"Q_max {float(p.q_max):.6g} W/m^2" if spec["q_max"]
                 else f"|elevator| <= {np.degrees(float(p.elevator_limit)):.5g} deg")
        nearest = _case_result(f"{spec['case']}, {limit} (feasibility edge)", edge, time.perf_counter() - t0)
    return _case_result(spec["label"], sol, time.perf_counter() - t0, nearest=nearest)


def _case_result(label: str, sol, seconds: float, *, nearest=None) -> CaseResult:
    from .._envelope import trajectory_excursions
    from .._fit._paper import PAPER_ENVELOPE

    r = sol.resim
    outside = trajectory_excursions(PAPER_ENVELOPE, sol.trajectory, model="paper", where=label)
    return CaseResult(
        envelope_warnings=tuple(e.message() for e in outside),
        label=label, converged=bool(sol.converged), message=sol.message, final_time=float(sol.final_time),
        path_length=float(sol.path_length), range=float(sol.range), peak_heating=float(sol.peak_heating),
        peak_elevator=float(sol.peak_elevator), iterations=int(sol.iterations), compile_seconds=float(sol.compile_seconds),
        solve_seconds=float(sol.solve_seconds), seconds=seconds,
        resim_error=None if r is None else float(max(r.altitude_error, r.speed_error)), trajectory=_trajectory_arrays(sol),
        nearest=nearest,
    )


def _table_row(r: CaseResult, b, verdict: str) -> list:
    """One row of the Table 3 report table for result r of the case with boundary values b.

    A result outside the paper model's envelope is marked in its verdict ("OUTSIDE THE MODEL'S
    ENVELOPE: ...").
    """
    if r.envelope_warnings:
        verdict += "; OUTSIDE THE MODEL'S ENVELOPE (extrapolated): " + "; ".join(
            w.split(": ", 1)[-1].split("; the result")[0] for w in r.envelope_warnings)
    return [r.label, b.h0 / units.KM, b.v0, b.hf / units.KM, b.vf, r.final_time, r.path_length / units.KM,
            r.range / units.KM, r.peak_heating, r.peak_elevator / units.DEG, r.resim_error, r.iterations,
            f"{r.compile_seconds:.0f} + {r.solve_seconds:.1f}", verdict]


def _run_cases(ctx: Context, specs: list[dict], workers: int):
    """Yield (spec, CaseResult or exception) for every spec, in worker processes when workers > 1."""
    if workers > 1 and len(specs) > 1:
        import concurrent.futures as cf
        import multiprocessing as mp

        try:
            with cf.ProcessPoolExecutor(max_workers=min(workers, len(specs)), mp_context=mp.get_context("spawn")) as pool:
                futures = {pool.submit(solve_case, sp): sp for sp in specs}
                for fut in cf.as_completed(futures):
                    sp = futures[fut]
                    try:
                        yield sp, fut.result()
                    except Exception as exc:  # noqa: BLE001 - reported per case
                        yield sp, exc
            return
        except (OSError, cf.process.BrokenProcessPool) as exc:  # pragma: no cover - no processes: run here
            ctx.log(f"glide: worker processes unavailable ({one_line(exc)}); solving in this process")
    from .._trajectory._compile_cache import ProgramCache

    programs = None
    for sp in specs:
        if programs is None:  # one in-memory cache for every case of this process (one compile per structure)
            # untiered: every solve runs the level-1 program, so the report's figures do not depend on
            # whether a background level-1 compile had finished (level 0 rounds differently, and the
            # Q_max homotopy's edge moved from 2.8019e6 to 2.803e6 W/m^2 with it)
            programs = ProgramCache(sp.get("cache_dir"), tiered=False)
        try:
            yield sp, solve_case(sp, programs)
        except Exception as exc:  # noqa: BLE001
            yield sp, exc


def stage_glide(ctx: Context) -> None:
    """Solve every Table 3 case on the paper model (and the heating-constrained case), write Figs. 12-13.

    Args:
        ctx: run context (writes ``glide_trajectories.nc``).
    """
    from .._source_fingerprint import source_fingerprint
    from .._version import __version__
    from .._trajectory._problem import parse_case

    s = ctx.settings
    sec = ctx.report.section("Glide trajectories: Table 3, Figs. 12 and 13")
    sec.text(
        f"Eq. 13 on the paper's Eq. 9 model: m = {c.PAPER_GLIDE_MASS_KG:g} kg, x_cg = 0.7 L, control alpha in [-10, 10] deg, "
        f"elevator from pitch trim at every instant (no elevator limit, as in the paper, unless stated), h <= {c.PAPER_GLIDE_CEILING_M / units.KM:g} km, "
        "v_f <= v <= Mach 10 (local), gamma free at both ends, free final time, objective min -integral(v dt). Direct multiple "
        f"shooting through diffrax ({s.glide_segments} segments x {s.glide_intervals} control intervals x {s.glide_steps} Tsit5 steps) "
        "and a dense interior-point solver; path constraints on the dense grid. Each optimum is re-simulated with the "
        "PCHIP-interpolated alpha and an adaptive Dopri8 solver (rtol 1e-10), like the paper's ode45 check. The paper prints the "
        "boundary values only (its Figs. 12-13 are missing), so the verdicts check the paper's claims: converged, boundary "
        "values met by the re-simulation, heating limit respected. Cases with a heating or elevator limit are solved by "
        "continuation from the unconstrained optimum (the elevator limit and Q_max lowered geometrically in warm-started "
        "stages, a failed stage retried after an extra stage halfway). The dynamics use SmoothUS1976 (US76 with its "
        "lapse-rate corners rounded over ~300 m, density within 0.26 %), on which the Newton steps do not cycle."
        + (f" Each case is also solved with an elevator limit |elevator| <= {s.glide_elevator_limit_deg:g} deg."
           if s.glide_elevator_limit_deg else "")
        + (" Quick mode: one case only, small settings, no re-simulation." if s.quick else "")
    )
    cases = [(name, None, None) for name in s.glide_cases]
    if s.glide_heating_case:
        cases.append((s.glide_heating_case, c.PAPER_GLIDE_QMAX_W_M2, None))
    if s.glide_elevator_limit_deg:
        cases += [(name, q, s.glide_elevator_limit_deg) for name, q, _ in list(cases)]
    import jax

    cache_dir = jax.config.jax_compilation_cache_dir if hasattr(jax.config, "jax_compilation_cache_dir") else None
    specs = []
    for name, q_max, lim in cases:
        label = name + (f", Q_max {q_max:.3g} W/m^2" if q_max else "") + (f", |elevator| <= {lim:g} deg" if lim else "")
        specs.append({"label": label, "case": name, "q_max": q_max, "elevator_limit_deg": lim, "segments": s.glide_segments,
                      "intervals": s.glide_intervals, "steps": s.glide_steps, "verify": s.glide_verify,
                      "x64": bool(jax.config.jax_enable_x64), "cache_dir": cache_dir})
    done: dict = {}
    for sp, res in _run_cases(ctx, specs, s.glide_workers):
        done[sp["label"]] = res
        if isinstance(res, BaseException):
            ctx.log(f"glide {sp['label']}: FAILED: {one_line(res)}")
        else:
            ctx.log(f"glide {sp['label']}: {res.message} ({res.seconds:.1f} s)")
            for line in res.envelope_warnings:
                ctx.log(f"warning: {line}")
    rows, trajectories, sols, failures = [], {}, {}, []
    for sp in specs:
        label, res, b = sp["label"], done[sp["label"]], parse_case(sp["case"])
        q_max = sp["q_max"]
        if isinstance(res, BaseException):
            msg = one_line(res)
            failures.append(f"{label}: {msg}")
            rows.append([label, b.h0 / units.KM, b.v0, b.hf / units.KM, b.vf] + [None] * 8 + [f"FAILED: {msg}"])
            continue
        sol = res
        sols[label] = sol
        trajectories[label] = dict(sol.trajectory, converged=sol.converged)
        err = sol.resim_error
        bnd_ok = err is not None and err < 1e-3
        v = ("converged" if sol.converged else "NOT converged") + "; " + (
            "re-simulation skipped (quick settings)" if err is None else
            f"re-simulation meets the boundary values ({100 * err:.2g}% <= 0.1%)" if bnd_ok else
            f"re-simulation misses the boundary values by {100 * err:.2g}% (> 0.1%" + (": coarse quick settings)" if s.quick else ")"))
        if q_max:
            v += "; peak heating within Q_max" if sol.peak_heating <= q_max * (1 + 1e-6) else "; peak heating ABOVE Q_max"
        rows.append(_table_row(sol, b, v))
        if sol.nearest is not None:  # the tightest limit the continuation reached, where the requested one failed
            e = sol.nearest
            trajectories[e.label] = dict(e.trajectory, converged=e.converged)
            e_err = "-" if e.resim_error is None else f"{100 * e.resim_error:.2g}%"
            rows.append(_table_row(e, b, f"converged at the tightest limit the continuation reached (re-simulation end "
                                         f"error {e_err}): the requested limit lies beyond the feasible set of this transcription"))
    sec.table(["case", "h0 [km]", "v0 [m/s]", "hf [km]", "vf [m/s]", "t_f [s]", "path length [km]", "range [km]",
               "peak heating [W/m^2]", "peak |elevator| [deg]", "re-sim end error [-]", "iterations", "compile + solve [s]", "verdict"],
              rows, caption="Table 3: boundary values (paper) and the project's optima")
    hc = s.glide_heating_case
    q_label = f"{hc}, Q_max {c.PAPER_GLIDE_QMAX_W_M2:.3g} W/m^2" if hc else None
    if hc and hc in sols and q_label in sols:
        free, lim = sols[hc], sols[q_label]
        ok = lim.range < free.range and lim.final_time < free.final_time
        sec.text(
            f"Heating constraint on {hc}: peak heating {free.peak_heating:.3g} -> {lim.peak_heating:.3g} W/m^2, range "
            f"{free.range / units.KM:.1f} -> {lim.range / units.KM:.1f} km, t_f {free.final_time:.1f} -> {lim.final_time:.1f} s. "
            + ("As the paper says, the range and time become smaller." if ok else "Unlike the paper, range or time did not become smaller.")
        )
    if failures:
        sec.text("Cases that failed: " + "; ".join(failures))
    if trajectories:
        nc = ctx.path("glide_trajectories.nc")
        _write_netcdf(nc, trajectories, {"prahv_jax_version": __version__, "prahv_jax_source_fingerprint": source_fingerprint(), "aero_model": "paper", "mass_kg": c.PAPER_GLIDE_MASS_KG,
                                          "segments": s.glide_segments, "intervals_per_segment": s.glide_intervals,
                                          "steps_per_interval": s.glide_steps, "quick": int(s.quick)})
        ctx.add_file(nc, f"glide trajectories (NetCDF), dims case x point, {len(trajectories)} cases")
        free = {k: v for k, v in trajectories.items() if "Q_max" not in k and "elevator" not in k}
        if free:
            png = _plot(ctx.path("figures/fig12_glide_cases.png"), free,
                        title="Fig. 12: optimal glides without heating constraint (paper Eq. 9 model)")
            ctx.add_figure(sec, png, "Fig. 12: h, v, gamma, alpha (spline nodes as circles), trim elevator and Eq. 10 heating "
                           "against time for the Table 3 cases; dotted: re-simulation with PCHIP alpha")
        if hc:
            edge = sols[q_label].nearest if q_label in sols else None
            keep = (hc, q_label) + ((edge.label,) if edge is not None else ())
            pair = {k: v for k, v in trajectories.items() if k in keep}
            if q_label in pair:
                png = _plot(ctx.path("figures/fig13_glide_heating_constrained.png"), pair,
                            title=f"Fig. 13: {hc} with and without Q_max = {c.PAPER_GLIDE_QMAX_W_M2:.3g} W/m^2",
                            q_max=c.PAPER_GLIDE_QMAX_W_M2)
                ctx.add_figure(sec, png, f"Fig. 13: {hc} with the heating limit Q_max = {c.PAPER_GLIDE_QMAX_W_M2:.3g} W/m^2 "
                               "(red dashed) against the unconstrained optimum"
                               + ("; where that limit is not reached, also the converged glide at the tightest limit the "
                                  "continuation reached (feasibility edge)" if edge is not None else ""))
    ctx.results["glide"] = {k: {"converged": v.converged, "t_f": v.final_time, "range_km": v.range / units.KM,
                                "path_km": v.path_length / units.KM, "peak_heating": v.peak_heating} for k, v in sols.items()}
    # constrained cases (heating or elevator limit) that do not converge are results the report
    # lists as not reproduced; an exception or an unconstrained Table 3 case that fails is a failure
    constrained = {sp["label"] for sp in specs if sp["q_max"] or sp["elevator_limit_deg"]}
    for k, v in sols.items():
        if not v.converged and k in constrained:
            ctx.not_reproduced.append(f"glide {k}: {v.message}")
            sec.text(f"**Not reproduced: {k}** -- {v.message}. The row above shows the last iterate, not an optimum.")
    bad = failures + [f"{k}: {v.message}" for k, v in sols.items() if not v.converged and k not in constrained]
    if bad:
        raise RuntimeError("glide cases not solved: " + "; ".join(bad))
