"""``prahv heating``: nose stagnation heating (paper Eq. 10 and Sutton-Graves) at one condition."""

from __future__ import annotations

from ._common import add_force_flag, add_json_flag, finite_float, friction_options


def register(subparsers) -> None:
    """Add the ``heating`` subcommand."""
    p = subparsers.add_parser(
        "heating",
        help="nose heating rate (Eq. 10 and Sutton-Graves) at an altitude and Mach",
        description="Nose stagnation heating rate [W/m^2]: the paper's Eq. 10 (1.52e-3 sqrt(rho) V^3, SPEC section 4) "
        "and Sutton-Graves with the nose radius.",
    )
    p.add_argument("--altitude-km", type=finite_float, default=None, help="geometric altitude [km] (0..86); required without --trajectory")
    p.add_argument("--mach", type=finite_float, default=None, help="Mach number (0..30); required without --trajectory")
    p.add_argument("--nose-radius-m", type=finite_float, default=None, help="nose radius [m] for Sutton-Graves (1e-4..10, default 0.0136)")
    p.add_argument("--plot", help="write the heating map over altitude x Mach (log10 contours) to this PNG; with "
                   "--surface: the 3-D map of panel heat flux and wall temperature")
    p.add_argument("--surface", action="store_true",
                   help="heat flux and wall temperature on every panel (Fay-Riddell stagnation, reference-enthalpy "
                   "distribution, radiative equilibrium), at one condition or the peak along --trajectory")
    p.add_argument("--trajectory", help="with --surface: a glide NetCDF (prahv glide --out) to follow; peak panel heating")
    p.add_argument("--alpha-deg", type=finite_float, default=0.0, help="with --surface: angle of attack [deg] (-30..30)")
    p.add_argument("--elevator-deg", type=finite_float, default=0.0, help="with --surface: elevator [deg] (-45..45)")
    p.add_argument("--methods", default="all=modified-newtonian,lee=prandtl-meyer",
                   help="with --surface: pressure methods (prahv aero --methods syntax)")
    p.add_argument("--wall-temperature-k", type=finite_float, default=None,
                   help="with --surface: fixed wall temperature [K] (default radiative equilibrium)")
    p.add_argument("--emissivity", type=finite_float, default=None, help="with --surface: emissivity (0.01..1, default 0.85)")
    p.add_argument("--transition-re", type=finite_float, default=None,
                   help="with --surface: transition Reynolds number on the running length (default 1e6)")
    p.add_argument("--resolution", default="coarse", choices=("coarse", "default", "fine"),
                   help="with --surface: PRAHV mesh resolution (default coarse)")
    add_force_flag(p)
    add_json_flag(p)
    p.set_defaults(func=run, _fast_exit=True)  # no interpreter teardown at exit (prahv_jax.cli)


def run(args) -> dict:
    """Compute the heating; returns heating_w_m2 and sutton_graves_w_m2 (and the inputs in SI)."""
    import jax

    from .. import constants as c
    from .. import units
    from .._errors import PrahvInputError
    from .._validation import check_positive, check_range
    from ._checks import check_input_file, check_outputs, refuse_ignored

    check_outputs({"--plot": args.plot}, force=args.force, suffixes={"--plot": (".png",)},
                  inputs={"--trajectory": args.trajectory})
    if args.trajectory is not None:
        check_input_file("--trajectory", args.trajectory)
    if args.surface:
        return _run_surface(args)
    refuse_ignored(args, ("--alpha-deg", "--elevator-deg", "--methods", "--wall-temperature-k", "--emissivity",
                          "--transition-re", "--resolution"),
                   because="without --surface (the stagnation-point laws need only altitude, Mach and nose radius)")
    for flag, v in (("--trajectory", args.trajectory),):
        if v is not None:
            raise PrahvInputError(f"{flag} needs --surface")
    if args.altitude_km is None or args.mach is None:
        raise PrahvInputError("--altitude-km and --mach are required (or --surface --trajectory FILE.nc)")
    check_range("--altitude-km", args.altitude_km, 0.0, c.US76_MAX_GEOMETRIC_ALTITUDE_M / units.KM, unit="km")
    check_range("--mach", args.mach, 0.0, 30.0)
    rn = c.PAPER_RN_M if args.nose_radius_m is None else args.nose_radius_m
    check_positive("--nose-radius-m", rn, unit="m")
    check_range("--nose-radius-m", rn, 1e-4, 10.0, unit="m")  # a subnormal radius overflowed to NaN W/m^2
    check_outputs({"--plot": args.plot}, force=args.force, suffixes={"--plot": (".png",)})
    h = args.altitude_km * units.KM
    density, v, q, q_sg = (float(x) for x in jax.jit(_stagnation_heating)(h, args.mach, rn))
    out = {
        "altitude_m": h,
        "mach": args.mach,
        "speed_m_s": v,
        "density_kg_m3": density,
        "heating_w_m2": q,
        "sutton_graves_w_m2": q_sg,
        "nose_radius_m": rn,
        "ratio_eq10_to_sutton_graves": q / q_sg if q_sg > 0 else None,
    }
    if args.plot is not None:
        from ..plotting._heating import plot_heating_map

        out["plot"] = str(plot_heating_map(args.plot, point=(args.mach, args.altitude_km), force=args.force))
    return out


