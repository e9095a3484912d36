"""The code's fingerprint (`prahv_jax._source_fingerprint`) and the caches and records keyed by it.

A cached result written by one code is not served to another; a resumable record (sweep or Monte
Carlo checkpoint, design batch) written by other code is refused with a message that says so, and
cleared with ``force``. "Other code" is simulated by monkeypatching the fingerprint in the module
that reads it (each imports `source_fingerprint` by name); nothing big is recomputed: the fit
cache test writes its entry by hand and stops the recomputation at its first step.
"""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest
import xarray as xr

from prahv_jax import PrahvInputError, grid_by_name, paper_model, run_sweep
from prahv_jax import _source_fingerprint as sf
from prahv_jax._checkpoint_state import SOURCE_KEY, inspect_checkpoint
from prahv_jax._database import model_chunk_evaluator

REFS = {"S_ref_m2": 0.9755, "L_ref_m": 1.0}


class _Interrupt(Exception):
    pass


def _code(monkeypatch, module, value):
    monkeypatch.setattr(module, "source_fingerprint", lambda: value)


# -- the fingerprint itself ---------------------------------------------------------------------------


def test_fingerprint_is_stable_and_changes_with_a_source_byte(tmp_path):
    assert sf.source_fingerprint() == sf.source_fingerprint() and len(sf.source_fingerprint()) == 64
    versions = sf.library_versions()
    assert set(versions) == set(sf.RESULT_LIBRARIES) and versions["jax"] != "?"
    copy = tmp_path / "prahv_jax"
    shutil.copytree(sf.PACKAGE_ROOT, copy, ignore=shutil.ignore_patterns("__pycache__"))
    # the copy is the running code: the same fingerprint (paths are relative to the package)
    assert sf.tree_fingerprint(copy, versions) == sf.source_fingerprint()
    assert sf.tree_fingerprint(copy, versions) == sf.tree_fingerprint(copy, versions)
    f = copy / "_aero" / "_pressure.py"
    original = f.read_bytes()
    f.write_bytes(original + b"#")  # one byte more
    edited = sf.tree_fingerprint(copy, versions)
    assert edited != sf.source_fingerprint()
    f.write_bytes(original)
    assert sf.tree_fingerprint(copy, versions) == sf.source_fingerprint()
    (copy / "_new_module.py").write_text("")  # an added (even empty) module is other code
    assert sf.tree_fingerprint(copy, versions) != sf.source_fingerprint()
    (copy / "_new_module.py").unlink()
    assert sf.tree_fingerprint(copy, {**versions, "jax": "0.0.0"}) != sf.source_fingerprint()  # another JAX


def test_fingerprint_cost_is_small():
    """Computed once per process: the second call is the cached string (the first costs ~15 ms: module docstring)."""
    import time

    sf.source_fingerprint()
    t0 = time.perf_counter()
    for _ in range(1000):
        sf.source_fingerprint()
    assert time.perf_counter() - t0 < 0.05


# -- cached results: keyed by the code ----------------------------------------------------------------


def test_cached_fit_of_other_code_is_not_served(tmp_path, monkeypatch):
    from prahv_jax import _models
    from prahv_jax._models import _model_to_json, fit_cache_path, fitted_panel_model

    monkeypatch.setenv("PRAHV_CACHE_DIR", str(tmp_path))
    kw = dict(resolution="coarse", x_cg=0.7, pressure_model="dahlem-buck", grid="coarse", basis="paper")
    _code(monkeypatch, _models, "A" * 64)
    entry = paper_model()  # a stand-in entry, written as code A would have written its fit
    path = fit_cache_path(**kw)
    path.write_text(_model_to_json(entry, {}))
    os.utime(path, (1e9, 1e9))
    served = fitted_panel_model(**kw)  # code A: served from the cache, nothing computed
    np.testing.assert_array_equal(served.coef_cl, entry.coef_cl)
    assert path.stat().st_mtime > 1e9  # served: touched (its recency for the cache's budget, `_result_cache`)

    def no_recompute(**_):
        raise _Interrupt

    monkeypatch.setattr(_models, "panel_model", no_recompute)
    _code(monkeypatch, _models, "B" * 64)
    with pytest.raises(_Interrupt):  # code B does not serve code A's fit: it starts computing its own
        fitted_panel_model(**kw)


def test_every_result_cache_key_includes_the_code(monkeypatch, tmp_path):
    from prahv_jax import _models
    from prahv_jax._six_dof import _fitted_aero, _workflow
    from prahv_jax._trajectory import _compile_cache

    monkeypatch.setenv("PRAHV_CACHE_DIR", str(tmp_path))
    fit = dict(resolution="coarse", x_cg=0.7, pressure_model="dahlem-buck", grid="coarse", basis="paper")
    plan = dict(aero="paper", n_segments=10, intervals_per_segment=4, steps_per_interval=4)
    program = ((("static",),), ("options",), "treedef", [np.zeros(3)])
    keys = {}
    for code in ("A" * 64, "B" * 64):
        for module in (_models, _fitted_aero, _workflow, _compile_cache):
            _code(monkeypatch, module, code)
        keys[code] = (_models.fit_cache_path(**fit), _fitted_aero._key(_fitted_aero.FLIGHT_GRID, "coarse", 0.62),
                      _workflow.plan_cache_path("B(30,10-5,5)", **plan), _compile_cache._program_key(*program))
    assert all(a != b for a, b in zip(keys["A" * 64], keys["B" * 64])), keys


