"""Benchmark: building the PRAHV mesh and differentiating its volume and wetted area.

Prints one JSON line per (resolution, kernel, phase): `compile` (first call: tracing and XLA)
and `steady` (median of repeats), timed with block_until_ready. Kernels: `build` (params,
elevator -> vertices) and `grad` (jacfwd of [volume, wetted area] w.r.t. n, R1, fin span and
the elevator).

Usage:
    python benchmarks/mesh.py [--resolutions coarse,default,fine] [--repeats 5] [--float32]
"""

from __future__ import annotations

import argparse
import json
import time


def main(argv=None) -> None:
    """Run the benchmark and print JSON lines."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolutions", default="coarse,default,fine", help="comma-separated presets")
    parser.add_argument("--repeats", type=int, default=5, help="steady-state repeats (default 5)")
    parser.add_argument("--float32", action="store_true", help="float32 instead of float64")
    args = parser.parse_args(argv)

    import jax

    jax.config.update("jax_enable_x64", not args.float32)
    import jax.numpy as jnp
    import numpy as np

    from prahv_jax import GeometryParams, build_mesh, mesh_properties

    for res in args.resolutions.split(","):

        def build(x, res=res):
            return build_mesh(GeometryParams(n=x[0], R1=x[1], fin_span=x[2]), x[3], resolution=res).vertices

        def quantities(x, res=res):
            q = mesh_properties(build_mesh(GeometryParams(n=x[0], R1=x[1], fin_span=x[2]), x[3], resolution=res))
            return jnp.stack([q.volume, q.wetted_area])

        x = jnp.array([0.75, 0.243, 0.55, 0.1])
        n_tri = len(build_mesh(resolution=res).faces)
        for kernel, fn in (("build", jax.jit(build)), ("grad", jax.jit(jax.jacfwd(quantities)))):
            t0 = time.perf_counter()
            jax.block_until_ready(fn(x))
            compile_s = time.perf_counter() - t0
            times = []
            for i in range(args.repeats):
                xi = x.at[0].add(1e-3 * (i + 1))
                t0 = time.perf_counter()
                jax.block_until_ready(fn(xi))
                times.append(time.perf_counter() - t0)
            base = {
                "benchmark": "mesh",
                "resolution": res,
                "n_triangles": n_tri,
                "kernel": kernel,
                "dtype": "float32" if args.float32 else "float64",
                "backend": jax.default_backend(),
            }
            print(json.dumps({**base, "phase": "compile", "seconds": compile_s}))
            print(json.dumps({**base, "phase": "steady", "seconds": float(np.median(times))}))


if __name__ == "__main__":
    main()
