"""Exceptions raised at the API and CLI boundary.

`PrahvInputError` means the caller asked for something outside what the model supports (the CLI
maps it to exit status 2); `PrahvFailure` means a valid request could not be carried out, such as
an infeasible trim or glide (exit status 1).
"""

from __future__ import annotations


class PrahvError(Exception):
    """Base class of every error prahv_jax raises on purpose."""


class PrahvInputError(PrahvError, ValueError):
    """Invalid input: says what is wrong and what is valid."""


class PrahvFailure(PrahvError, RuntimeError):
    """A valid request that could not be carried out (no trim, infeasible glide, ...)."""
