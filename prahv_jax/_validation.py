"""Host-side validation helpers used at the public API and CLI boundary.

These run on concrete values only; under a JAX trace they pass silently (inside jitted code use
`equinox.error_if`).
"""

from __future__ import annotations

import numpy as np
import jax

from ._errors import PrahvInputError


def _concrete(value, name: str | None = None):
    """Return `value` as a NumPy array, or None when it is a JAX tracer."""
    if isinstance(value, jax.core.Tracer):
        return None
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:  # e.g. a string
        what = f"{name}: " if name else ""
        raise PrahvInputError(f"{what}expected a number, got {value!r}") from exc


def check_range(name: str, value, lo: float, hi: float, *, unit: str = "", inclusive: bool = True):
    """Raise `PrahvInputError` unless every element of `value` is finite and in [lo, hi].

    Args:
        name: the quantity's name as the user knows it (e.g. "mach", "alpha_deg").
        value: scalar or array to check.
        lo, hi: valid range, in the same unit as `value`.
        unit: unit text shown in the message.
        inclusive: closed interval when True, open when False.

    Returns:
        `value`, unchanged.
    """
    arr = _concrete(value, name)
    if arr is None:
        return value
    u = f" {unit}" if unit else ""
    if not np.all(np.isfinite(arr)):
        raise PrahvInputError(f"{name} must be finite, got {value!r} (valid: {lo}..{hi}{u})")
    ok = (arr >= lo) & (arr <= hi) if inclusive else (arr > lo) & (arr < hi)
    if not np.all(ok):
        bad = arr[~ok].ravel()[0]
        brackets = ("[", "]") if inclusive else ("(", ")")
        raise PrahvInputError(
            f"{name} = {bad:g}{u} is outside the valid range {brackets[0]}{lo:g}, {hi:g}{brackets[1]}{u}"
        )
    return value


def check_positive(name: str, value, *, unit: str = ""):
    """Raise `PrahvInputError` unless every element of `value` is finite and > 0."""
    arr = _concrete(value, name)
    if arr is None:
        return value
    u = f" {unit}" if unit else ""
    if not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise PrahvInputError(f"{name} must be a finite positive number{u}, got {value!r}")
    return value
