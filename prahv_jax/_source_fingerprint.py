"""The code's fingerprint: what every on-disk cache and resumable record is keyed or stamped by.

A result computed by prahv_jax depends on its inputs *and* on the code that computed it: this
package's source and the libraries it calls. `prahv_jax.__version__` is not bumped on every
change, so it cannot tell two codes apart; `source_fingerprint` can: the SHA-256 of every ``.py``
file of the package (relative path and bytes, in sorted order) and of the installed versions of
`RESULT_LIBRARIES`. Who uses it, and how:

* cached *results* are keyed by it, so any change of the code computes them afresh instead of
  serving what the old code computed: the Eq. 8 fits (`prahv_jax._models.fitted_panel_model`),
  the 6-DOF tables and their fits (`prahv_jax._six_dof._fitted_aero`), the glide plans
  (`prahv_jax._six_dof._workflow.glide_plan`) and the compiled glide programs
  (`prahv_jax._trajectory._compile_cache`);
* *resumable records* carry it, and records written by other code are never resumed: the
  database sweep's and the Monte Carlo's checkpoint manifests (`prahv_jax._checkpoint_state`,
  state ``other_code``: refused, or cleared with ``--force``) and a design batch's index and
  geometry files (`prahv_jax._design._batch`);
* database files carry it beside ``prahv_jax_version`` as provenance (`prahv_jax._models.panel_attrs`).

It is deliberately coarse: a change of any source file, a comment included, invalidates every
cache. A finer key (the modules a result imports) would miss a change that reaches a result
through a function argument or a registry, and a stale result served silently costs more than a
recomputation. Data files: the package holds none but ``py.typed`` (its constants live in .py
files). Computed once per process (`functools.cache`): about 10 ms of reading and hashing the
~1.7 MB of sources plus a few ms of version look-ups (benchmarks/README.md, "source
fingerprint"). Importing this module imports nothing beyond the standard library, so
`ProgramCache.prefetch` can key programs before the solver's imports.
"""

from __future__ import annotations

import functools
import hashlib
from collections.abc import Iterable, Mapping
from pathlib import Path

RESULT_LIBRARIES: tuple[str, ...] = (
    "jax", "jaxlib", "numpy", "scipy", "equinox", "diffrax", "lineax", "optimistix", "optax", "trimesh", "control",
)
"""Distributions whose version enters the fingerprint: those the package computes results with
(JAX and its compiler, the array and linear-algebra libraries, the ODE, root-finding and
optimisation libraries, the mesh library, python-control for the autopilot gains). File-format
libraries (xarray, h5netcdf) and the plotting and progress libraries do not change a number."""

PACKAGE_ROOT: Path = Path(__file__).resolve().parent
"""The package folder whose ``.py`` files are hashed [path]."""


def library_versions(names: Iterable[str] = RESULT_LIBRARIES) -> dict[str, str]:
    """Installed versions of distributions, read from their metadata (nothing is imported).

    Args:
        names: distribution names.

    Returns:
        name -> version string (``"?"`` for one that is not installed).

    Example:
        >>> library_versions(["no-such-distribution-here"])
        {'no-such-distribution-here': '?'}
    """
    from importlib import metadata  # lazy: 20 ms of imports (email, zipfile) that JAX's import has paid already

    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "?"
    return out


def tree_fingerprint(root: str | Path, versions: Mapping[str, str]) -> str:
    """SHA-256 (hex) of the ``.py`` files under `root` and of library versions.

    Args:
        root: a package folder [path].
        versions: name -> version (`library_versions`).

    Returns:
        64 hex digits; equal for equal bytes, paths (relative to `root`) and versions.

    Example:
        >>> tree_fingerprint(PACKAGE_ROOT, {}) == tree_fingerprint(PACKAGE_ROOT, {})
        True
    """
    root = Path(root)
    h = hashlib.sha256()
    for name in sorted(versions):
        h.update(f"{name}={versions[name]};".encode())
    for f in sorted(root.rglob("*.py")):
        rel = f.relative_to(root).as_posix().encode()
        data = f.read_bytes()
        h.update(f"{len(rel)}:".encode() + rel + f"{len(data)}:".encode())  # lengths: no two trees hash alike
        h.update(data)
    return h.hexdigest()


@functools.cache
def source_fingerprint() -> str:
    """The fingerprint of the running code (module docstring), computed once per process.

    Returns:
        64 hex digits: `tree_fingerprint` of `PACKAGE_ROOT` with the `library_versions` of
        `RESULT_LIBRARIES`.

    Example:
        >>> len(source_fingerprint())
        64
    """
    return tree_fingerprint(PACKAGE_ROOT, library_versions())
