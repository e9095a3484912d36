"""Fixed-step Tsit5 of one shooting segment as a `jax.lax.scan`, the vector field traced once.

The multiple-shooting transcription integrates every segment with the same fixed Tsit5 steps
and differentiates the discrete flow exactly (forward sensitivities to second order ride along
in the state). The Runge-Kutta coefficients are diffrax's own (`diffrax.Tsit5.tableau`: c, the
lower-triangular a, b), applied in the same order of operations as `diffrax.diffeqsolve` with
`diffrax.ConstantStepSize` -- the results agree with it to rounding (tested).

Why not `diffrax.diffeqsolve` itself (what this module replaced): for a fixed step count the
adaptive-solver machinery (the while loop with its step-size controller, SaveAt bookkeeping,
dense-output and event plumbing, the FSAL first-stage switch) is dead weight that XLA still has
to compile, and it grows with every leaf of the state: measured on the glide's segment (10 x 16
steps) the second-order sensitivity program went from 1.25 M to 0.82 M characters of HLO, its
tracing from 3.5 s to 1.7 s CPU, its XLA compile from 7.2 s to 6.2 s and its run from 33 ms to
24 ms; one plain evaluation of the constraints from 3.3 ms to 1.2 ms (`benchmarks/README.md`).
Here the six stages are a `jax.lax.fori_loop` (the vector field appears once in the program) and
the steps a `jax.lax.scan`, which also gives reverse-mode derivatives where a caller wants them.
"""

from __future__ import annotations

import functools
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np


@functools.lru_cache(maxsize=1)
def _tsit5_coefficients() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, c, b) of the stages Tsit5 evaluates per step, from diffrax's tableau [-].

    Tsit5's seventh (FSAL) stage only feeds the error estimate (its weight in b is 0), so six
    stages are evaluated. diffrax is imported here, on first use, not with the module: a warm
    ``prahv glide`` loads its compiled programs and never traces this (diffrax's import is 0.3 s).
    """
    import diffrax

    tableau = diffrax.Tsit5.tableau
    n_eval = len(tableau.a_lower)  # 7 stages with the FSAL one, less that one
    assert float(tableau.b_sol[-1]) == 0.0
    a = np.zeros((n_eval, n_eval))
    for i, row in enumerate(tableau.a_lower[: n_eval - 1]):
        a[i + 1, : len(row)] = row
    c = np.concatenate([[0.0], np.asarray(tableau.c[: n_eval - 1], float)])
    b = np.asarray(tableau.b_sol[:n_eval], float)
    return a, c, b


def tsit5_fixed_steps(field: Callable, y0, n_steps: int, *, include_start: bool = False):
    """Integrate ``dy/dt = field(t, y, None)`` over ``t in [0, 1]`` with ``n_steps`` equal Tsit5 steps.

    Args:
        field: ``(t, y, args) -> dy/dt`` (y any pytree of arrays) [state unit / time unit].
        y0: state at t = 0.
        n_steps: number of steps (static).
        include_start: also return y0 as the first saved state.

    Returns:
        The state after every step, each leaf stacked on a new leading axis of length
        ``n_steps`` (``n_steps + 1`` with ``include_start``).

    Example:
        >>> ys = tsit5_fixed_steps(lambda t, y, a: -y, jnp.ones(1), 4)
        >>> ys.shape, bool(abs(ys[-1, 0] - jnp.exp(-1.0)) < 1e-6)  # Tsit5 error ~1e-8 at h = 1/4
        ((4, 1), True)
    """
    leaves = jax.tree_util.tree_leaves(y0)
    dtype = jnp.result_type(*leaves) if leaves else jnp.result_type(float)
    dt = 1.0 / n_steps
    a, c, b = (jnp.asarray(x, dtype) for x in _tsit5_coefficients())
    n_eval = len(b)
    tmap = jax.tree_util.tree_map

    def step(y, t0):
        ks0 = tmap(lambda x: jnp.zeros((n_eval,) + x.shape, x.dtype), y)

        def stage(i, ks):
            yi = tmap(lambda x, k: x + jnp.tensordot(a[i], k, 1) * dt, y, ks)
            fi = field(t0 + c[i] * dt, yi, None)
            return tmap(lambda k, f: k.at[i].set(f), ks, fi)

        ks = jax.lax.fori_loop(0, n_eval, stage, ks0)
        y1 = tmap(lambda x, k: x + jnp.tensordot(b, k, 1) * dt, y, ks)
        return y1, y1

    times = jnp.arange(n_steps, dtype=dtype) * dt
    _, ys = jax.lax.scan(step, y0, times)
    if include_start:
        ys = tmap(lambda s, rest: jnp.concatenate([s[None], rest]), y0, ys)
    return ys
