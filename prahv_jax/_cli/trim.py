"""``prahv trim``: the pitch-trim elevator (Cm = 0) at one flight condition."""

from __future__ import annotations

from .._model_resolver import MODEL_NAMES
from ._common import add_json_flag, finite_float

def add_condition_flags(p, *, defaults: bool) -> None:
    """Add --model, --mach, --altitude-km, --alpha-deg and --elevator-limit-deg."""
    p.add_argument("--model", choices=MODEL_NAMES, default="paper", help="aero model (default: paper, Eq. 9)")
    kw = (lambda v: {"default": v}) if defaults else (lambda v: {"required": True})
    p.add_argument("--mach", type=finite_float, help="Mach number [-]" + (" (default 10)" if defaults else ""), **kw(10.0))
    p.add_argument("--altitude-km", type=finite_float, help="geometric altitude [km]" + (" (default 30)" if defaults else ""), **kw(30.0))
    p.add_argument("--alpha-deg", type=finite_float, help="angle of attack [deg]" + (" (default 1)" if defaults else ""), **kw(1.0))
    p.add_argument(
        "--elevator-limit-deg",
        type=finite_float,
        default=None,
        help="largest |elevator| accepted [deg] (default: the model's envelope, 20 for the paper model)",
    )


def check_condition(args, aero):
    """Validate the condition flags against the model envelope; returns (mach, alpha [rad], h [m], limit [rad] or None)."""
    from .. import units
    from .._validation import check_range, format_number

    env = aero.envelope
    check_range("--mach", args.mach, *env.mach)
    check_range("--altitude-km", args.altitude_km, env.altitude[0] / units.KM, env.altitude[1] / units.KM, unit="km")
    check_range("--alpha-deg", args.alpha_deg, env.alpha[0] / units.DEG, env.alpha[1] / units.DEG, unit="deg")
    limit = None
    if args.elevator_limit_deg is not None:
        check_range("--elevator-limit-deg", args.elevator_limit_deg, 0.0, 60.0, unit="deg", inclusive=True)
        if args.elevator_limit_deg <= 0:
            from .._errors import PrahvInputError

            raise PrahvInputError(f"--elevator-limit-deg must be > 0 deg, got {format_number(args.elevator_limit_deg)}")
        limit = args.elevator_limit_deg * units.DEG
    return args.mach, args.alpha_deg * units.DEG, args.altitude_km * units.KM, limit


def register(subparsers) -> None:
    """Add the ``trim`` subcommand."""
    p = subparsers.add_parser(
        "trim",
        help="pitch-trim elevator (Cm = 0) at a Mach, altitude and angle of attack",
        description="Elevator deflection [deg] that zeroes the pitching moment (paper Fig. 10a). Exit 1 when the trim "
        "lies outside the elevator range.",
    )
    add_condition_flags(p, defaults=False)
    add_json_flag(p)
    p.set_defaults(func=run, _fast_exit=True)  # no interpreter teardown at exit (prahv_jax.cli)


def run(args) -> dict:
    """Trim; returns elevator_deg, cm_residual and the static stability dCm/dCL at trim."""
    import equinox as eqx
    import jax.numpy as jnp

    from .. import units
    from .._model_resolver import aero_model_by_name
    from .._trim import pitch_trim

    aero = aero_model_by_name(args.model)
    mach, alpha, h, limit = check_condition(args, aero)
    d = pitch_trim(aero, mach, alpha, h, elevator_limit=limit)
    cm, dcm_dcl = (float(x) for x in eqx.filter_jit(_at_trim)(aero, *(jnp.asarray(x, float) for x in (mach, alpha, d, h))))
    result = {
        "model": args.model,
        "mach": mach,
        "altitude_km": args.altitude_km,
        "alpha_deg": args.alpha_deg,
        "elevator_deg": float(d) / units.DEG,
        "elevator_rad": float(d),
        "cm_residual": cm,
        "dcm_dcl": dcm_dcl,
    }
    return flag_trim(result, aero, args.model, float(d))


def _at_trim(aero, mach, alpha, elevator, altitude):
    """(Cm [-], dCm/dCL [-]) at the trim elevator [rad] (Mach [-], alpha [rad], altitude [m]).

    The library's `pitching_moment` and `static_stability`, compiled as one program (start-up).
    """
    from .._stability import static_stability
    from .._trim import pitching_moment

    return pitching_moment(aero, mach, alpha, elevator, altitude), static_stability(aero, mach, alpha, altitude, elevator=elevator)


def flag_trim(result: dict, aero, model: str, elevator: float) -> dict:
    """Attach a warning when a trim elevator [rad] lies outside the model's envelope (e.g. a
    ``--elevator-limit-deg`` wider than the fitted range let the trim extrapolate)."""
    from .. import units
    from .._envelope import envelope_excursions
    from ._checks import attach_warnings

    return attach_warnings(result, envelope_excursions(aero.envelope, model=model, where="trim elevator",
                                                       elevator_deg=elevator / units.DEG))
