"""Stage "glide": the Table 3 cases and the heating-constrained B(50,10-5,3) (Figs. 12 and 13)."""

from __future__ import annotations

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
    ds = xr.Dataset(data, coords={"case": names, "point": np.arange(n)}, attrs=attrs)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf")


def _plot(path, trajectories: dict, sols: dict, *, title: str, q_max: float | None = None):
    """Fig. 12/13 with the trajectory helper's plot (nodes, intervals, re-simulation), else the report's own."""
    from ._figures import plot_glide_cases

    try:
        from ..plotting._glide import plot_glide

        labels = list(trajectories)
        return plot_glide([sols[k] for k in labels], path, labels=labels, force=True, title=title)
    except Exception:  # noqa: BLE001 - fall back to the report's own figure
        return plot_glide_cases(path, trajectories, title=title, q_max=q_max)


def stage_glide(ctx: Context) -> None:
    """Solve every Table 3 case on the paper model (and the heating-constrained case), write Figs. 12-13.

    Args:
        ctx: run context (writes ``glide_trajectories.nc``).
    """
    from .. import __version__
    from .._fit._paper import paper_model
    from .._trajectory._glide import solve_glide
    from .._trajectory._problem import glide_problem, parse_case
    s = ctx.settings
    sec = ctx.report.section("Glide trajectories: Table 3, Figs. 12 and 13")
    sec.text(
        f"Eq. 13 on the paper's Eq. 9 model: m = {c.PAPER_GLIDE_MASS_KG:g} kg, x_cg = 0.7 L, control alpha in [-10, 10] deg, "
        f"elevator from pitch trim at every instant (no elevator limit, as in the paper), h <= {c.PAPER_GLIDE_CEILING_M / units.KM:g} km, "
        "v_f <= v <= Mach 10 (local), gamma free at both ends, free final time, objective min -integral(v dt). Direct multiple "
        f"shooting through diffrax ({s.glide_segments} segments x {s.glide_intervals} control intervals x {s.glide_steps} Tsit5 steps) "
        "and a dense interior-point solver; path constraints on the dense grid. Each optimum is re-simulated with the "
        "PCHIP-interpolated alpha and an adaptive Dopri8 solver (rtol 1e-10), like the paper's ode45 check. The paper prints the "
        "boundary values only (its Figs. 12-13 are missing), so the verdicts check the paper's claims: converged, boundary "
        "values met by the re-simulation, heating limit respected."
        + (f" Each case is also solved with an elevator limit |elevator| <= {s.glide_elevator_limit_deg:g} deg."
           if s.glide_elevator_limit_deg else "")
        + (" Quick mode: one case only, small settings, no re-simulation." if s.quick else "")
    )
    aero = paper_model()
    cases = [(name, None, None) for name in s.glide_cases]
    if s.glide_heating_case:
        cases.append((s.glide_heating_case, c.PAPER_GLIDE_QMAX_W_M2, None))
    if s.glide_elevator_limit_deg:
        cases += [(name, q, s.glide_elevator_limit_deg) for name, q, _ in list(cases)]
    rows, trajectories, sols, failures = [], {}, {}, []
    for name, q_max, lim in cases:
        label = name + (f", Q_max {q_max:.3g} W/m^2" if q_max else "") + (f", |elevator| <= {lim:g} deg" if lim else "")
        b = parse_case(name)
        t0 = time.perf_counter()
        try:
            prob = glide_problem(aero, name, q_max_w_m2=q_max, elevator_limit_deg=lim)
            sol = solve_glide(prob, n_segments=s.glide_segments, intervals_per_segment=s.glide_intervals, steps_per_interval=s.glide_steps,
                              verify=s.glide_verify)
        except Exception as exc:  # noqa: BLE001 - one case failing must not lose the others
            msg = one_line(exc)
            failures.append(f"{label}: {msg}")
            rows.append([label, b.h0 / units.KM, b.v0, b.hf / units.KM, b.vf] + [None] * 8 + [f"FAILED: {msg}"])
            ctx.log(f"glide {label}: FAILED: {msg}")
            continue
        secs = time.perf_counter() - t0
        ctx.log(f"glide {label}: {sol.message} ({secs:.1f} s)")
        sols[label] = sol
        trajectories[label] = _trajectory_arrays(sol)
        r = sol.resim
        bnd_ok = r is not None and r.altitude_error < 1e-3 and r.speed_error < 1e-3
        err = None if r is None else max(r.altitude_error, r.speed_error)
        v = ("converged" if sol.converged else "NOT converged") + "; " + (
            "re-simulation skipped (quick settings)" if err is None else
            f"re-simulation meets the boundary values ({100 * err:.2g}% <= 0.1%)" if bnd_ok else
            f"re-simulation misses the boundary values by {100 * err:.2g}% (> 0.1%" + (": coarse quick settings)" if s.quick else ")"))
        if q_max:
            v += "; peak heating within Q_max" if sol.peak_heating <= q_max * (1 + 1e-6) else "; peak heating ABOVE Q_max"
        rows.append([label, b.h0 / units.KM, b.v0, b.hf / units.KM, b.vf, sol.final_time, sol.path_length / units.KM,
                     sol.range / units.KM, sol.peak_heating, sol.peak_elevator / units.DEG,
                     None if r is None else max(r.altitude_error, r.speed_error), sol.iterations,
                     f"{sol.compile_seconds:.0f} + {sol.solve_seconds:.1f}", v])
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
        _write_netcdf(nc, trajectories, {"prahv_jax_version": __version__, "aero_model": "paper", "mass_kg": c.PAPER_GLIDE_MASS_KG,
                                          "segments": s.glide_segments, "intervals_per_segment": s.glide_intervals,
                                          "steps_per_interval": s.glide_steps, "quick": int(s.quick)})
        ctx.add_file(nc, f"glide trajectories (NetCDF), dims case x point, {len(trajectories)} cases")
        free = {k: v for k, v in trajectories.items() if "Q_max" not in k and "elevator" not in k}
        if free:
            png = _plot(ctx.path("figures/fig12_glide_cases.png"), free, sols,
                        title="Fig. 12: optimal glides without heating constraint (paper Eq. 9 model)")
            ctx.add_figure(sec, png, "Fig. 12: h, v, gamma, alpha (spline nodes as circles), trim elevator and Eq. 10 heating "
                           "against time for the Table 3 cases; dotted: re-simulation with PCHIP alpha")
        if hc:
            pair = {k: v for k, v in trajectories.items() if k in (hc, q_label)}
            if q_label in pair:
                png = _plot(ctx.path("figures/fig13_glide_heating_constrained.png"), pair, sols,
                            title=f"Fig. 13: {hc} with and without Q_max = {c.PAPER_GLIDE_QMAX_W_M2:.3g} W/m^2",
                            q_max=c.PAPER_GLIDE_QMAX_W_M2)
                ctx.add_figure(sec, png, f"Fig. 13: {hc} with the heating limit Q_max = {c.PAPER_GLIDE_QMAX_W_M2:.3g} W/m^2 "
                               "(red dashed) against the unconstrained optimum")
    ctx.results["glide"] = {k: {"converged": v.converged, "t_f": v.final_time, "range_km": v.range / units.KM,
                                "path_km": v.path_length / units.KM, "peak_heating": v.peak_heating} for k, v in sols.items()}
    if failures or any(not v.converged for v in sols.values()):
        bad = failures + [f"{k}: {v.message}" for k, v in sols.items() if not v.converged]
        raise RuntimeError("glide cases not solved: " + "; ".join(bad))
