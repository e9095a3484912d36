"""``prahv aero``: panel-method coefficients (paper Eq. 1-7) at one flight condition, with plots."""

from __future__ import annotations

from .._geometry._cross_section import cross_section_area as cross_section_area
from .._geometry._cross_section import largest_cross_section as largest_cross_section
from ._common import add_force_flag, add_json_flag, finite_float, friction_options

CP_MODELS = ("dahlem-buck", "dahlem-buck-smooth", "modified-newtonian", "newtonian", "tangent-cone",
             "tangent-cone-exact", "tangent-wedge")
LEE_MODELS = ("zero", "prandtl-meyer")
FRICTION_MODELS = ("paper", "compressible")


def register(subparsers) -> None:
    """Add the ``aero`` subcommand."""
    p = subparsers.add_parser(
        "aero",
        help="panel aerodynamics (Dahlem-Buck, base drag, friction) at one flight condition",
        description="Pressure integration over the PRAHV mesh (or a given mesh file): CL, CD, Cm about the "
        "centre of mass (nose-up positive), CN, CA, base drag and friction, with S_ref and L_ref stated.",
    )
    p.add_argument("--mach", type=finite_float, required=True, help="free-stream Mach number (1.5..30)")
    p.add_argument("--alpha-deg", type=finite_float, required=True, help="angle of attack [deg] (-90..90, open)")
    p.add_argument("--elevator-deg", type=finite_float, default=0.0, help="elevator deflection [deg] (-30..30, the fin travel)")
    p.add_argument("--altitude-km", type=finite_float, required=True, help="geometric altitude [km] (0..86)")
    p.add_argument("--xcg", type=finite_float, default=0.7, help="centre of mass, fraction of body length (default 0.7)")
    p.add_argument("--zcg-m", type=finite_float, default=0.0, help="centre-of-mass height [m] (default 0)")
    p.add_argument("--cp-model", choices=CP_MODELS, default="dahlem-buck",
                   help="windward pressure method for every panel (tangent-wedge: exact oblique shock; "
                   "tangent-cone-exact: Taylor-Maccoll; tangent-cone: the HABP correlation)")
    p.add_argument("--lee-model", choices=LEE_MODELS, default="zero",
                   help="leeward method: zero (paper, Cp = 0) or prandtl-meyer (expansion, vacuum limit)")
    p.add_argument("--methods", default=None,
                   help="per-component methods, e.g. body=tangent-cone-exact,nose=modified-newtonian,"
                   "fins=tangent-wedge,lee=prandtl-meyer (components: body, nose, fins, all; overrides "
                   "--cp-model/--lee-model)")
    p.add_argument("--friction-model", choices=FRICTION_MODELS, default="paper",
                   help="paper: Eq. 5-6 on the body length; compressible: Eckert / Van Driest II per panel")
    p.add_argument("--transition-re", type=finite_float, default=None,
                   help="running-length Reynolds number of transition for --friction-model compressible (default 1e6)")
    p.add_argument("--wall-temperature-k", type=finite_float, default=None,
                   help="fixed wall temperature [K] for --friction-model compressible (default: radiative equilibrium)")
    p.add_argument("--emissivity", type=finite_float, default=None,
                   help="surface emissivity for the radiative-equilibrium wall (0..1, default 0.85)")
    p.add_argument("--no-base-drag", action="store_true", help="leave out the Eq. 4 base drag")
    p.add_argument("--no-friction", action="store_true", help="leave out the Eq. 5-6 skin friction")
    p.add_argument("--mesh", help="closed triangle mesh file (STL/OBJ/PLY/OFF, metres, nose toward -x)")
    p.add_argument("--s-ref-m2", type=finite_float, default=None, help="reference area [m^2] (default largest cross-section)")
    p.add_argument("--l-ref-m", type=finite_float, default=None, help="reference length [m] (default body length)")
    p.add_argument("--resolution", default="default", choices=("coarse", "default", "fine"), help="PRAHV mesh resolution")
    p.add_argument("--plot-cp", help="write the surface coloured by Cp to this .png file")
    p.add_argument("--plot-curves", help="write CL and CD against alpha for several Mach numbers to this .png file")
    add_force_flag(p)
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args) -> dict:
    """Compute the coefficients (and plots) and return them as a dict."""
    import numpy as np

    from .. import constants as c
    from .. import units
    from .._aero._panel_batch import panel_coefficients, panel_grid
    from .._aero._panel_model import PanelAeroModel
    from .._aero._surface_pressure import surface_pressure
    from .._aero._component_methods import describe_model, pressure_model_from_spec
    from .._errors import PrahvInputError
    from ._checks import check_input_file, check_outputs
    from .._validation import check_positive, check_range

    check_range("--mach", args.mach, *c.AERO_MACH_RANGE)
    check_range("--alpha-deg", args.alpha_deg, -90.0, 90.0, unit="deg", inclusive=False)
    # the mesh's movable fins travel +-FIN_TRAVEL_DEG: beyond it there is no geometry to integrate over
    check_range("--elevator-deg", args.elevator_deg, -c.FIN_TRAVEL_DEG, c.FIN_TRAVEL_DEG, unit="deg")
    check_range("--altitude-km", args.altitude_km, 0.0, c.US76_MAX_GEOMETRIC_ALTITUDE_M / units.KM, unit="km")
    check_range("--xcg", args.xcg, 0.0, 1.0, unit="of the body length")
    check_range("--zcg-m", args.zcg_m, -100.0, 100.0, unit="m")
    if args.s_ref_m2 is not None:
        check_positive("--s-ref-m2", args.s_ref_m2, unit="m^2")
        check_range("--s-ref-m2", args.s_ref_m2, 1e-6, 1e4, unit="m^2")  # beyond: coefficients over/underflow
    if args.l_ref_m is not None:
        check_positive("--l-ref-m", args.l_ref_m, unit="m")
        check_range("--l-ref-m", args.l_ref_m, 1e-3, 1e3, unit="m")
    check_outputs({"--plot-cp": args.plot_cp, "--plot-curves": args.plot_curves}, force=args.force,
                  suffixes={"--plot-cp": (".png",), "--plot-curves": (".png",)}, inputs={"--mesh": args.mesh})
    if args.mesh is not None:
        check_input_file("--mesh", args.mesh)

    s_ref, l_ref = args.s_ref_m2, args.l_ref_m
    references = "PRAHV mesh: S_ref = pi R_max^2 of the body, L_ref = body length"
    if args.mesh is not None:
        from .._geometry._io import load_mesh, read_sidecar
        from .._geometry._mesh import FIN_MOVING

        mesh = load_mesh(args.mesh)
        if read_sidecar(args.mesh, len(mesh.faces)) is not None:
            # exported by prahv mesh and unchanged: tags restored, references as for the built mesh
            references = "sidecar of a prahv mesh export: as for the PRAHV mesh"
        else:
            references = "imported mesh: S_ref = largest cross-section normal to x, L_ref = x extent"
            if s_ref is None:
                s_ref = largest_cross_section(mesh)
            if l_ref is None:
                v = np.asarray(mesh.vertices)
                l_ref = float(v[:, 0].max() - v[:, 0].min())
        if args.elevator_deg != 0.0 and not np.any(np.asarray(mesh.tags) == FIN_MOVING):
            raise PrahvInputError(
                f"--elevator-deg {args.elevator_deg:g} needs movable fins: this --mesh has none (an imported mesh "
                "without its prahv sidecar; valid with it: 0)"
            )
    else:
        from .._geometry._assembly import build_mesh

        mesh = build_mesh(resolution=args.resolution)
    if args.s_ref_m2 is not None or args.l_ref_m is not None:
        references += " (overridden by --s-ref-m2 / --l-ref-m)"
    pm = pressure_model_from_spec(args.cp_model, lee_model=args.lee_model, methods=args.methods)
    friction_model = _friction_model(args)
    model = PanelAeroModel(
        mesh, pressure_model=pm, x_cg=args.xcg, z_cg=args.zcg_m, base_drag=not args.no_base_drag,
        friction=not args.no_friction, s_ref=s_ref, l_ref=l_ref, friction_model=friction_model,
    )
    alpha, elev, alt = args.alpha_deg * units.DEG, args.elevator_deg * units.DEG, args.altitude_km * units.KM
    r = panel_coefficients(model, args.mach, alpha, elev, alt)
    out = {k: float(v) for k, v in r.as_dict().items()}
    out.update(
        mach=args.mach, alpha_deg=args.alpha_deg, elevator_deg=args.elevator_deg, altitude_km=args.altitude_km,
        x_cg=args.xcg, z_cg_m=args.zcg_m, cp_model=args.cp_model, methods=describe_model(pm),
        friction_model=args.friction_model, n_triangles=int(len(mesh.faces)),
        mesh=args.mesh if args.mesh is not None else f"PRAHV ({args.resolution})", references=references,
    )
    if args.plot_cp is not None:
        from ..plotting._aero import plot_cp_surface

        tris, cp = surface_pressure(mesh, args.mach, alpha, elev, pressure_model=pm)
        title = (f"Cp ({describe_model(pm)}): Mach {args.mach:g}, alpha {args.alpha_deg:g} deg, "
                 f"elevator {args.elevator_deg:g} deg")
        plot_cp_surface(tris, cp, args.plot_cp, title=title, force=args.force)
        out["plot_cp"] = str(args.plot_cp)
    if args.plot_curves is not None:
        from tqdm import tqdm

        from ..plotting._aero import plot_aero_curves

        machs = [m for m in (2.0, 5.0, 10.0, 15.0, 20.0) if c.AERO_MACH_RANGE[0] <= m <= c.AERO_MACH_RANGE[1]]
        alphas_deg = np.arange(-10.0, 10.0 + 0.5, 1.0)
        cl, cd = [], []
        for m in tqdm(machs, desc="aero curves", unit="Mach", leave=False):
            g = panel_grid(model, [m], alphas_deg * units.DEG, [elev], [alt])
            cl.append(np.asarray(g.CL)[0, :, 0, 0])
            cd.append(np.asarray(g.CD)[0, :, 0, 0])
        title = (f"{describe_model(pm)}, H = {args.altitude_km:g} km, elevator {args.elevator_deg:g} deg, "
                 f"S_ref = {out['S_ref_m2']:.4g} m^2, x_cg = {args.xcg:g} L")
        plot_aero_curves(alphas_deg, machs, np.array(cl), np.array(cd), args.plot_curves, title=title, force=args.force)
        out["plot_curves"] = str(args.plot_curves)
    return out


def _friction_model(args):
    """The `FrictionModel` of --friction-model compressible (None for the paper's Eq. 5-6)."""
    from .._aero._compressible_friction import FrictionModel
    from .._errors import PrahvInputError
    from .. import constants as c

    extra = [f for f, v in (("--transition-re", args.transition_re), ("--wall-temperature-k", args.wall_temperature_k),
                            ("--emissivity", args.emissivity)) if v is not None]
    if args.friction_model == "paper":
        if extra:
            raise PrahvInputError(f"{', '.join(extra)} only appl{'ies' if len(extra) == 1 else 'y'} with --friction-model compressible")
        return None
    kw = friction_options(args)
    return FrictionModel(**kw) if kw else FrictionModel(emissivity=c.DEFAULT_EMISSIVITY)
