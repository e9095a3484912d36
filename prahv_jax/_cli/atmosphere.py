"""``prahv atmosphere``: US Standard Atmosphere 1976 at one altitude."""

from __future__ import annotations

from ._common import add_json_flag, finite_float


def register(subparsers) -> None:
    """Add the ``atmosphere`` subcommand."""
    p = subparsers.add_parser(
        "atmosphere",
        help="US Standard Atmosphere 1976: T, p, rho, speed of sound, viscosity at an altitude",
        description="US Standard Atmosphere 1976 (0-86 km geometric altitude).",
    )
    p.add_argument("--altitude-km", type=finite_float, required=True, help="geometric altitude [km] (0..86)")
    add_json_flag(p)
    p.set_defaults(func=run, _fast_exit=True)  # no interpreter teardown at exit (prahv_jax.cli)


def run(args) -> dict:
    """Evaluate US76 and return the state in SI units."""
    import equinox as eqx

    from .. import constants as c
    from .. import units
    from .._atmosphere import US1976
    from .._validation import check_range

    check_range("--altitude-km", args.altitude_km, 0.0, c.US76_MAX_GEOMETRIC_ALTITUDE_M / units.KM, unit="km")
    s = eqx.filter_jit(US1976())(args.altitude_km * units.KM)  # one compiled program, not op-by-op dispatch (start-up)
    return {
        "altitude_km": args.altitude_km,
        "temperature_K": float(s.temperature),
        "pressure_Pa": float(s.pressure),
        "density_kg_m3": float(s.density),
        "speed_of_sound_m_s": float(s.speed_of_sound),
        "viscosity_Pa_s": float(s.viscosity),
    }
