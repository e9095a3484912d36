"""The ``prahv`` command: parse, validate, call the library, print.

Each subcommand lives in ``prahv_jax/_cli/<name>.py`` and provides ``register(subparsers)``,
which adds its parser and sets ``func`` to a function ``run(args) -> dict``. The returned dict is
printed as one JSON object with ``--json``, or as ``key: value`` lines otherwise.

Exit status: 0 success, 2 usage/input error, 1 failure (infeasible problem, failed solve).
No traceback is shown unless ``--debug`` is given.
"""

from __future__ import annotations

import argparse
import atexit
import importlib
import json
import math
import os
import pkgutil
import sys

import numpy as np

from ._errors import PrahvFailure, PrahvInputError


class _ArgumentParser(argparse.ArgumentParser):
    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self._typed: set[str] = set()  # dests of the options typed on the command line

    def error(self, message):  # one line, exit status 2
        self.exit(2, f"{self.prog}: error: {message}\n")

    def _get_values(self, action, arg_strings):  # called once per option the user typed
        if action.option_strings:
            self._typed.add(action.dest)
        return super()._get_values(action, arg_strings)


def _typed_options(parser) -> set[str]:
    """Dests of every option typed on the command line, over the parser and its subparsers."""
    typed = set(getattr(parser, "_typed", ()))
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in set(action.choices.values()):
                typed |= _typed_options(sub)
    return typed


def _to_jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_to_jsonable(v) for v in obj]
    if isinstance(obj, (np.ndarray, np.generic)) or type(obj).__module__.startswith("jax"):
        arr = np.asarray(obj)
        return _to_jsonable(arr.tolist()) if arr.ndim else _to_jsonable(arr.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if hasattr(obj, "__fspath__"):
        return str(obj)
    return obj


def _non_finite_keys(obj, prefix: str = "") -> list[str]:
    """Dotted keys of every non-finite number inside a result dict (empty when all are finite)."""
    bad: list[str] = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            bad += _non_finite_keys(v, f"{prefix}{k}.")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            bad += _non_finite_keys(v, f"{prefix}{i}.")
    elif isinstance(obj, (float, np.floating, np.ndarray, np.generic)) or type(obj).__module__.startswith("jax"):
        try:
            arr = np.asarray(obj, dtype=float)
        except (TypeError, ValueError):
            return bad
        if not np.all(np.isfinite(arr)):
            bad.append(prefix.rstrip("."))
    return bad


def build_parser() -> argparse.ArgumentParser:
    """The full ``prahv`` argument parser with every discovered subcommand."""
    parser = _ArgumentParser(prog="prahv", description="PRAHV hypersonic vehicle model in JAX.")
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    parser.add_argument("--float32", action="store_true", help="compute in float32 (default float64)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_ArgumentParser)
    from . import _cli

    for info in sorted(pkgutil.iter_modules(_cli.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{_cli.__name__}.{info.name}")
        module.register(sub)
    return parser


def _print_human(result: dict) -> None:
    for key, value in result.items():
        if isinstance(value, (list, dict)) and len(json.dumps(_to_jsonable(value))) > 100:
            print(f"{key}:")
            print(json.dumps(_to_jsonable(value), indent=2))
        else:
            print(f"{key}: {_to_jsonable(value)}")


def _exit_without_teardown(status: dict) -> None:
    """At exit, end the process without the interpreter's teardown when a subcommand asked for it.

    Registered first (so it runs last, after every other exit handler and after Python has joined
    the threads): freeing JAX's and the libraries' modules one by one took 0.3 s (idle) to 0.7 s
    (loaded machine) of a ``prahv glide`` that had already printed its result. A subcommand opts
    in with ``_fast_exit=True`` in its parser defaults; ``status["code"]`` is then its exit status.
    """
    if status.get("code") is None:
        return
    import logging

    logging.shutdown()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe: nothing more can be written anyway
            pass
    os._exit(status["code"])


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``prahv`` console script; returns the exit status."""
    status: dict = {}
    if argv is None:  # the process's own entry point (console script, python -m), not an in-process call
        atexit.register(_exit_without_teardown, status)
    argv = sys.argv[1:] if argv is None else list(argv)
    rc = _run(argv, status)
    if status.pop("fast_exit", False):
        status["code"] = rc
    return rc


def _run(argv: list[str], status: dict) -> int:
    """Parse, run the subcommand, print; returns the exit status (``status["fast_exit"]``: see `main`)."""
    debug = "--debug" in argv
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        args._given = frozenset(_typed_options(parser))  # read by _cli._checks.given
        if args.command is None:
            parser.print_help()
            return 2
        for key, value in vars(args).items():
            # argparse stores [] for "--opt=--" (it strips the "--"); no option here takes a list.
            if isinstance(value, list) and not value:
                raise PrahvInputError(f"--{key.replace('_', '-')} needs a value")
        # process-wide settings belong to the application, here: precision and the plotting backend
        os.environ.setdefault("MPLBACKEND", "Agg")
        import jax

        jax.config.update("jax_enable_x64", not args.float32)
        status["fast_exit"] = bool(getattr(args, "_fast_exit", False))
        result = args.func(args)
        if result is not None:
            for line in result.get("warnings", []) if isinstance(result, dict) else []:
                print(f"prahv: warning: {line}", file=sys.stderr)
            bad = _non_finite_keys(result)
            if bad and not getattr(args, "exit_status", 0):
                # A result that claims success never carries NaN/inf: report it as a failure.
                args.exit_status = 1
                print(f"prahv: failed: non-finite values in the result: {', '.join(bad[:5])}", file=sys.stderr)
            if getattr(args, "json", False):
                print(json.dumps(_to_jsonable(result)))
            else:
                _print_human(result)
        return int(getattr(args, "exit_status", 0) or 0)
    except SystemExit as exc:  # argparse
        return int(exc.code or 0)
    except PrahvInputError as exc:
        if debug:
            raise
        print(f"prahv: error: {exc}", file=sys.stderr)
        return 2
    except PrahvFailure as exc:
        if debug:
            raise
        print(f"prahv: failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("prahv: interrupted", file=sys.stderr)
        return 130
    except MemoryError as exc:  # an input too large for this machine (estimates exist for the known cases)
        if debug:
            raise
        print(f"prahv: error: out of memory ({' '.join(str(exc).split())[:200] or 'MemoryError'}); reduce the problem size",
              file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - last-resort guard: one line, no traceback
        if debug:
            raise
        print(f"prahv: internal error: {type(exc).__name__}: {exc} (rerun with --debug for a traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