def test_database_attributes_record_the_code():
    import types

    from prahv_jax._models import panel_attrs

    model = types.SimpleNamespace(s_ref=1.0, l_ref=1.0, body_length=1.0, z_cg=0.0, s_wet=1.0, s_base=1.0, n_tri=1,
                                  base_drag=1, friction=1)  # the panel model's fields that panel_attrs reads
    attrs = panel_attrs(model, resolution="coarse", pressure_model="dahlem-buck", x_cg=0.7)
    assert attrs["prahv_jax_source_fingerprint"] == sf.source_fingerprint() and "prahv_jax_version" in attrs


# -- resumable records: other code is refused -----------------------------------------------------------


def test_sweep_checkpoint_of_other_code_is_refused_then_cleared_with_force(tmp_path, monkeypatch):
    from prahv_jax._database import _checkpoint

    base = model_chunk_evaluator(paper_model())
    g = grid_by_name("coarse")

    def interrupted(m, a, d, h):  # killed at the third chunk: two on disk
        if m[0] >= g.mach[2]:
            raise _Interrupt
        return base(m, a, d, h)

    out = tmp_path / "db.nc"
    _code(monkeypatch, _checkpoint, "A" * 64)
    with pytest.raises(_Interrupt):
        run_sweep(interrupted, g, path=out, attrs=REFS, progress=False)
    manifest = json.loads((tmp_path / "db.nc.partial" / "manifest.json").read_text())
    assert manifest[SOURCE_KEY] == "A" * 64 and len(list((tmp_path / "db.nc.partial").glob("chunk_*.npz"))) == 2
    _code(monkeypatch, _checkpoint, "B" * 64)
    with pytest.raises(PrahvInputError, match="other prahv_jax code.*cannot be mixed.*--force"):
        run_sweep(base, g, path=out, attrs=REFS, progress=False)
    report = {}
    run_sweep(base, g, path=out, attrs=REFS, progress=False, force=True, report=report)
    assert report["chunks_resumed"] == 0 and report["chunks_computed"] == len(g.mach)


def test_checkpoint_states_other_code_and_a_manifest_before_the_fingerprint(tmp_path):
    new = {"format": 1, "grid": {"mach": [1.0]}, SOURCE_KEY: "B" * 64}
    folder = tmp_path / "x.partial"
    folder.mkdir()
    for old, state in (({**new, SOURCE_KEY: "A" * 64}, "other_code"), ({k: v for k, v in new.items() if k != SOURCE_KEY}, "other_code"),
                       ({**new, "grid": {"mach": [2.0]}}, "other_inputs"), (new, "resumable")):
        (folder / "manifest.json").write_text(json.dumps(old))
        assert inspect_checkpoint(folder, new).state == state, old


def test_monte_carlo_checkpoint_of_other_code_is_not_resumed(tmp_path, monkeypatch):
    import types

    from prahv_jax import _monte_carlo_blocks as mcb

    def interrupted(*_):
        raise _Interrupt

    monkeypatch.setattr(mcb, "_fly_block", interrupted)  # the checkpoint is prepared before the first block flies
    loop = types.SimpleNamespace(guidance=types.SimpleNamespace(plan=types.SimpleNamespace(final_time=1.0)))
    kw = dict(runs=4, seed=3, block_runs=2, checkpoint=tmp_path / "mc.partial")
    _code(monkeypatch, mcb, "A" * 64)
    with pytest.raises(_Interrupt):
        mcb.monte_carlo_in_blocks(loop, **kw)
    with pytest.raises(_Interrupt):  # the same code resumes (and flies the next block)
        mcb.monte_carlo_in_blocks(loop, **kw)
    _code(monkeypatch, mcb, "B" * 64)
    with pytest.raises(PrahvInputError, match="other prahv_jax code"):
        mcb.monte_carlo_in_blocks(loop, **kw)
    with pytest.raises(_Interrupt):  # force: cleared, and started afresh
        mcb.monte_carlo_in_blocks(loop, **kw, force=True)
    assert json.loads((tmp_path / "mc.partial" / "manifest.json").read_text())[SOURCE_KEY] == "B" * 64


def test_design_batch_of_other_code_is_refused_before_any_work(tmp_path, monkeypatch):
    from prahv_jax._design import _batch
    from prahv_jax._design._batch import geometry_family, geometry_file_name, run_design_batch

    def no_work(**_):
        raise _Interrupt

    monkeypatch.setattr(_batch, "panel_model", no_work)
    family, grid = geometry_family({"n": [0.6]}), grid_by_name("coarse")
    # an interrupted batch (no index yet) whose geometry file code A wrote
    folder = tmp_path / "batch"
    folder.mkdir()
    xr.Dataset(attrs={"batch_input_hash": "0" * 16, "prahv_jax_source_fingerprint": "A" * 64}).to_netcdf(
        folder / geometry_file_name(0), engine="h5netcdf")
    with pytest.raises(PrahvInputError, match="written by other prahv_jax code.*--force"):
        run_design_batch(family, grid, out_dir=folder)
    with pytest.raises(_Interrupt):  # force: recomputed
        run_design_batch(family, grid, out_dir=folder, force=True)
    # a finished batch's index written by code A
    (folder / "batch.json").write_text(json.dumps({"format": 1, "digest": "0" * 16, "source_fingerprint": "A" * 64}))
    with pytest.raises(PrahvInputError, match="design batch written by other prahv_jax code"):
        run_design_batch(family, grid, out_dir=folder)
