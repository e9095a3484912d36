"""Reproducibility (issue 10): same command, same bits; every output file says what made it.

* The same CLI command gives bitwise identical numbers when repeated in one process and in a
  fresh process (new compilation) on the same machine: aero, trim, linearize, heating, sweep
  (paper and panel model), fit.
* Every file the package writes records the package version, the inputs and the model settings:
  sweep NetCDF attributes, the .mat ``info`` struct, the STL header and its JSON sidecar, the
  glide NetCDF attributes.
"""

from __future__ import annotations

import json
import subprocess
import sys
import types

import numpy as np
import pytest

from prahv_jax import __version__
from tests.test_fuzz_cli import run_cli

TIMING_KEYS = {"seconds", "compile_seconds", "solve_seconds", "chunk_seconds", "elapsed_seconds"}

PANEL_SWEEP = ["sweep", "--json", "--model", "panel", "--resolution", "coarse", "--mach", "5,10", "--alpha-deg=-2,0,2",
               "--elevator-deg", "0,5", "--altitude-km", "30", "--no-progress"]


def _numbers(run) -> dict:
    assert run.rc == 0, run
    return {k: v for k, v in json.loads(run.out).items() if k not in TIMING_KEYS and k != "path"}


def _load(path):
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return ds.load()


def _assert_datasets_bitwise_equal(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for name in list(a.data_vars) + list(a.coords):
        x, y = np.asarray(a[name]), np.asarray(b[name])
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), f"{name} differs bitwise"
    assert {k: str(v) for k, v in a.attrs.items()} == {k: str(v) for k, v in b.attrs.items()}


@pytest.mark.parametrize(
    "argv",
    [
        ["aero", "--json", "--resolution", "coarse", "--mach", "7.3", "--alpha-deg", "3.1", "--elevator-deg", "-4",
         "--altitude-km", "41"],
        ["trim", "--json", "--mach", "9.1", "--altitude-km", "33", "--alpha-deg", "2.5"],
        ["linearize", "--json", "--mach", "8", "--altitude-km", "35", "--alpha-deg", "1.5", "--units", "paper"],
        ["heating", "--json", "--mach", "12.5", "--altitude-km", "47"],
    ],
    ids=["aero", "trim", "linearize", "heating"],
)
def test_repeated_command_is_bitwise_identical(argv):
    first, second = run_cli(argv), run_cli(argv)
    assert first.out == second.out, (first, second)  # printed with repr precision: bitwise floats


def test_sweep_and_fit_repeat_bitwise(tmp_path):
    outs = []
    for name in ("a.nc", "b.nc"):
        r = run_cli([*PANEL_SWEEP, "--out", tmp_path / name])
        assert r.rc == 0, r
        outs.append(_load(tmp_path / name))
    _assert_datasets_bitwise_equal(*outs)
    for name in ("p.nc", "q.nc"):  # a grid rich enough for the Eq. 8 basis
        r = run_cli(["sweep", "--json", "--model", "paper", "--grid", "coarse", "--no-progress", "--out", tmp_path / name])
        assert r.rc == 0, r
    _assert_datasets_bitwise_equal(_load(tmp_path / "p.nc"), _load(tmp_path / "q.nc"))
    fits = [_numbers(run_cli(["fit", "--json", "--database", tmp_path / "p.nc"])) for _ in range(2)]
    fits.append(_numbers(run_cli(["fit", "--json", "--database", tmp_path / "q.nc"])))
    assert fits[0] == fits[1]
    assert json.dumps(fits[0]).replace("p.nc", "") == json.dumps(fits[2]).replace("q.nc", "")


