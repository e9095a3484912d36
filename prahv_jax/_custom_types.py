"""Array type aliases shared across the package (jaxtyping, named dimensions)."""

from __future__ import annotations

from jaxtyping import Array, ArrayLike, Float, Int

Scalar = Float[Array, ""]
ScalarLike = Float[ArrayLike, ""]

__all__ = ["Array", "ArrayLike", "Float", "Int", "Scalar", "ScalarLike"]
