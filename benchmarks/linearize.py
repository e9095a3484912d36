"""Benchmark: batched autodiff linearisation of Eq. 11 (A and B) over an envelope.

Prints one JSON line per measurement: compile (first call, includes tracing and XLA
compilation) and steady state (median of repeats), each with block_until_ready, for the
trim + linearisation kernel and for the linearisation alone.

Usage:
    python benchmarks/linearize.py [--n 10000] [--repeats 5] [--float32]
"""

from __future__ import annotations

import argparse
import json
import platform
import time


def main(argv=None) -> None:
    """Run the benchmark and print JSON lines."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="operating points (default 10000)")
    parser.add_argument("--repeats", type=int, default=5, help="steady-state repeats (default 5)")
    parser.add_argument("--float32", action="store_true", help="float32 instead of float64")
    args = parser.parse_args(argv)

    import jax

    jax.config.update("jax_enable_x64", not args.float32)
    import equinox as eqx
    import jax.numpy as jnp
    import numpy as np

    from prahv_jax import Vehicle, paper_model, units
    from prahv_jax._linearize import _jacobians_si, operating_point

    veh = Vehicle(aero=paper_model(), mass=2900.0, inertia=1e7)
    rng = np.random.default_rng(0)
    n = args.n
    dtype = jnp.float32 if args.float32 else jnp.float64
    h = jnp.asarray(rng.uniform(20e3, 60e3, n), dtype)
    mach = jnp.asarray(rng.uniform(4.0, 16.0, n), dtype)
    alpha = jnp.asarray(rng.uniform(-4.0, 4.0, n) * units.DEG, dtype)

    @eqx.filter_jit
    def lin_only(vehicle, x0, u0):
        return jax.vmap(lambda x, u: _jacobians_si(vehicle, x, u)[:2])(x0, u0)

    @eqx.filter_jit
    def trim_and_lin(vehicle, h, mach, alpha):
        x0, u0 = operating_point(vehicle, h, mach, alpha)
        return jax.vmap(lambda x, u: _jacobians_si(vehicle, x, u)[:2])(x0, u0)

    x0, u0 = jax.block_until_ready(jax.jit(lambda h, m, a: operating_point(veh, h, m, a))(h, mach, alpha))
    base = {
        "benchmark": "linearize",
        "n_points": n,
        "dtype": "float32" if args.float32 else "float64",
        "device": str(jax.devices()[0].device_kind),
        "backend": jax.default_backend(),
        "host": platform.node(),
    }
    for name, fn, fargs in (
        ("linearize", lin_only, (veh, x0, u0)),
        ("trim_and_linearize", trim_and_lin, (veh, h, mach, alpha)),
    ):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*fargs))
        t_first = time.perf_counter() - t0
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            jax.block_until_ready(fn(*fargs))
            times.append(time.perf_counter() - t0)
        t_steady = float(np.median(times))
        print(json.dumps({**base, "kernel": name, "phase": "compile", "seconds": t_first}))
        print(json.dumps({**base, "kernel": name, "phase": "steady", "seconds": t_steady, "repeats": args.repeats,
                          "jacobians_per_second": n / t_steady}))


if __name__ == "__main__":
    main()
