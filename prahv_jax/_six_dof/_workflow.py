"""End-to-end helpers: the planned glide (cached), the nominal closed loop around it.

The plan is `solve_glide` (issue 6) on a Table 3 case, planned with the pitch plane of the same
aerodynamics the 6-DOF flies (default: `LongitudinalSixDofView` of `fitted_six_dof_aero`; "paper":
the paper's Eq. 8-9 model, for the development aero), with the fin travel less a control reserve
as the elevator limit, cached as JSON in the user cache folder (`_models.cache_dir`), keyed by
the case, the aero name, the transcription sizes and the code's fingerprint
(`prahv_jax._source_fingerprint.source_fingerprint`), so repeated Monte Carlo runs do not re-solve
it and a plan solved by other code (optimiser, dynamics, aerodynamics) is never served.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np

from .._errors import PrahvFailure, PrahvInputError
from ._fitted_aero import fitted_six_dof_aero, longitudinal_view
from ._closed_loop import PLAN_CHANNELS, GlidePlan, make_plan, plan_from_glide
from .._result_cache import bound_result_cache, touch
from .._source_fingerprint import source_fingerprint
from .._atomic import atomic_write_text
from .._fit._paper import paper_model
from .._models import cache_dir
from .._trajectory._glide import solve_glide
from .._trajectory._problem import glide_problem


PLAN_AERO: tuple[str, ...] = ("fitted", "paper")
"""Aerodynamics `glide_plan` plans with (module docstring)."""
PLAN_ELEVATOR_LIMIT_DEG: float = 20.0
"""|elevator| bound of the plan [deg]: the 30 deg fin travel less 10 deg kept for the autopilot."""


def plan_cache_path(case: str, *, aero: str, n_segments: int, intervals_per_segment: int, steps_per_interval: int):
    """The cache file of a `glide_plan` (arguments as there): ``plan-<key>.json`` in `cache_dir` [path].

    The key hashes the arguments, `PLAN_ELEVATOR_LIMIT_DEG` and `source_fingerprint` (a plan
    solved by other code is never served).

    Example:
        >>> plan_cache_path("B(30,10-5,5)", aero="paper", n_segments=10, intervals_per_segment=4, steps_per_interval=4).suffix
        '.json'
    """
    body = [case, aero, PLAN_ELEVATOR_LIMIT_DEG, n_segments, intervals_per_segment, steps_per_interval, source_fingerprint()]
    return cache_dir() / f"plan-{hashlib.sha256(json.dumps(body).encode()).hexdigest()[:16]}.json"


def glide_plan(case: str = "B(30,10-5,5)", *, aero: str = "fitted", n_segments: int = 10, intervals_per_segment: int = 4, steps_per_interval: int = 4, use_cache: bool = True) -> GlidePlan:
    """The optimal glide of `case` (900 kg) as a `GlidePlan` (module docstring).

    Args:
        case: Table 3 case name. aero: one of `PLAN_AERO`. n_segments, intervals_per_segment,
            steps_per_interval: transcription sizes (`solve_glide`). use_cache: the JSON cache.

    Raises:
        PrahvInputError: a malformed case or unknown aero name. PrahvFailure: the optimiser did not converge.

    Example:
        >>> callable(glide_plan)
        True
    """
    if aero not in PLAN_AERO:
        raise PrahvInputError(f"unknown plan aero {aero!r}; valid: {', '.join(PLAN_AERO)}")
    model = paper_model() if aero == "paper" else longitudinal_view(fitted_six_dof_aero())
    problem = glide_problem(model, case, elevator_limit_deg=PLAN_ELEVATOR_LIMIT_DEG)
    path = plan_cache_path(case, aero=aero, n_segments=n_segments, intervals_per_segment=intervals_per_segment,
                           steps_per_interval=steps_per_interval)
    if use_cache and path.is_file():
        try:
            d = json.loads(path.read_text())
            plan = make_plan(np.asarray(d["time"]), **{k: np.asarray(d[k]) for k in PLAN_CHANNELS})
            touch(path)  # its recency, for the cache's size budget (`_result_cache`)
            return plan
        except (OSError, ValueError, KeyError, TypeError):
            pass
    sol = solve_glide(problem, n_segments=n_segments, intervals_per_segment=intervals_per_segment, steps_per_interval=steps_per_interval, verify=False)
    if not sol.converged:
        raise PrahvFailure(f"glide {case}: {sol.message}")
    plan = plan_from_glide(sol)
    if use_cache:
        try:
            d = {"time": np.asarray(plan.time).tolist(), **{k: np.asarray(plan.channel(k)).tolist() for k in PLAN_CHANNELS}}
            atomic_write_text(path, json.dumps(d))
            bound_result_cache(path)
        except OSError:
            pass
    return plan
