"""Lower bound of a fresh-cache first solve: the exact derivatives alone, side by side with CasADi + IPOPT.

``python benchmarks/first_solve_floor.py [--case "B(30,10-5,5)"] [--intervals 20] [--evaluations 41] [--level 0|1]
[--pass derivatives|jacobian]``

Issue 16's goal (a) asks that the first solve of B(30,10-5,5) on a fresh cache, tracing and XLA
compilation included, be no slower than CasADi + IPOPT's set-up plus solve. This script measures
what *any* exact-Hessian Newton-type solver of prahv_jax's multiple-shooting transcription must
at least pay on a fresh cache, whatever its interior-point logic: Python tracing, lowering and XLA
compilation of the transcription's derivative pass alone (`Transcription.derivatives`: objective,
constraints, their Jacobians and the Lagrangian's exact Hessian, the same pass the solver runs
once per iteration), and ``--evaluations`` evaluations of it (default 41, the iterations the
solver takes on B(30,10-5,5); 35 before the path constraints held at t = 0 too). No interior-point logic, line search, values pass or dense
trajectory is compiled. CasADi + IPOPT (``glide_vs_collocation.solve_collocation``, LGR
collocation on ``--intervals`` intervals) runs first in the same process.

``--pass jacobian`` measures instead what a quasi-Newton solver (no exact Hessian) would need at
least: the values and their forward-mode Jacobian (`jax.jacfwd` of `Transcription.evaluate`).
Its evaluations are dearer than the structured pass's (every variable's tangent through every
segment), so for that case compare ``floor_trace_plus_lower_s + floor_compile_s`` with CasADi;
a quasi-Newton solver also takes more iterations than 37.

The pass is compiled at XLA optimisation level ``--level`` (default 0: the first tier of the
solver's tiered compile, `XLA_FIRST_TIER_OPTIONS`; 1: the solver's level-1 options), with the
transcription's arrays and the point ``(z, lambda, mu)`` as program inputs (as in the solver:
captured as constants, XLA would constant-fold over them).

Prints one JSON line per method and one comparison line with ``floor_s`` (trace + lower + compile
+ evaluations, wall), ``casadi_setup_plus_solve_s`` and their ratio ``ratio_floor_over_casadi``:
above 1, the goal cannot be met by changes to the interior-point logic alone.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))


def derivative_floor(case: str, *, evaluations: int = 41, level: int = 0, which: str = "derivatives") -> dict:
    """Trace, lower, compile and evaluate the transcription's derivative pass; returns seconds (wall and CPU)."""
    import equinox as eqx
    import jax
    import jax.numpy as jnp
    import numpy as np

    jax.config.update("jax_enable_x64", True)
    from prahv_jax import paper_model
    from prahv_jax._trajectory._compile_cache import XLA_COMPILER_OPTIONS, XLA_FIRST_TIER_OPTIONS, compile_lowered
    from prahv_jax._trajectory._problem import glide_problem
    from prahv_jax._trajectory._transcription import Transcription

    # the sizes of glide_vs_collocation.solve_jax (10 segments, 41 nodes, 4 steps per interval)
    tr = Transcription(glide_problem(paper_model(), case), n_segments=10, intervals_per_segment=4, steps_per_interval=4)
    z0 = tr.initial_guess()
    lam = jnp.asarray(np.linspace(-1.0, 1.0, tr.n_eq))
    mu = jnp.asarray(np.linspace(0.01, 0.2, tr.n_ineq))
    dyn, static = eqx.partition(tr.with_array_boundary(), eqx.is_array)

    def derivatives(d, z, l, m):
        tr_ = eqx.combine(d, static)
        if which == "derivatives":
            return tuple(tr_.derivatives(z, l, m))

        def flat(z_):  # (f, c, g) as one vector
            return jnp.concatenate([jnp.atleast_1d(v) for v in tr_.evaluate(z_)])

        return flat(z), jax.jacfwd(flat)(z)

    marks = [(time.perf_counter(), time.process_time())]
    traced = jax.jit(derivatives).trace(dyn, z0, lam, mu)
    marks.append((time.perf_counter(), time.process_time()))
    lowered = traced.lower()
    marks.append((time.perf_counter(), time.process_time()))
    compiled = compile_lowered(lowered, options=XLA_FIRST_TIER_OPTIONS if level == 0 else XLA_COMPILER_OPTIONS)
    marks.append((time.perf_counter(), time.process_time()))
    for k in range(evaluations):  # a different point each time, as the iterates move
        jax.block_until_ready(compiled(dyn, z0 * (1.0 + 1e-6 * k), lam, mu))
    marks.append((time.perf_counter(), time.process_time()))
    names = ("trace", "lower", "compile", "evaluations")
    out = {"method": "prahv_jax_derivative_pass", "pass": which, "case": case, "xla_level": level, "evaluations": evaluations,
           "n": int(z0.shape[0]), "m_eq": tr.n_eq, "m_ineq": tr.n_ineq}
    for name, (a, b) in zip(names, zip(marks[:-1], marks[1:])):
        out[f"{name}_s"] = b[0] - a[0]
        out[f"{name}_cpu_s"] = b[1] - a[1]
    out["floor_s"] = marks[-1][0] - marks[0][0]
    out["floor_cpu_s"] = marks[-1][1] - marks[0][1]
    return out


def main(argv=None):
    """Run CasADi + IPOPT, then the derivative floor, and print three JSON lines."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="B(30,10-5,5)")
    ap.add_argument("--intervals", type=int, default=20)
    ap.add_argument("--evaluations", type=int, default=41, help="derivative evaluations (the solver's iterations on the case)")
    ap.add_argument("--level", type=int, default=0, choices=(0, 1), help="XLA optimisation level of the compiled pass")
    ap.add_argument("--pass", dest="which", default="derivatives", choices=("derivatives", "jacobian"),
                    help="the exact derivative pass, or values + forward-mode Jacobian only (what a quasi-Newton solver needs)")
    args = ap.parse_args(argv)
    from glide_vs_collocation import solve_collocation

    col = solve_collocation(args.case, intervals=args.intervals)
    print(json.dumps(col), flush=True)
    load = os.getloadavg()[0]
    jx = derivative_floor(args.case, evaluations=args.evaluations, level=args.level, which=args.which)
    print(json.dumps(jx), flush=True)
    print(json.dumps({
        "comparison": args.case, "pass": args.which, "xla_level": args.level, "load_average_1min": load,
        "casadi_setup_plus_solve_s": col["total_seconds"], "floor_s": jx["floor_s"],
        "ratio_floor_over_casadi": jx["floor_s"] / col["total_seconds"],
        "floor_trace_plus_lower_s": jx["trace_s"] + jx["lower_s"], "floor_compile_s": jx["compile_s"],
        "floor_evaluations_s": jx["evaluations_s"],
    }), flush=True)


if __name__ == "__main__":
    main()