@pytest.mark.slow
def test_sweep_in_a_fresh_process_is_bitwise_identical(tmp_path):
    """A new process (fresh compilation, fresh mesh build) reproduces the in-process sweep bit for bit."""
    here = tmp_path / "here.nc"
    there = tmp_path / "there.nc"
    r = run_cli([*PANEL_SWEEP, "--out", here])
    assert r.rc == 0, r
    argv = [a for a in PANEL_SWEEP if a != "--json"]
    p = subprocess.run([sys.executable, "-m", "prahv_jax.cli", *argv, "--out", str(there)], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    _assert_datasets_bitwise_equal(_load(here), _load(there))


# --- provenance -----------------------------------------------------------------------------------------


def test_sweep_netcdf_and_mat_record_version_inputs_and_settings(tmp_path):
    import scipy.io

    nc, mat = tmp_path / "db.nc", tmp_path / "db.mat"
    r = run_cli([*PANEL_SWEEP, "--x-cg", "0.65", "--cp-model", "modified-newtonian", "--out", nc, "--mat", mat])
    assert r.rc == 0, r
    ds = _load(nc)
    attrs = ds.attrs
    assert attrs["prahv_jax_version"] == __version__
    inputs = json.loads(attrs["creation_inputs_json"])
    assert inputs["model"] == "panel" and inputs["resolution"] == "coarse" and inputs["x_cg"] == 0.65
    assert inputs["cp_model"] == "modified-newtonian" and inputs["precision"] == "float64"
    for key in ("S_ref_m2", "L_ref_m", "x_cg", "pressure_model", "resolution", "triangles", "geometry_json"):
        assert key in attrs, key
    assert attrs["pressure_model"] == "modified-newtonian"
    assert json.loads(attrs["geometry_json"])["n"] == 0.75
    # the breakpoints themselves are the coordinates
    np.testing.assert_array_equal(ds["mach"], [5.0, 10.0])
    np.testing.assert_array_equal(ds["alpha_deg"], [-2.0, 0.0, 2.0])
    info = scipy.io.loadmat(mat, simplify_cells=True)["info"]
    assert info["prahv_jax_version"] == __version__
    assert json.loads(info["creation_inputs_json"]) == inputs
    assert info["pressure_model"] == "modified-newtonian"


def test_paper_sweep_records_its_model(tmp_path):
    nc = tmp_path / "paper.nc"
    r = run_cli(["sweep", "--json", "--model", "paper", "--grid", "coarse", "--mach", "2,3", "--no-progress", "--out", nc])
    assert r.rc == 0, r
    attrs = _load(nc).attrs
    assert attrs["model"] == "paper" and attrs["prahv_jax_version"] == __version__
    assert json.loads(attrs["creation_inputs_json"])["grid"] == "coarse"


@pytest.mark.parametrize("suffix", [".stl", ".obj"])
def test_mesh_file_records_version_and_inputs(tmp_path, suffix):
    out = tmp_path / f"m{suffix}"
    r = run_cli(["mesh", "--json", "--resolution", "coarse", "--exponent", "0.7", "--elevator-deg", "5", "--out", out])
    assert r.rc == 0, r
    head = out.read_bytes()[:80].decode("ascii", errors="replace")
    assert f"prahv_jax {__version__}" in head
    meta = json.loads((tmp_path / f"m{suffix}.json").read_text())
    assert meta["prahv_jax_version"] == __version__
    assert meta["inputs"] == {"exponent": 0.7, "resolution": "coarse", "elevator_deg": 5.0}
    assert meta["geometry"]["n"] == 0.7 and meta["triangles"] == r.raw["n_triangles"]
    # the stamped file still loads as a closed mesh
    from prahv_jax import load_mesh

    assert load_mesh(out).vertices.shape[0] > 0


def test_mesh_sidecar_is_not_overwritten_without_force(tmp_path):
    out = tmp_path / "m.stl"
    (tmp_path / "m.stl.json").write_text("keep")
    r = run_cli(["mesh", "--json", "--resolution", "coarse", "--out", out])
    assert r.rc == 2 and "--force" in r.err, r
    assert not out.exists() and (tmp_path / "m.stl.json").read_text() == "keep"


def test_glide_netcdf_records_version_and_settings(tmp_path):
    """The glide NetCDF attributes, from a stand-in solution (a real solve is too slow here)."""
    from prahv_jax import paper_model
    from prahv_jax._trajectory._io import save_trajectory
    from prahv_jax._trajectory._problem import glide_problem
    from prahv_jax._trajectory._transcription import Transcription

    problem = glide_problem(paper_model(), "B(30,10-5,5)", mass_kg=950.0, q_max_w_m2=3e6)
    tr = Transcription(problem, n_segments=3, intervals_per_segment=2, steps_per_interval=2)
    keys = ["time", "altitude", "speed", "flight_path_angle", "alpha", "elevator", "heating", "path", "range"]
    traj = {k: np.linspace(0.0, 1.0, 5) for k in keys}
    traj.update(alpha_nodes=np.zeros(7), alpha_node_time=np.linspace(0.0, 1.0, 7))
    sol = types.SimpleNamespace(trajectory=traj, resim=None, transcription=tr, converged=True, final_time=1.0,
                                path_length=1.0, range=1.0, peak_heating=1.0, max_constraint_violation=0.0, iterations=3)
    path = tmp_path / "glide.nc"
    save_trajectory(sol, path, inputs={"command": "prahv glide", "case": "B(30,10-5,5)"})
    attrs = _load(path).attrs
    assert attrs["prahv_jax_version"] == __version__
    assert attrs["case"] == "B(30,10-5,5)" and attrs["q_max_w_m2"] == 3e6
    settings = json.loads(attrs["creation_settings_json"])
    assert settings["mass_kg"] == 950.0 and settings["n_segments"] == 3 and settings["aero_model"] == "PolynomialAeroModel"
    assert json.loads(attrs["creation_inputs_json"])["command"] == "prahv glide"