def _stagnation_heating(h, mach, nose_radius):
    """US76 density [kg/m^3], speed [m/s], Eq. 10 and Sutton-Graves heating [W/m^2] at altitude h [m] and Mach.

    The same equations as `paper_heating_rate` and `sutton_graves_heating_rate` (after the
    command's own input checks), compiled as one program instead of dispatched op by op.
    """
    from .._atmosphere import US1976
    from .._heating import heating_rate_from_density, sutton_graves_from_density

    state = US1976()(h)
    v = mach * state.speed_of_sound
    return state.density, v, heating_rate_from_density(state.density, v), sutton_graves_from_density(state.density, v, nose_radius)


def _run_surface(args) -> dict:
    """``--surface``: per-panel heating at one condition, or its peak along a glide trajectory."""
    import numpy as np

    from .. import constants as c
    from .. import units
    from .._aero._component_methods import describe_model, pressure_model_from_spec
    from .._aero._compressible_friction import FrictionModel
    from .._errors import PrahvInputError
    from .._geometry._assembly import build_mesh
    from .._surface_heating import surface_heating, trajectory_surface_heating
    from .._validation import check_range

    rn = c.PAPER_RN_M if args.nose_radius_m is None else args.nose_radius_m
    check_range("--nose-radius-m", rn, 1e-4, 10.0, unit="m")
    check_range("--alpha-deg", args.alpha_deg, -30.0, 30.0, unit="deg")
    check_range("--elevator-deg", args.elevator_deg, -c.AERO_ELEVATOR_MAX_DEG, c.AERO_ELEVATOR_MAX_DEG, unit="deg")
    friction = FrictionModel(**friction_options(args))
    pm = pressure_model_from_spec("modified-newtonian", methods=args.methods)
    mesh = build_mesh(resolution=args.resolution)
    out = {"methods": describe_model(pm), "nose_radius_m": rn, "n_triangles": int(len(mesh.faces)),
           "wall": "fixed" if friction.wall_temperature is not None else f"radiative equilibrium, emissivity {friction.emissivity:g}"}
    history = None
    if args.trajectory is not None:
        import xarray as xr

        from .._data_integrity import verify_variables_hash

        try:
            with xr.open_dataset(args.trajectory, engine="h5netcdf") as ds:
                ds.load()
                data = {k: np.asarray(ds[k].values, float) for k in ("time", "altitude", "speed", "alpha", "elevator")}
        except (OSError, KeyError, ValueError) as exc:
            raise PrahvInputError(f"--trajectory {args.trajectory}: not a prahv glide NetCDF, or damaged "
                                  f"({' '.join(str(exc).split())[:160]})") from None
        verify_variables_hash(ds, where=f"--trajectory {args.trajectory}")
        r = trajectory_surface_heating(mesh, data["time"], data["altitude"], data["speed"], data["alpha"], data["elevator"],
                                       pressure_model=pm, friction=friction, nose_radius=rn)
        k = int(np.argmax(r["peak_panel_heat_flux"]))
        out.update(trajectory=str(args.trajectory), samples=int(len(r["time"])),
                   peak_panel_heat_flux_w_m2=float(r["peak_panel_heat_flux"][k]), peak_time_s=float(r["time"][k]),
                   peak_mach=float(r["mach"][k]), peak_altitude_m=float(r["altitude"][k]),
                   peak_wall_temperature_k=float(np.max(r["peak_wall_temperature"])),
                   peak_stagnation_heat_flux_w_m2=float(np.max(r["stagnation_heat_flux"])))
        tris, q, tw = r["triangles"], r["panel_peak_heat_flux"], r["panel_peak_wall_temperature"]
        history = r
        title = f"peak panel heating along {args.trajectory} ({out['methods']})"
    else:
        if args.altitude_km is None or args.mach is None:
            raise PrahvInputError("--surface needs --altitude-km and --mach (or --trajectory FILE.nc)")
        check_range("--altitude-km", args.altitude_km, 0.0, c.US76_MAX_GEOMETRIC_ALTITUDE_M / units.KM, unit="km")
        check_range("--mach", args.mach, *c.AERO_MACH_RANGE)
        tris, ph = surface_heating(mesh, args.mach, args.alpha_deg * units.DEG, args.elevator_deg * units.DEG,
                                   args.altitude_km * units.KM, pressure_model=pm, friction=friction, nose_radius=rn)
        q, tw = np.asarray(ph.heat_flux), np.asarray(ph.wall_temperature)
        wet = q > 0
        out.update(mach=args.mach, altitude_km=args.altitude_km, alpha_deg=args.alpha_deg, elevator_deg=args.elevator_deg,
                   stagnation_heat_flux_w_m2=float(ph.stagnation_heat_flux), sutton_graves_w_m2=float(ph.sutton_graves),
                   peak_panel_heat_flux_w_m2=float(q.max()), peak_wall_temperature_k=float(np.nanmax(tw[wet])),
                   turbulent_fraction=float(np.mean(np.asarray(ph.turbulent)[wet])))
        title = (f"Mach {args.mach:g}, {args.altitude_km:g} km, alpha {args.alpha_deg:g} deg ({out['methods']})")
    if args.plot is not None:
        from ..plotting._surface_heating import plot_surface_heating

        out["plot"] = str(plot_surface_heating(tris, q, tw, args.plot, title=title, history=history, force=args.force))
    return out
