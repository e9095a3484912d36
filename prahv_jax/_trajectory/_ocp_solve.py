"""The solve drivers of the multiple-shooting transcription: `solve_ocp`, `solve_ocp_batch`.

One compiled program per problem structure (`solver_program`: the interior point of `_solver.py`
on a `ShootingTranscription`, then the dense trajectory of the solution), its arrays as inputs, so
every problem of one structure -- and, batched by `jax.vmap`, a whole family of them -- shares
one compilation; the outcome as host values in an `OCPSolution`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import Callable, NamedTuple, Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._errors import PrahvInputError
from ._compile_cache import ProgramCache
from ._ocp import OCPGuess, OptimalControlProblem
from ._shooting import ShootingTranscription
from ._solver import NLPDerivatives, NLPResult, SolverOptions, describe, interior_point, result_from_leaves, result_leaves


class OCPSolution(NamedTuple):
    """Result of `solve_ocp` (host values, SI).

    Attributes:
        converged: the interior-point stopping criteria hold.
        status: ``"optimal"``, ``"acceptable"``, ``"infeasible"`` (a stationary point of the
            constraint violation above the tolerance: the solution is the least-infeasible point
            found) or ``"not converged"``.
        message: one line describing the outcome.
        objective: the objective value (unscaled) [objective unit].
        final_time: t_f [s]. final_state: x(t_f) from the last segment's integration [SI].
        parameters: p [SI].
        max_constraint_violation: scaled max(|c|, max(g, 0)) [-]. kkt_error: scaled stationarity [-].
        iterations: interior-point iterations. compile_seconds / solve_seconds: wall times [s]
            (for a batch: of the whole batch).
        z, lam, mu: primal solution and multipliers (warm start).
        transcription: the `ShootingTranscription`. trajectory: see `ShootingTranscription.trajectory`.
    """

    converged: bool
    status: str
    message: str
    objective: float
    final_time: float
    final_state: np.ndarray
    parameters: np.ndarray
    max_constraint_violation: float
    kkt_error: float
    iterations: int
    compile_seconds: float
    solve_seconds: float
    z: np.ndarray
    lam: np.ndarray
    mu: np.ndarray
    transcription: ShootingTranscription
    trajectory: dict


def _check_sizes(**sizes) -> None:
    for name, val in sizes.items():
        if not isinstance(val, (int, np.integer)) or isinstance(val, bool) or val < 1 or val > 200:
            raise PrahvInputError(f"{name} must be an integer in 1..200, got {val!r}")


def _solution(tr: ShootingTranscription, res: NLPResult, traj: dict, options, t_compile, t_solve) -> OCPSolution:
    status, message = describe(res, options)
    traj = {k: np.asarray(v) for k, v in traj.items()}
    obj = float(res.objective) * tr.problem.objective_scale
    return OCPSolution(
        converged=bool(res.converged), status=status, message=message, objective=obj,
        final_time=float(traj["final_time"]), final_state=traj["states"][-1, -1].copy(), parameters=traj["parameters"],
        max_constraint_violation=float(res.violation), kkt_error=float(res.dual_error), iterations=int(res.iterations),
        compile_seconds=t_compile, solve_seconds=t_solve, z=np.asarray(res.z), lam=np.asarray(res.lam),
        mu=np.asarray(res.mu), transcription=tr, trajectory=traj,
    )


def _start(tr: ShootingTranscription, guess, warm_start, options):
    """(z0, lam0, mu0, options) for a solve."""
    if warm_start is not None:
        if np.shape(warm_start.z) != (tr.n_variables,) or np.shape(warm_start.lam) != (tr.n_eq,):
            raise PrahvInputError("warm_start must come from a problem with the same sizes (segments, nodes, steps, constraints)")
        if np.shape(warm_start.mu) == (tr.n_ineq,):
            return jnp.asarray(warm_start.z), jnp.asarray(warm_start.lam), jnp.asarray(warm_start.mu), options or SolverOptions(barrier_init=1e-4)
        return jnp.asarray(warm_start.z), jnp.asarray(warm_start.lam), None, options or SolverOptions()
    guess = tr.problem.default_guess() if guess is None else guess
    return tr.initial_point(guess), None, None, options or SolverOptions()


def solver_program(static, options):
    """The program ``(dyn, z0, lam0, mu0) -> (NLPResult tuple, dense trajectory)`` of a transcription.

    Args:
        static: the static part of the transcription (``eqx.partition(tr, eqx.is_array)[1]``); dyn
            its array part, an input of the program so every case of one structure shares it.
        options: interior-point `SolverOptions`.

    Returns:
        The function to compile: interior point from (z0, lam0, mu0), then the dense trajectory of
        the solution in the same program (one compile, one cache entry).
    """

    def run(dyn, z0, lam0, mu0):
        t = eqx.combine(dyn, static)
        res = interior_point(t.evaluate, t.derivatives, z0, n_eq=t.n_eq, n_ineq=t.n_ineq, lam0=lam0, mu0=mu0, options=options)
        return result_leaves(res), t.trajectory(res.z)

    return run


def solve_ocp(
    problem: OptimalControlProblem,
    *,
    n_segments: int = 10,
    intervals_per_segment: int = 4,
    steps_per_interval: int = 4,
    guess: OCPGuess | None = None,
    warm_start: OCPSolution | None = None,
    options: SolverOptions | None = None,
    programs: ProgramCache | None = None,
) -> OCPSolution:
    """Solve an optimal-control problem by direct multiple shooting and the interior-point method.

    One compiled program (interior point plus the dense trajectory) per problem structure: the
    arrays of the problem (boundary values, arrays inside its functions) are its inputs.

    Args:
        problem: the `OptimalControlProblem`.
        n_segments: shooting segments.
        intervals_per_segment: control intervals per segment.
        steps_per_interval: Tsit5 steps (and dense constraint points) per control interval.
        guess: starting trajectory (default `OptimalControlProblem.default_guess`).
        warm_start: a previous solution of the same structure (its z and multipliers), or None.
        options: interior-point options (default `SolverOptions()`; ``barrier_init=1e-4`` for a
            warm start with multipliers).
        programs: a `ProgramCache` to reuse compiled programs across calls (default: a fresh one).

    Returns:
        An `OCPSolution`; ``converged`` only when the stopping criteria hold.

    Raises:
        PrahvInputError: sizes out of range or a warm start of another structure.

    Example:
        >>> import jax.numpy as jnp
        >>> from prahv_jax._trajectory._ocp import OptimalControlProblem, Variable
        >>> prob = OptimalControlProblem(states=(Variable("x"), Variable("v")), controls=(Variable("u"),),
        ...     dynamics=lambda t, x, u, p: jnp.stack([x[1], u[0]]), initial_state=jnp.zeros(2),
        ...     final_state=jnp.array([1.0, 0.0]), final_fixed=(0, 1), final_time=Variable("t_f", lower=1.0, upper=1.0),
        ...     lagrange=lambda t, x, u, p: u[0] ** 2)
        >>> sol = solve_ocp(prob, n_segments=2, intervals_per_segment=2)
        >>> sol.converged, round(sol.objective, 3)  # the analytic optimum: integral of u^2 = 12
        (True, 12.0)
    """
    _check_sizes(n_segments=n_segments, intervals_per_segment=intervals_per_segment, steps_per_interval=steps_per_interval)
    tr = ShootingTranscription(problem, n_segments=int(n_segments), intervals_per_segment=int(intervals_per_segment),
                               steps_per_interval=int(steps_per_interval))
    z0, lam0, mu0, options = _start(tr, guess, warm_start, options)
    dyn, static = eqx.partition(tr, eqx.is_array)
    t0 = time.perf_counter()
    programs = ProgramCache() if programs is None else programs
    compiled = programs.compiled(solver_program(static, options), ("ocp", static), options, (dyn, z0, lam0, mu0))
    t1 = time.perf_counter()
    out = jax.block_until_ready(compiled(dyn, z0, lam0, mu0))
    t2 = time.perf_counter()
    return _solution(tr, result_from_leaves(out[0]), out[1], options, t1 - t0, t2 - t1)


def solve_ocp_batch(
    problems: Sequence[OptimalControlProblem],
    *,
    n_segments: int = 10,
    intervals_per_segment: int = 4,
    steps_per_interval: int = 4,
    guesses: Sequence[OCPGuess] | OCPGuess | None = None,
    options: SolverOptions | None = None,
    programs: ProgramCache | None = None,
) -> list[OCPSolution]:
    """Solve a family of problems of one structure as one batched (vmapped) compiled call.

    The problems must differ only in their arrays (boundary values, arrays inside their
    functions, e.g. a heading offset); the structure (functions, sizes, scales) must be equal.

    Args:
        problems: the problems (at least one).
        n_segments, intervals_per_segment, steps_per_interval: as `solve_ocp`.
        guesses: one guess per problem, one for all, or None (each problem's default guess).
        options: interior-point options.
        programs: a `ProgramCache` to reuse compiled programs across calls (default: a fresh one).

    Returns:
        One `OCPSolution` per problem; their compile and solve times are those of the whole batch.

    Raises:
        PrahvInputError: no problems, or problems of different structure.

    Example:
        >>> sols = solve_ocp_batch([prob_a, prob_b])  # doctest: +SKIP
    """
    _check_sizes(n_segments=n_segments, intervals_per_segment=intervals_per_segment, steps_per_interval=steps_per_interval)
    problems = list(problems)
    if not problems:
        raise PrahvInputError("solve_ocp_batch needs at least one problem")
    trs = [ShootingTranscription(p, n_segments=int(n_segments), intervals_per_segment=int(intervals_per_segment),
                                 steps_per_interval=int(steps_per_interval)) for p in problems]
    parts = [eqx.partition(t, eqx.is_array) for t in trs]
    static = parts[0][1]
    for _, s in parts[1:]:
        if jax.tree_util.tree_structure(s) != jax.tree_util.tree_structure(static) or s != static:
            raise PrahvInputError("solve_ocp_batch: the problems must share one structure (same functions, sizes and scales)")
    if guesses is None or isinstance(guesses, OCPGuess):
        guesses = [guesses] * len(problems)
    if len(guesses) != len(problems):
        raise PrahvInputError(f"solve_ocp_batch: {len(guesses)} guesses for {len(problems)} problems")
    options = options or SolverOptions()
    z0 = jnp.stack([t.initial_point(g if g is not None else t.problem.default_guess()) for t, g in zip(trs, guesses)])
    dyn = jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *[d for d, _ in parts])
    run1 = solver_program(static, options)

    def run(dyn_b, z0_b, lam0, mu0):
        return jax.vmap(lambda d, z: run1(d, z, None, None))(dyn_b, z0_b)

    t0 = time.perf_counter()
    programs = ProgramCache() if programs is None else programs
    compiled = programs.compiled(run, ("ocp-batch", static), options, (dyn, z0, None, None))
    t1 = time.perf_counter()
    out = jax.block_until_ready(compiled(dyn, z0, None, None))
    t2 = time.perf_counter()
    sols = []
    for i, tr in enumerate(trs):
        res_i = result_from_leaves(x[i] for x in out[0])
        traj_i = {k: v[i] for k, v in out[1].items()}
        sols.append(_solution(tr, res_i, traj_i, options, t1 - t0, t2 - t1))
    return sols


_BETTER = 1e-6
"""A back sweep keeps a re-solve whose objective is lower by more than this, relative [-] (the solver's
tolerances: smaller differences are two roundings of one optimum, not another branch)."""


class _Lane(NamedTuple):
    """What one lane of `solve_ocp_queue` is solving: the problem index, how it started (warm from the
    converged problem `source`, or cold) and the back sweep it belongs to (None: the first pass)."""

    index: int
    warm: bool
    source: int | None = None
    sweep: int | None = None


def _queue_program(static, options: SolverOptions, warm_options: SolverOptions, every: int, treedef):
    """The round program of `solve_ocp_queue`: up to `every` interior-point iterations on each lane.

    Per lane (vmapped): a fresh lane starts (`InteriorPoint.init`, cold from z0 or warm from
    (z0, lam0, mu0) with ``warm_options``' lower barrier), any other lane resumes from its state
    leaves; then `InteriorPoint.step` while `InteriorPoint.terminate` says go on, at most `every`
    times; then `InteriorPoint.postprocess` and the dense trajectory of the iterate.
    """

    def lane(d, z0, lam0, mu0, warm, fresh, leaves):
        t = eqx.combine(d, static)
        values = t.evaluate

        def ders(z, lam, mu):
            return NLPDerivatives(*t.derivatives(z, lam, mu))

        def start():
            cold, hot = options.init(values, z0), warm_options.init(values, z0, lam0, mu0)
            return jax.tree_util.tree_map(lambda a, b: jnp.where(warm, a, b), hot, cold)

        st = jax.lax.cond(fresh, start, lambda: jax.tree_util.tree_unflatten(treedef, leaves))
        st, _ = jax.lax.while_loop(lambda c: (~options.terminate(c[0])[0]) & (c[1] < every),
                                   lambda c: (options.step(values, ders, c[0]), c[1] + 1), (st, jnp.asarray(0)))
        res = options.postprocess(st)
        info = (st.iteration, st.violation, st.restoration)
        return jax.tree_util.tree_leaves(st), options.terminate(st)[0], result_leaves(res), t.trajectory(res.z), info

    def run(dyn_b, z0_b, lam0_b, mu0_b, warm_b, fresh_b, leaves_b):
        return jax.vmap(lane)(dyn_b, z0_b, lam0_b, mu0_b, warm_b, fresh_b, leaves_b)

    return run


def _lane_sharding(lanes: int):
    """A sharding of the lane axis over every local device (when there are several and they divide it), else None."""
    devices = jax.local_devices()
    if len(devices) < 2 or lanes % len(devices):
        return None
    mesh = jax.sharding.Mesh(np.asarray(devices), ("lane",))
    return jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("lane"))


def solve_ocp_queue(
    problems: Sequence[OptimalControlProblem],
    *,
    n_segments: int = 10,
    intervals_per_segment: int = 4,
    steps_per_interval: int = 4,
    guesses: Sequence[OCPGuess] | OCPGuess | None = None,
    options: SolverOptions | None = None,
    programs: ProgramCache | None = None,
    lanes: int | None = None,
    every: int = 5,
    continuation: bool = False,
    starts: Sequence[int] | None = None,
    sweep_back: int = 0,
    warm_barrier: float = 1e-4,
    progress: Callable[[dict], None] | None = None,
) -> list[OCPSolution]:
    """Solve a family of problems of one structure on a few lanes of one compiled program, as a work queue.

    `solve_ocp_batch` runs every problem in one vmapped while loop, so each costs as much as the
    slowest (the derivatives are compute-bound: a lane that has converged still costs a full
    iteration). Here one compiled program runs up to `every` iterations on ``lanes`` problems at
    once (vmapped; the lanes sharded over the local devices when there are several, e.g. both
    cores of a CPU started with ``XLA_FLAGS=--xla_force_host_platform_device_count=2``); between
    these rounds the host takes the result of every lane that has stopped and starts the next
    problem of the queue in it. One compilation serves all rounds and problems.

    With ``continuation`` the problems are an ordered one-parameter family (neighbours in the list
    are close, e.g. heading offsets in increasing order): the problems ``starts`` are solved cold
    first (default: one per lane, evenly spread; a lane without one waits for the first converged
    solution), then each lane takes the pending problem nearest to its last one and starts it warm
    (primal point and multipliers, barrier ``warm_barrier``) from the converged solution nearest
    to it in the list; a problem whose start does not converge is solved again from its other
    start (cold guess or warm) when it has not had it yet. A family may have several local optima
    per problem (branches), and continuation follows the branch it is on past the point where
    another becomes better; ``sweep_back`` > 0 then sweeps back from each end of the list towards
    the cold starts, re-solving each problem warm from its neighbour on that side and keeping the
    lower objective (lower by more than 1e-6 relative), until ``sweep_back`` problems in a row did not improve. Without it every problem starts cold,
    exactly as in `solve_ocp_batch` (the same iterates up to rounding).

    Args:
        problems: the problems (at least one), of one structure (as `solve_ocp_batch`).
        n_segments, intervals_per_segment, steps_per_interval: as `solve_ocp`.
        guesses: one guess per problem, one for all, or None (each problem's default guess).
        options: interior-point options (default `SolverOptions()`).
        programs: a `ProgramCache` to reuse compiled programs across calls (default: a fresh one).
        lanes: problems solved at once (default: the number of local devices, at most the
            number of problems) [-].
        every: iterations per round (the most a lane runs after its problem has stopped) [-].
        continuation: warm-start each problem from its nearest converged neighbour.
        starts: with continuation, the indices of the problems solved cold first (at most one
            per lane), or None.
        sweep_back: with continuation, the back sweeps' patience (0: no back sweep) [-].
        warm_barrier: initial barrier parameter of a warm start [-].
        progress: None, or a function called on the host after every round with a dict:
            ``round``, ``solved`` (problems finished), ``converged`` (of those), ``problems``,
            ``seconds`` (wall time of the solve so far [s]), ``compile_seconds`` [s],
            ``iterations`` (all iterations of the finished solves so far, back sweeps and
            retried starts included [-]), and
            ``lanes``: per lane None (idle) or a dict of the problem it ran in this round
            (``problem``: its index, ``warm``: started warm, ``iteration``, scaled ``violation``
            [-], ``restoration``: in the restoration phase, ``done``: it stopped, ``sweep``: a
            back sweep's re-solve).

    Returns:
        One `OCPSolution` per problem, in the order given; their compile and solve times are those
        of the whole queue [s].

    Raises:
        PrahvInputError: no problems, problems of different structure, bad lanes / every /
            starts / sweep_back / warm_barrier.

    Example:
        >>> sols = solve_ocp_queue([prob_a, prob_b], continuation=True)  # doctest: +SKIP
    """
    _check_sizes(n_segments=n_segments, intervals_per_segment=intervals_per_segment, steps_per_interval=steps_per_interval)
    problems = list(problems)
    n_prob = len(problems)
    if not problems:
        raise PrahvInputError("solve_ocp_queue needs at least one problem")
    lanes = len(jax.local_devices()) if lanes is None else lanes
    if not isinstance(sweep_back, (int, np.integer)) or isinstance(sweep_back, bool) or sweep_back < 0:
        raise PrahvInputError(f"solve_ocp_queue: sweep_back must be a non-negative integer, got {sweep_back!r}")
    for name, val in (("lanes", lanes), ("every", every)):
        if not isinstance(val, (int, np.integer)) or isinstance(val, bool) or val < 1:
            raise PrahvInputError(f"solve_ocp_queue: {name} must be a positive integer, got {val!r}")
    lanes = min(int(lanes), n_prob)
    if starts is not None:
        starts = [int(i) for i in starts]
        if not continuation or not 1 <= len(starts) <= lanes or len(set(starts)) != len(starts) \
                or any(not 0 <= i < n_prob for i in starts):
            raise PrahvInputError(f"solve_ocp_queue: starts must be 1..lanes={lanes} distinct problem indices, with "
                                  f"continuation, got {starts!r}")
    if not (math.isfinite(warm_barrier) and warm_barrier > 0.0):
        raise PrahvInputError(f"solve_ocp_queue: warm_barrier must be positive, got {warm_barrier!r}")
    trs = [ShootingTranscription(p, n_segments=int(n_segments), intervals_per_segment=int(intervals_per_segment),
                                 steps_per_interval=int(steps_per_interval)) for p in problems]
    parts = [eqx.partition(t, eqx.is_array) for t in trs]
    static = parts[0][1]
    for _, s in parts[1:]:
        if jax.tree_util.tree_structure(s) != jax.tree_util.tree_structure(static) or s != static:
            raise PrahvInputError("solve_ocp_queue: the problems must share one structure (same functions, sizes and scales)")
    if guesses is None or isinstance(guesses, OCPGuess):
        guesses = [guesses] * n_prob
    if len(guesses) != n_prob:
        raise PrahvInputError(f"solve_ocp_queue: {len(guesses)} guesses for {n_prob} problems")
    options = options or SolverOptions()
    warm_options = dataclasses.replace(options, barrier_init=float(warm_barrier))
    tr0 = trs[0]
    cold_z = [np.asarray(t.initial_point(g if g is not None else t.problem.default_guess())) for t, g in zip(trs, guesses)]
    dyns = [jax.tree_util.tree_map(np.asarray, d) for d, _ in parts]
    dtype = cold_z[0].dtype

    def stand_in(z):
        return jnp.zeros((), z.dtype), jnp.zeros((tr0.n_eq,), z.dtype), jnp.zeros((tr0.n_ineq,), z.dtype)

    shapes = jax.eval_shape(lambda z: options.init(stand_in, z), jax.ShapeDtypeStruct(cold_z[0].shape, dtype))
    treedef = jax.tree_util.tree_structure(shapes)
    sharding = _lane_sharding(int(lanes))
    put = (lambda x: jnp.asarray(x)) if sharding is None else (lambda x: jax.device_put(x, sharding))

    # the lanes' inputs (host copies; a new problem overwrites its lane's row)
    z0_b = np.stack([cold_z[0]] * lanes)
    lam0_b = np.zeros((lanes, tr0.n_eq), dtype)
    mu0_b = np.ones((lanes, tr0.n_ineq), dtype)
    warm_b = np.zeros(lanes, bool)
    fresh_b = np.zeros(lanes, bool)
    dyn_b = jax.tree_util.tree_map(lambda *xs: np.stack(xs), *([dyns[0]] * lanes))
    # an idle lane holds a stopped state (its loop does nothing) until a problem is loaded into it
    stopped = jax.tree_util.tree_unflatten(treedef, [np.zeros((lanes, *a.shape), a.dtype) for a in jax.tree_util.tree_leaves(shapes)])
    stopped = stopped._replace(done=np.ones(lanes, bool), iteration=np.full(lanes, options.max_iterations, np.int32))
    leaves_b = [put(np.asarray(x, a.dtype)) for x, a in zip(jax.tree_util.tree_leaves(stopped), jax.tree_util.tree_leaves(shapes))]

    programs = ProgramCache() if programs is None else programs
    run = _queue_program(static, options, warm_options, int(every), treedef)
    args = (jax.tree_util.tree_map(put, dyn_b), put(z0_b), put(lam0_b), put(mu0_b), put(warm_b), put(fresh_b), leaves_b)
    t0 = time.perf_counter()
    compiled = programs.compiled(run, ("ocp-queue", static), (options, warm_options, int(every), int(lanes)), args)
    t1 = time.perf_counter()

    results: list[OCPSolution | None] = [None] * n_prob
    failed: dict[int, OCPSolution] = {}  # the last failed attempt of a problem that may be tried again
    converged_res: dict[int, NLPResult] = {}
    tried_cold: set[int] = set()
    tried_warm: set[int] = set()
    pending = list(range(n_prob))
    in_lane: list[_Lane | None] = [None] * lanes
    last_of: list[int | None] = [None] * lanes
    if continuation:  # the cold starts first (default: lane j at the j-th of `lanes` evenly spread problems)
        if starts is None:
            starts = sorted({int(round(j * (n_prob - 1) / max(lanes - 1, 1))) for j in range(lanes)})
        pending = list(starts) + [i for i in pending if i not in starts]

    def can_warm(i: int) -> bool:
        return continuation and bool(converged_res) and i not in tried_warm

    def next_problem(last: int | None) -> _Lane | None:
        """The next problem for a lane whose last problem was `last` (None: none yet), and whether it starts warm."""
        ready = [i for i in pending if i not in tried_cold or can_warm(i)]
        if not ready:
            return None
        if continuation and converged_res:  # the pending problem nearest to this lane's last one (else to any converged one)
            ref = [last] if last is not None else list(converged_res)
            i = min(ready, key=lambda k: (min(abs(k - r) for r in ref), k))
        else:
            i = ready[0]
        pending.remove(i)
        return _Lane(i, can_warm(i))

    sweeps: list[dict] = []  # the back sweeps (built when the first pass is over)
    total_iterations = 0

    def next_item(last: int | None) -> _Lane | None:
        """The next problem of the first pass or, after it, of a back sweep that is not running."""
        if sweeps:
            for k, sw in enumerate(sweeps):
                if not sw["busy"] and sw["misses"] < sweep_back and 0 <= sw["next"] < n_prob and sw["src"] in converged_res:
                    sw["busy"] = True
                    return _Lane(sw["next"], True, sw["src"], k)
            return None
        return next_problem(last)

    def load(j: int, item: _Lane) -> None:
        i = item.index
        for row, val in zip(jax.tree_util.tree_leaves(dyn_b), jax.tree_util.tree_leaves(dyns[i])):
            row[j] = val
        warm_b[j] = item.warm
        if item.warm:
            tried_warm.add(i)
            k_src = item.source if item.source is not None else min(converged_res, key=lambda k: (abs(k - i), k))
            src = converged_res[k_src]
            z0_b[j], lam0_b[j], mu0_b[j] = np.asarray(src.z), np.asarray(src.lam), np.asarray(src.mu)
            in_lane[j] = item._replace(source=k_src)
        else:
            tried_cold.add(i)
            z0_b[j] = cold_z[i]
            in_lane[j] = item
        fresh_b[j] = True

    def finish(item: _Lane, res: NLPResult, sol: OCPSolution) -> None:
        i = item.index
        if item.sweep is not None:  # a back sweep: keep the lower objective; the sweep goes on from the better one
            sw = sweeps[item.sweep]
            best = results[i]
            better = bool(res.converged) and (best is None or not best.converged
                                              or sol.objective < best.objective - _BETTER * max(1.0, abs(best.objective)))
            if better:
                converged_res[i], results[i] = res, sol
                failed.pop(i, None)
            sw.update(busy=False, misses=0 if better else sw["misses"] + 1, src=i, next=i + sw["step"])
            if sw["next"] == sw["stop"] + sw["step"]:
                sw["misses"] = sweep_back  # reached the cold start it sweeps towards
            return
        if bool(res.converged):
            converged_res[i] = res
            results[i] = sol
            failed.pop(i, None)
        else:  # tried again from the other start if there is one left
            failed[i] = sol
            pending.append(i)

    def start_sweeps() -> None:
        """The back sweeps: from each end that is not a cold start, towards the nearest cold start."""
        for end, step in ((n_prob - 1, -1), (0, 1)):
            towards = [k for k in starts if (k - end) * step > 0]
            if end in starts or not towards or end not in converged_res:
                continue
            sweeps.append(dict(next=end + step, src=end, step=step, stop=min(towards, key=lambda k: abs(k - end)), misses=0,
                               busy=False))

    for j in range(lanes if starts is None else len(starts)):
        item = next_item(None)
        if item is not None:
            load(j, item)
    rounds = 0
    while True:
        if not any(item is not None for item in in_lane):
            if continuation and sweep_back and not sweeps:
                start_sweeps()
                for j in range(lanes):
                    item = next_item(None)
                    if item is not None:
                        load(j, item)
            if not any(item is not None for item in in_lane):
                break
        out = compiled(jax.tree_util.tree_map(put, dyn_b), put(z0_b), put(lam0_b), put(mu0_b), put(warm_b), put(fresh_b),
                       leaves_b)
        leaves_b, done = out[0], np.asarray(out[1])
        rounds += 1
        fresh_b[:] = False
        running = list(in_lane)
        finished = [j for j in range(lanes) if in_lane[j] is not None and done[j]]
        if finished:
            res_host, traj_host = jax.device_get(out[2]), jax.device_get(out[3])
        for j in finished:
            item = in_lane[j]
            in_lane[j], last_of[j] = None, item.index
            res = result_from_leaves(x[j] for x in res_host)
            total_iterations += int(res.iterations)
            finish(item, res, _solution(trs[item.index], res, {k: v[j] for k, v in traj_host.items()}, options, t1 - t0, 0.0))
        for j in range(lanes):
            if in_lane[j] is None:
                item = next_item(last_of[j])
                if item is not None:
                    load(j, item)
        if progress is not None:
            its, viols, rests = (np.asarray(x) for x in out[4])
            progress({"round": rounds, "solved": sum(r is not None for r in results), "converged": len(converged_res),
                      "problems": n_prob, "seconds": time.perf_counter() - t1, "compile_seconds": t1 - t0,
                      "iterations": total_iterations,
                      "lanes": [None if it is None else {"problem": it.index, "warm": it.warm, "iteration": int(its[j]),
                                                         "violation": float(viols[j]), "restoration": bool(rests[j]),
                                                         "done": bool(done[j]), "sweep": it.sweep is not None}
                                for j, it in enumerate(running)]})
    for i, sol in failed.items():  # no start left: the last attempt
        results[i] = sol
    t2 = time.perf_counter()
    return [r._replace(solve_seconds=t2 - t1) for r in results]
