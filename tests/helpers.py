"""The one tolerance helper every test uses."""

from __future__ import annotations

import numpy as np


def assert_allclose(actual, desired, *, rtol: float = 1e-7, atol: float = 0.0, err_msg: str = "") -> None:
    """`numpy.testing.assert_allclose` on host arrays (accepts JAX arrays and pytrees of arrays)."""
    np.testing.assert_allclose(np.asarray(actual), np.asarray(desired), rtol=rtol, atol=atol, err_msg=err_msg)


def central_difference(f, x: float, h: float) -> float:
    """Central finite difference (f(x+h) - f(x-h)) / (2h) of a scalar function."""
    return (float(f(x + h)) - float(f(x - h))) / (2.0 * h)
