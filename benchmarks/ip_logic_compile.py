"""Trace, lowering and XLA compile of the interior-point logic alone, on a quadratic model of the glide NLP.

``python benchmarks/ip_logic_compile.py [--case "B(30,10-5,5)"] [--repeat 10] [--level 0|1]``

The model has the sizes of the Table 3 transcription (n = 75, m_eq = 34, m_ineq = 1304): the
glide's values and derivatives at the initial guess, extended linearly (constraints) and
quadratically (objective). Its arrays are *inputs* of the compiled program, as the problem's
derivatives are in the real solver: captured as constants (as in a closure) XLA constant-folds
the solver's reductions over them at compile time, which the real program never does.

Prints one JSON line: trace / lower / compile seconds (CPU and wall; compile at the project's
XLA options, `compile_lowered`), the compiled program's kernel count (fusions, reduce-windows and
unfused reductions of the optimised HLO: XLA's CPU back end generates code per kernel), its while
loops, the fastest of ``--repeat`` solves, and the solve's iterations and objective.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))


def main(argv=None):
    """Run the measurement and print one JSON line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="B(30,10-5,5)")
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--level", type=int, default=1, choices=(0, 1),
                    help="XLA optimisation level: 1 the solver's options (default), 0 the first tier's (XLA_FIRST_TIER_OPTIONS)")
    args = ap.parse_args(argv)

    import equinox as eqx
    import jax
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)
    from prahv_jax import paper_model
    from prahv_jax._trajectory._compile_cache import XLA_COMPILER_OPTIONS, XLA_FIRST_TIER_OPTIONS, compile_lowered
    from prahv_jax._trajectory._problem import glide_problem
    from prahv_jax._trajectory._solver import NLPDerivatives, SolverOptions, interior_point
    from prahv_jax._trajectory._transcription import Transcription

    tr = Transcription(glide_problem(paper_model(), args.case), n_segments=10, intervals_per_segment=4, steps_per_interval=4)
    z0 = tr.initial_guess()
    dyn, static = eqx.partition(tr.with_array_boundary(), eqx.is_array)
    ders = jax.jit(lambda d, z, lam, mu: eqx.combine(d, static).derivatives(z, lam, mu))
    model = NLPDerivatives(*ders(dyn, z0, jnp.zeros(tr.n_eq), jnp.full(tr.n_ineq, 0.1)))

    def solve(m, z_ref):
        def values(z):
            dz = z - z_ref
            return m.f + m.grad_f @ dz + 0.5 * dz @ m.hessian @ dz, m.c + m.jac_c @ dz, m.g + m.jac_g @ dz

        def derivatives(z, lam, mu):
            f, c, g = values(z)
            return NLPDerivatives(f, m.grad_f + m.hessian @ (z - z_ref), c, m.jac_c, g, m.jac_g, m.hessian)

        return interior_point(values, derivatives, z_ref, options=SolverOptions())

    c0, w0 = time.process_time(), time.perf_counter()
    traced = jax.jit(solve).trace(model, z0)
    c1, w1 = time.process_time(), time.perf_counter()
    lowered = traced.lower()
    c2, w2 = time.process_time(), time.perf_counter()
    compiled = compile_lowered(lowered, options=XLA_FIRST_TIER_OPTIONS if args.level == 0 else XLA_COMPILER_OPTIONS)
    c3, w3 = time.process_time(), time.perf_counter()
    res = jax.block_until_ready(compiled(model, z0))
    times = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        jax.block_until_ready(compiled(model, z0))
        times.append(time.perf_counter() - t)
    hlo = compiled.as_text()
    kernels = _kernels(hlo)
    print(json.dumps({
        "benchmark": "ip_logic_compile", "case": args.case, "xla_level": args.level, "n": int(z0.shape[0]), "n_eq": tr.n_eq, "n_ineq": tr.n_ineq,
        "trace_cpu_s": c1 - c0, "lower_cpu_s": c2 - c1, "compile_cpu_s": c3 - c2, "compile_wall_s": w3 - w2,
        "stablehlo_lines": lowered.as_text().count("\n"), "kernels": kernels, "while_loops": len(re.findall(r" while\(", hlo)),
        "solve_min_s": min(times) if times else None, "iterations": int(res.iterations), "objective": float(res.objective),
        "converged": bool(res.converged),
    }))


def _kernels(hlo: str) -> int:
    """Fusions, reduce-windows and unfused reductions outside the fused computations of an optimised HLO module."""
    n = 0
    for comp in re.split(r"\n(?=\S)", hlo):
        head = comp.split("\n")[0]
        if "fused" in head.split(" ")[0] or (head.startswith("%region") and comp.count("\n") < 6):
            continue  # a fusion's body, or a reduction's combiner
        n += len(re.findall(r"\n\s*(?:ROOT )?%\S+ = (?:\([^)]*\)|\S+) (?:fusion|reduce-window|reduce)\(", comp))
    return n


if __name__ == "__main__":
    main()
