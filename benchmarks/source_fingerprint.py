"""What the code's fingerprint costs a process (`prahv_jax._source_fingerprint.source_fingerprint`).

Each sample is a fresh interpreter, as a CLI start-up is: the first call's CPU and wall time with
JAX imported first (the case of every caller: the program store, the fit cache, a sweep's
manifest), without it (``importlib.metadata``'s own import then counts), its parts (the library
versions, the hash of the ``.py`` files) and the program store's previous private copy (four
library versions + the same hash) for the ratio; the second call (the cached string); and
`bound_result_cache` on a folder of 60 cached results (after each write of a fit, table or plan).
Best of ``--repeat`` fresh processes. One JSON line per measurement::

    PYTHONPATH=$PWD python benchmarks/source_fingerprint.py --repeat 7
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

_SAMPLE = r"""
import json, os, sys, time
if sys.argv[1] == "jax":
    import jax  # noqa: F401 - what every caller has imported already
c0, w0 = time.process_time(), time.perf_counter()
from prahv_jax import _source_fingerprint as sf
out = {}
if sys.argv[2] == "whole":
    sf.source_fingerprint()
    out["first_cpu_ms"] = 1e3 * (time.process_time() - c0)
    out["first_wall_ms"] = 1e3 * (time.perf_counter() - w0)
    w = time.perf_counter()
    for _ in range(10000):
        sf.source_fingerprint()
    out["second_call_us"] = 1e6 * (time.perf_counter() - w) / 10000
elif sys.argv[2] == "parts":
    c = time.process_time(); v = sf.library_versions(); out["versions_cpu_ms"] = 1e3 * (time.process_time() - c)
    c = time.process_time(); sf.tree_fingerprint(sf.PACKAGE_ROOT, v); out["tree_cpu_ms"] = 1e3 * (time.process_time() - c)
elif sys.argv[2] == "old":  # the program store's private copy before (four versions, the same tree)
    c = time.process_time()
    sf.tree_fingerprint(sf.PACKAGE_ROOT, sf.library_versions(("jax", "jaxlib", "diffrax", "equinox")))
    out["old_cpu_ms"] = 1e3 * (time.process_time() - c)
elif sys.argv[2] == "bound":
    from prahv_jax._result_cache import bound_result_cache
    folder = sys.argv[3]
    c = time.process_time()
    for _ in range(100):
        bound_result_cache(os.path.join(folder, "plan-0000.json"))
    out["bound_result_cache_ms"] = 1e3 * (time.process_time() - c) / 100
print(json.dumps(out))
"""


def _sample(*argv: str) -> dict:
    env = {**os.environ, "PYTHONPATH": os.getcwd() + os.pathsep + os.environ.get("PYTHONPATH", "")}
    r = subprocess.run([sys.executable, "-c", _SAMPLE, *argv], capture_output=True, text=True, env=env, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="fresh processes per measurement (best of)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        for i in range(60):
            name = ("fit-paper-%04d.json", "six-dof-tables-%04d.nc", "six-dof-fit-%04d.json", "plan-%04d.json")[i % 4] % i
            with open(os.path.join(folder, name), "wb") as f:
                f.write(b"\0" * 1000)
        cases = [("jax", "whole"), ("bare", "whole"), ("jax", "parts"), ("jax", "old"), ("jax", "bound", folder)]
        for case in cases:
            runs = [_sample(*case) for _ in range(args.repeat)]
            best = {k: round(min(r[k] for r in runs), 3) for k in runs[0]}
            print(json.dumps({"case": " ".join(case[:2]), **best}))
    print(json.dumps({"load_average": os.getloadavg(), "cpus": os.cpu_count()}))


if __name__ == "__main__":
    main()
