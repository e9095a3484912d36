"""Test configuration: float64 everywhere, hypothesis profile for CI, a quick end of an xdist worker."""

import gc
import os

import jax

jax.config.update("jax_enable_x64", True)
os.environ.setdefault("MPLBACKEND", "Agg")  # figures in tests are files: no GUI backend

try:
    from hypothesis import settings

    settings.register_profile("ci", max_examples=25, deadline=None, derandomize=True)
    settings.register_profile("dev", max_examples=25, deadline=None)
    settings.load_profile("ci" if os.environ.get("CI") else "dev")
except ImportError:  # pragma: no cover
    pass


def pytest_sessionfinish(session):
    """In an xdist worker: collect the garbage once and freeze the heap before the worker reports back.

    Once a worker reports "workerfinished" (after this hook), the controller tells it to exit, and
    execnet sends the worker a SIGINT if its execution is still running 5 s later
    (``WorkerGateway._terminate_execution``). What still runs then is pytest's last collections
    (``gc.collect()`` five times, ``_pytest.unraisableexception.cleanup``); over a full suite's heap
    (JAX's caches, on a loaded machine) they took longer, so the SIGINT landed inside the gc
    callback hypothesis installs and surfaced as a ``PytestUnraisableExceptionWarning``
    (KeyboardInterrupt). Collected here -- before the 5 s start, and still reported by pytest --
    and frozen (`gc.freeze`: the survivors are no longer traversed), those collections only walk
    what the teardown itself creates.
    """
    # the level-1 compiles the in-process `prahv glide` tests hold for exit would only be stored in
    # their temporary caches: dropped, the process exits without waiting for them
    from prahv_jax._trajectory._background_compile import drop_pending_compiles

    drop_pending_compiles()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        gc.collect()
        gc.freeze()
