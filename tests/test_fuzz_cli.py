"""Fuzz the ``prahv`` CLI and the public API with random and adversarial inputs (issue 10).

Every call must end in one of three ways:

* exit 0 and (with ``--json``) one JSON object whose every number is finite;
* exit 2 (usage / input error) or exit 1 (a valid request that failed) with exactly one line on
  stderr that is neither a traceback nor the dispatcher's last-resort "internal error" line;
* for the public API: a finite result or a `PrahvError`, never another exception type.

The CLI runs in-process (``prahv_jax.cli.main``) so JAX compilations are reused between examples;
two subprocess checks exercise the real console script. Subcommands too slow to fuzz (glide,
reproduce, design) are checked only on argument-validation paths, which must fail fast.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prahv_jax import cli

# PRAHV_FUZZ_SCALE=10 multiplies the example counts for a deeper local run (CI uses 1)
_SCALE = max(1, int(os.environ.get("PRAHV_FUZZ_SCALE", "1")))
FUZZ = settings(max_examples=12 * _SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
FUZZ_FEW = settings(max_examples=6 * _SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


# --- running the CLI ----------------------------------------------------------------------------


def _non_finite_paths(obj, path="result"):
    """Paths of every non-finite number inside a (nested) CLI result."""
    bad = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            bad += _non_finite_paths(v, f"{path}.{k}")
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            bad += _non_finite_paths(v, f"{path}[{i}]")
    elif isinstance(obj, bool) or obj is None or isinstance(obj, str) or hasattr(obj, "__fspath__"):
        pass
    else:
        try:
            arr = np.asarray(obj, dtype=float)
        except (TypeError, ValueError):
            return bad
        if not np.all(np.isfinite(arr)):
            bad.append(path)
    return bad


class CliRun:
    """Outcome of one in-process CLI call."""

    def __init__(self, argv, rc, out, err, raw):
        self.argv, self.rc, self.out, self.err, self.raw = argv, rc, out, err, raw

    def __repr__(self):
        return f"prahv {' '.join(self.argv)} -> {self.rc}\nstdout: {self.out[-500:]}\nstderr: {self.err[-1500:]}"


def run_cli(argv: list[str]) -> CliRun:
    """Call ``prahv_jax.cli.main(argv)`` capturing stdout/stderr and the raw result dict."""
    raw = []
    original = cli._to_jsonable
    depth = [0]

    def spy(obj):
        if depth[0] == 0:
            raw.append(obj)
        depth[0] += 1
        try:
            return original(obj)
        finally:
            depth[0] -= 1

    out, err = io.StringIO(), io.StringIO()
    with mock.patch.object(cli, "_to_jsonable", spy), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main([str(a) for a in argv])
    return CliRun(list(map(str, argv)), rc, out.getvalue(), err.getvalue(), raw[0] if raw else None)


def assert_clean(r: CliRun) -> None:
    """The contract every CLI call must keep (see the module docstring)."""
    assert r.rc in (0, 1, 2), r
    assert "Traceback" not in r.err, r
    if r.rc == 0:
        if "--json" in r.argv and r.raw is not None:
            json.loads(r.out)  # one JSON object
            assert not _non_finite_paths(r.raw), (r, _non_finite_paths(r.raw))
    else:
        lines = [ln for ln in r.err.splitlines() if ln.strip()]
        assert len(lines) == 1, r
        assert lines[0].startswith("prahv"), r
        assert "internal error" not in lines[0], r


# --- adversarial values -------------------------------------------------------------------------

ADVERSARIAL = st.sampled_from(
    ["nan", "NaN", "inf", "-inf", "1e308", "-1e308", "1e-320", "0", "-0", "-1", "abc", "", " ", "1,2", "0x10", "1e", "--", "90", "-90"]
)


def number(lo: float, hi: float):
    """Text of a number: mostly inside [lo, hi], sometimes a little outside, sometimes adversarial."""
    span = hi - lo
    inside = st.floats(lo, hi, allow_nan=False).map(lambda x: f"{x:.6g}")
    near = st.floats(lo - 0.5 * span, hi + 0.5 * span, allow_nan=False).map(lambda x: f"{x:.6g}")
    wild = st.floats(allow_nan=True, allow_infinity=True).map(repr)
    return st.one_of(inside, inside, near, ADVERSARIAL, wild)


def option(flag: str, values, *, p_omit: bool = True):
    """``[flag, value]`` or (sometimes) nothing."""
    pair = values.map(lambda v: [flag, v])
    return st.one_of(st.just([]), pair) if p_omit else pair


def flat(parts):
    return [a for part in parts for a in part]


# --- heating, trim, linearize -------------------------------------------------------------------


@FUZZ
@given(
    st.tuples(
        option("--altitude-km", number(0.0, 86.0), p_omit=False),
        option("--mach", number(0.0, 30.0), p_omit=False),
        option("--nose-radius-m", number(1e-3, 1.0)),
    )
)
def test_fuzz_heating(parts):
    r = run_cli(["heating", "--json", *flat(parts)])
    assert_clean(r)
    if r.rc == 0:
        assert r.raw["heating_w_m2"] >= 0.0 and r.raw["sutton_graves_w_m2"] >= 0.0


MODELS = st.sampled_from(["paper", "paper", "fit", "panell", "PAPER", ""])


@FUZZ
@given(
    st.tuples(
        option("--model", MODELS),
        option("--mach", number(2.0, 20.0), p_omit=False),
        option("--altitude-km", number(0.0, 80.0), p_omit=False),
        option("--alpha-deg", number(-10.0, 10.0), p_omit=False),
        option("--elevator-limit-deg", number(0.0, 30.0)),
    )
)
def test_fuzz_trim(parts):
    r = run_cli(["trim", "--json", *flat(parts)])
    assert_clean(r)
    if r.rc == 0:
        assert abs(r.raw["cm_residual"]) < 1e-8
        argv = r.argv
        limit = float(argv[argv.index("--elevator-limit-deg") + 1]) if "--elevator-limit-deg" in argv else 20.0
        assert abs(r.raw["elevator_deg"]) <= limit + 1e-9


@FUZZ
@given(
    st.tuples(
        option("--mach", number(2.0, 20.0)),
        option("--altitude-km", number(0.0, 80.0)),
        option("--alpha-deg", number(-10.0, 10.0)),
        option("--mass-kg", st.one_of(number(100.0, 1e4), st.sampled_from(["1e-300", "1e300", "1e-9", "1e12"]))),
        option("--inertia-kg-m2", st.one_of(number(1e5, 1e8), st.sampled_from(["1e-300", "1e300", "1e-9", "1e20"]))),
        option("--gamma-deg", number(-89.0, 89.0)),
        option("--units", st.sampled_from(["si", "paper", "deg", "rad", "SI"])),
    )
)
def test_fuzz_linearize(parts):
    r = run_cli(["linearize", "--json", *flat(parts)])
    assert_clean(r)
    if r.rc == 0:
        assert np.all(np.isfinite(r.raw["A"])) and np.all(np.isfinite(r.raw["B"]))


# --- aero, atmosphere ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def mesh_files(tmp_path_factory):
    """A good closed STL and broken ones (truncated, empty, open, inverted), plus a foreign file."""
    import trimesh

    work = tmp_path_factory.mktemp("meshes")
    sphere = trimesh.creation.icosphere(subdivisions=2)
    files = {"sphere": work / "sphere.stl"}
    data = sphere.export(file_type="stl")
    files["sphere"].write_bytes(data)
    files["truncated"] = work / "truncated.stl"
    files["truncated"].write_bytes(data[: len(data) - 101])
    files["empty"] = work / "empty.stl"
    files["empty"].write_bytes(b"")
    box = trimesh.creation.box()
    files["open"] = work / "open.stl"
    files["open"].write_bytes(trimesh.Trimesh(box.vertices, box.faces[:-1], process=False).export(file_type="stl"))
    files["inverted"] = work / "inverted.stl"
    files["inverted"].write_bytes(trimesh.Trimesh(box.vertices, box.faces[:, ::-1], process=False).export(file_type="stl"))
    files["foreign"] = work / "foreign.nc"
    files["foreign"].write_bytes(b"CDF\x01garbage")
    files["missing"] = work / "missing.stl"
    return files


@FUZZ_FEW
@given(
    st.tuples(
        option("--mach", number(1.5, 30.0), p_omit=False),
        option("--alpha-deg", number(-89.0, 89.0), p_omit=False),
        option("--altitude-km", number(0.0, 86.0), p_omit=False),
        option("--elevator-deg", number(-45.0, 45.0)),
        option("--xcg", number(0.0, 1.0)),
        option("--zcg-m", number(-1.0, 1.0)),
        option("--s-ref-m2", number(0.1, 2.0)),
        option("--l-ref-m", number(1.0, 10.0)),
        option("--cp-model", st.sampled_from(["dahlem-buck", "newtonian", "modified-newtonian", "tangent-cone", "x"])),
    ),
    st.sampled_from([None, None, None, "sphere", "truncated", "empty", "open", "inverted", "foreign", "missing"]),
)
def test_fuzz_aero(mesh_files, parts, mesh):
    args = [x for a, b in zip(flat(parts)[::2], flat(parts)[1::2]) for x in ([f"{a}={b}"] if b.startswith("-") and b != "--" else [a, b])]
    extra = ["--mesh", mesh_files[mesh]] if mesh else []
    r = run_cli(["aero", "--json", "--resolution", "coarse", *args, *extra])
    assert_clean(r)
    if mesh not in (None, "sphere"):
        assert r.rc == 2, r
    if r.rc == 0:
        assert r.raw["CD"] > 0.0


@FUZZ
@given(number(0.0, 86.0))
def test_fuzz_atmosphere(altitude):
    flag = f"--altitude-km={altitude}" if altitude != "--" else "--altitude-km=--x"  # see the xfail below
    r = run_cli(["atmosphere", "--json", flag])
    assert_clean(r)
    if r.rc == 0:
        assert r.raw["density_kg_m3"] > 0.0 and r.raw["temperature_K"] > 0.0



def test_option_value_double_dash_is_an_input_error():
    r = run_cli(["atmosphere", "--json", "--altitude-km=--"])
    assert_clean(r)
    assert r.rc == 2


# --- mesh ---------------------------------------------------------------------------------------


@FUZZ_FEW
@given(
    st.tuples(
        option("--exponent", number(0.55, 1.0)),
        option("--elevator-deg", number(-30.0, 30.0)),
        option("--out", st.sampled_from(["m.stl", "m.obj", "m.txt", "m", ".stl", "sub/dir/m.stl"])),
        option("--plot", st.sampled_from(["p.jpg", "p"])),  # bad plot names only: fail fast, no drawing
    ),
    st.booleans(),
)
def test_fuzz_mesh(tmp_path_factory, parts, force):
    work = tmp_path_factory.mktemp("mesh")
    args = flat(parts)
    args = [str(work / a) if i > 0 and args[i - 1] in ("--out", "--plot") else a for i, a in enumerate(args)]
    r = run_cli(["mesh", "--json", "--resolution", "coarse", *args, *(["--force"] if force else [])])
    assert_clean(r)
    if r.rc == 0:
        assert r.raw["watertight"] and r.raw["finite"]
        assert r.raw["volume_m3"] > 0.0


# --- sweep (paper model only: fast) and fit ------------------------------------------------------


def range_text(lo: float, hi: float):
    """A breakpoint list: ``a:b:s``, ``v1,v2``, or something malformed."""
    vals = st.floats(lo - 2.0, hi + 2.0, allow_nan=False).map(lambda x: f"{x:.3g}")
    triple = st.tuples(vals, vals, st.sampled_from(["1", "5", "0", "-1", "0.0000001", "nan"])).map(":".join)
    listed = st.lists(vals, min_size=1, max_size=3).map(",".join)
    junk = st.sampled_from(["", ",", "1:2", "1:2:3:4", "a,b", "nan", "inf", "1e400"])
    return st.one_of(triple, listed, listed, junk)


@FUZZ_FEW
@given(
    st.tuples(
        option("--mach", range_text(2.0, 20.0), p_omit=False),
        option("--alpha-deg", st.sampled_from(["0", "-5,5", "=-20", "-10:10:10"]).map(lambda s: s.lstrip("="))),
        option("--altitude-km", range_text(0.0, 80.0)),
        option("--x-cg", st.sampled_from(["0.7", "0.6", "nan", "2"])),
        option("--chunk-size", st.sampled_from(["1", "0", "-3", "x", "2.5"])),
    )
)
def test_fuzz_sweep_paper(tmp_path_factory, parts):
    work = tmp_path_factory.mktemp("sweep")
    args = flat(parts)
    # a negative first value must be glued to its flag or argparse reads it as an option
    args = [x for a, b in zip(args[::2], args[1::2]) for x in ([f"{a}={b}"] if b.startswith("-") and b != "--" else [a, b])]
    out = work / "db.nc"
    r = run_cli(["sweep", "--json", "--model", "paper", "--grid", "coarse", "--alpha-deg", "0", "--elevator-deg", "0",
                 "--altitude-km", "30", "--no-progress", "--out", out, *args])
    assert_clean(r)
    if r.rc == 0:
        assert out.is_file()
        assert not Path(str(out) + ".partial").exists()
    else:
        assert not out.exists()


@pytest.fixture(scope="module")
def database_files(tmp_path_factory):
    """A valid small paper-model database plus broken and foreign files."""
    import xarray as xr

    work = tmp_path_factory.mktemp("dbs")
    good = work / "good.nc"
    r = run_cli(["sweep", "--json", "--model", "paper", "--grid", "coarse", "--no-progress", "--out", good])
    assert r.rc == 0, r
    data = good.read_bytes()
    files = {"good": good}
    files["truncated"] = work / "truncated.nc"
    files["truncated"].write_bytes(data[: len(data) // 2])
    files["empty"] = work / "empty.nc"
    files["empty"].write_bytes(b"")
    files["text"] = work / "text.nc"
    files["text"].write_text("CDF this is not a netcdf file\n")
    files["foreign"] = work / "foreign.nc"
    xr.Dataset({"temperature": ("x", np.arange(3.0))}).to_netcdf(files["foreign"], engine="h5netcdf")
    ds = xr.open_dataset(good, engine="h5netcdf").load()
    files["incomplete"] = work / "incomplete.nc"
    ds.drop_vars("Cm").to_netcdf(files["incomplete"], engine="h5netcdf")
    ds.close()
    files["folder"] = work
    files["missing"] = work / "missing.nc"
    return files


@FUZZ
@given(
    st.sampled_from(["good", "truncated", "empty", "text", "foreign", "incomplete", "folder", "missing"]),
    option("--basis", st.sampled_from(["paper", "auto", "cubic"])),
    option("--folds", st.sampled_from(["2", "5", "1", "0", "21", "-1", "x", "1e9"])),
)
def test_fuzz_fit(database_files, which, basis, folds):
    r = run_cli(["fit", "--json", "--database", database_files[which], *basis, *folds])
    assert_clean(r)
    if which != "good":
        assert r.rc == 2, r
    elif r.rc == 0:
        for name in ("CL", "CD", "Cm"):
            assert 0.0 <= r.raw[name]["r2"] <= 1.0


# --- every subcommand: adversarial values in every numeric option --------------------------------

SLOW = {"glide", "reproduce", "design"}


def _subparsers():
    parser = cli.build_parser()
    action = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    return action.choices


def test_every_subcommand_has_help_and_bad_flag_exit_2():
    for name in sorted(_subparsers()):
        r = run_cli([name, "--no-such-flag"])
        assert r.rc == 2, r
        assert_clean(r)
        h = run_cli([name, "--help"])
        assert h.rc == 0 and "usage" in h.out, h


@pytest.mark.parametrize("bad", ["nan", "inf", "-1e308", "abc"])
def test_numeric_options_refuse_non_numbers_fast(bad, tmp_path):
    """Each numeric option of each subcommand, given a non-finite or non-numeric value, fails in < 30 s."""
    for name, sub in sorted(_subparsers().items()):
        for action in sub._actions:
            if not action.option_strings or action.nargs == 0 or action.choices is not None:
                continue
            if getattr(action.type, "__name__", "") not in ("finite_float", "float", "int"):
                continue
            if bad == "-1e308" and action.type is int:
                continue
            flag = action.option_strings[-1]
            # required options get a harmless placeholder; outputs go to a fresh folder
            argv = [name, "--json", f"{flag}={bad}"]
            for other in sub._actions:
                if other.required and other.option_strings and other is not action:
                    argv += [other.option_strings[-1], _placeholder(other, tmp_path)]
            t0 = time.perf_counter()
            r = run_cli(argv)
            assert_clean(r)
            if bad in ("nan", "inf", "abc"):
                assert r.rc == 2, r
            elif name in SLOW:
                assert r.rc == 2, r
            assert time.perf_counter() - t0 < 30.0, r


def _placeholder(action, tmp_path):
    flag = action.option_strings[-1]
    if "out" in flag:
        return str(tmp_path / f"out_{len(list(tmp_path.iterdir()))}.nc")
    if "database" in flag or "mesh" in flag or "file" in flag:
        return str(tmp_path / "missing.nc")
    if "case" in flag:
        return "B(30,10-5,5)"
    return "10"


# --- glide / design / reproduce: argument validation only -----------------------------------------


@pytest.mark.parametrize(
    "argv",
    [
        ["--case", "no-such-case"],
        ["--case", "B(30,10-5,12)"],  # final Mach above the Mach 10 bound
        ["--case", "B(70,10-5,5)"],  # start above the 60 km ceiling
        ["--case", "B(30,10-5,5)", "--nodes", "0"],
        ["--case", "B(30,10-5,5)", "--segments", "-3"],
        ["--case", "B(30,10-5,5)", "--steps", "0"],
        ["--case", "B(30,10-5,5)", "--qmax-w-m2", "-1"],
        ["--case", "B(30,10-5,5)", "--qmax-w-m2", "nan"],
        ["--case", "B(30,10-5,5)", "--mass-kg", "0"],
        ["--case", "B(30,10-5,5)", "--s-ref-m2", "-1"],
        ["--case", "B(30,10-5,5)", "--elevator-limit-deg", "0"],
        ["--case", "B(30,10-5,5)", "--plot", "{tmp}/g.jpg"],
        ["--case", "B(30,10-5,5)", "--out", "{tmp}/g.txt"],  # was only refused after the solve
        ["--case", "B(30,10-5,5)", "--model", "nope"],
    ],
)
def test_glide_bad_arguments_fail_fast(argv, tmp_path):
    if "glide" not in _subparsers():
        pytest.skip("prahv glide not available yet")
    t0 = time.perf_counter()
    r = run_cli(["glide", "--json", *[a.replace("{tmp}", str(tmp_path)) for a in argv]])
    assert_clean(r)
    assert r.rc == 2, r
    assert time.perf_counter() - t0 < 30.0


@pytest.mark.parametrize(
    "argv",
    [
        ["design", "nose-exponent", "--mach", "1"],
        ["design", "nose-exponent", "--altitude-km", "100"],
        ["design", "nose-exponent", "--initial", "0.3"],
        ["design", "nose-exponent", "--plot", "x.jpg"],
        ["design", "calibrate", "--max-iterations", "0"],
        ["design", "glide", "--stations", "1"],
        ["design", "glide", "--stability-bound", "nan"],
        ["design", "glide", "--plot", "{tmp}/file/x.png"],
        ["reproduce", "--out", "{tmp}/new", "--stages", "foo"],
        ["reproduce", "--out", "{tmp}/file"],
        ["reproduce", "--out", "{tmp}/file/sub", "--stages", "mesh"],
        ["reproduce", "--out", "{tmp}"],  # not empty
    ],
)
def test_design_and_reproduce_bad_arguments_fail_fast(argv, tmp_path):
    names = _subparsers()
    if argv[0] not in names:
        pytest.skip(f"prahv {argv[0]} not available yet")
    (tmp_path / "file").write_text("x")
    t0 = time.perf_counter()
    r = run_cli([*[a.replace("{tmp}", str(tmp_path)) for a in argv], "--json"])
    assert_clean(r)
    assert r.rc == 2, r
    assert time.perf_counter() - t0 < 30.0


# --- outputs are never overwritten without --force -----------------------------------------------


def test_existing_outputs_need_force(tmp_path):
    """mesh (STL, OBJ), sweep (NetCDF, .mat) and heating (PNG) refuse an existing file and keep it intact."""
    sentinel = b"precious"
    cases = [
        ("m.stl", ["mesh", "--json", "--resolution", "coarse", "--out"]),
        ("m.obj", ["mesh", "--json", "--resolution", "coarse", "--out"]),
        ("s.nc", ["sweep", "--json", "--model", "paper", "--grid", "coarse", "--mach", "2,3", "--no-progress", "--out"]),
        ("h.png", ["heating", "--json", "--mach", "10", "--altitude-km", "30", "--plot"]),
    ]
    for fname, argv in cases:
        target = tmp_path / fname
        target.write_bytes(sentinel)
        r = run_cli([*argv, target])
        assert r.rc == 2 and "--force" in r.err, r
        assert target.read_bytes() == sentinel
        r = run_cli([*argv, target, "--force"])
        assert r.rc == 0, r
        assert target.read_bytes() != sentinel
    mat = tmp_path / "s.mat"
    mat.write_bytes(sentinel)
    r = run_cli(["sweep", "--json", "--model", "paper", "--grid", "coarse", "--mach", "2,3", "--no-progress",
                 "--out", tmp_path / "new.nc", "--mat", mat])
    assert r.rc == 2 and mat.read_bytes() == sentinel, r
    assert not (tmp_path / "new.nc").exists(), "the refused sweep must not leave a NetCDF behind"
    leftovers = [p.name for p in tmp_path.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp" + p.suffix)]
    assert not leftovers


def test_unwritable_output_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run_cli(["mesh", "--json", "--resolution", "coarse", "--out", blocker / "m.stl"])
    assert r.rc in (1, 2), r
    assert_clean(r)


@pytest.mark.parametrize(
    "argv",
    [
        ["heating", "--mach", "10", "--altitude-km", "30", "--plot", "{f}/x.png"],
        ["mesh", "--resolution", "coarse", "--plot", "{f}/x.png"],
        ["mesh", "--resolution", "coarse", "--out", "{d}"],
        ["aero", "--mach", "10", "--alpha-deg", "1", "--altitude-km", "30", "--resolution", "coarse", "--plot-cp", "{f}/x.png"],
        ["sweep", "--model", "paper", "--grid", "coarse", "--no-progress", "--out", "{f}/x.nc"],
        ["sweep", "--model", "paper", "--grid", "coarse", "--no-progress", "--out", "{d}/ok.nc", "--mat", "{f}/x.mat"],
        ["fit", "--database", "{d}/missing.nc", "--plot", "{f}"],
        ["glide", "--out", "{f}/x.nc"],
    ],
    ids=["heating", "mesh-plot", "mesh-out-folder", "aero", "sweep", "sweep-mat", "fit", "glide"],
)
def test_outputs_that_cannot_be_written_fail_fast(argv, tmp_path):
    (tmp_path / "file").write_text("x")
    subs = {"{f}": str(tmp_path / "file"), "{d}": str(tmp_path)}
    argv = [subs.get(a[:3], "") + a[3:] if a[:3] in subs else a for a in argv]
    t0 = time.perf_counter()
    r = run_cli([*argv, "--json"])
    assert_clean(r)
    assert r.rc == 2, r
    assert time.perf_counter() - t0 < 30.0, r
    assert not (tmp_path / "ok.nc").exists()


def test_huge_breakpoint_count_is_refused(tmp_path):
    r = run_cli(["sweep", "--json", "--model", "paper", "--mach", "2:20:1e-12", "--out", tmp_path / "x.nc"])
    assert r.rc == 2, r
    assert_clean(r)


# --- meshes: broken STL files through the public loader --------------------------------------------


def _stl_text(triangles):
    lines = ["solid t"]
    for tri in triangles:
        lines += ["facet normal 0 0 0", " outer loop", *[f"  vertex {x:.9g} {y:.9g} {z:.9g}" for x, y, z in tri], " endloop", "endfacet"]
    return "\n".join(lines + ["endsolid t"]) + "\n"


def _tetra():
    v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]  # outward
    return [v[list(f)] for f in faces]


@pytest.mark.parametrize("kind", ["empty", "garbage", "truncated_binary", "open", "inverted", "degenerate", "nan"])
def test_broken_stl_is_refused(kind, tmp_path):
    from prahv_jax import PrahvInputError, load_mesh

    path = tmp_path / f"{kind}.stl"
    tris = _tetra()
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "garbage":
        path.write_bytes(os.urandom(300))
    elif kind == "truncated_binary":
        import trimesh

        good = trimesh.creation.icosphere(subdivisions=1)
        data = good.export(file_type="stl")
        path.write_bytes(data[: len(data) - 70])
    elif kind == "open":
        path.write_text(_stl_text(tris[:3]))
    elif kind == "inverted":
        path.write_text(_stl_text([t[::-1] for t in tris]))
    elif kind == "degenerate":
        flat_tris = [t * np.array([1.0, 1.0, 0.0]) for t in tris]
        path.write_text(_stl_text(flat_tris))
    elif kind == "nan":
        bad = [t.copy() for t in tris]
        bad[0][0, 0] = np.nan
        path.write_text(_stl_text(bad))
    with pytest.raises(PrahvInputError) as info:
        load_mesh(path)
    assert "\n" not in str(info.value)


def test_good_stl_round_trip(tmp_path):
    from prahv_jax import load_mesh

    path = tmp_path / "ok.stl"
    path.write_text(_stl_text(_tetra()))
    mesh = load_mesh(path)
    assert np.all(np.isfinite(np.asarray(mesh.vertices)))


# --- public API ------------------------------------------------------------------------------------

FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-100.0, 100.0), st.sampled_from([0.0, -0.0, 1e-300, 1e300]))
WRONG_TYPES = st.one_of(st.text(max_size=4), st.none(), st.just([1.0, "a"]), st.just({"mach": 10}))


def _finite_tree(tree) -> bool:
    import jax

    return all(np.all(np.isfinite(np.asarray(x, dtype=float))) for x in jax.tree_util.tree_leaves(tree))


def _api_ok_or_prahv_error(fn):
    from prahv_jax import PrahvError

    try:
        result = fn()
    except PrahvError as exc:
        assert "\n" not in str(exc) and str(exc)
        return None
    assert _finite_tree(result), result
    return result


@FUZZ
@given(st.floats(allow_nan=True, allow_infinity=True) | st.floats(0.0, 25.0) | WRONG_TYPES, FLOATS, FLOATS | st.floats(0.0, 90e3))
def test_fuzz_api_pitch_trim(mach, alpha, altitude):
    from prahv_jax import paper_model
    from prahv_jax._trim import pitch_trim

    _api_ok_or_prahv_error(lambda: pitch_trim(paper_model(), mach, alpha, altitude))


@FUZZ
@given(FLOATS | WRONG_TYPES, FLOATS, FLOATS)
def test_fuzz_api_vehicle_and_heating(mass, inertia, radius):
    import jax.numpy as jnp

    from prahv_jax import PrahvError, Vehicle, longitudinal_dynamics, paper_model, sutton_graves_heating_rate

    def dyn():
        veh = Vehicle(aero=paper_model(), mass=mass, inertia=inertia)
        return longitudinal_dynamics(jnp.array([30e3, 3000.0, 0.0, 0.02, 0.0]), 0.1, veh)

    try:
        result = dyn()
    except PrahvError as exc:
        assert "\n" not in str(exc) and str(exc)
    else:  # valid mass properties; within physical magnitudes the derivative must be finite
        if 1e-6 <= mass <= 1e12 and 1e-6 <= inertia <= 1e20:
            assert _finite_tree(result), (mass, inertia, result)
    _api_ok_or_prahv_error(lambda: sutton_graves_heating_rate(30e3, 3000.0, nose_radius=radius))


@FUZZ
@given(FLOATS | WRONG_TYPES, st.sampled_from(["coarse", "nope"]))
def test_fuzz_api_build_mesh(elevator, resolution):
    from prahv_jax import GeometryParams, build_mesh

    _api_ok_or_prahv_error(lambda: build_mesh(GeometryParams(), elevator, resolution=resolution))


@FUZZ
@given(st.lists(FLOATS, max_size=3), st.sampled_from(["paper", "coarse", "bogus"]))
def test_fuzz_api_make_grid(mach, base):
    from prahv_jax import make_grid

    _api_ok_or_prahv_error(lambda: make_grid(base=base, mach=mach or None).mach)


def test_api_names_refused_clearly():
    from prahv_jax import PrahvInputError, aero_model_by_name, grid_by_name, pressure_model_from_name

    for fn in (aero_model_by_name, grid_by_name, pressure_model_from_name):
        with pytest.raises(PrahvInputError, match="valid"):
            fn("no-such-name")


# --- the real console script -----------------------------------------------------------------------


def _console(*args, timeout=180):
    exe = shutil.which("prahv")
    cmd = [exe] if exe else [sys.executable, "-m", "prahv_jax.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=timeout)


def test_console_script_bad_input_exit_2_one_line():
    p = _console("trim", "--mach", "1", "--altitude-km", "30", "--alpha-deg", "1")
    assert p.returncode == 2, p
    assert p.stderr.strip().count("\n") == 0 and "Traceback" not in p.stderr, p
    assert "--mach" in p.stderr and "[2, 20]" in p.stderr


def test_console_script_failure_exit_1():
    p = _console("trim", "--mach", "10", "--altitude-km", "30", "--alpha-deg", "1", "--elevator-limit-deg", "1")
    assert p.returncode == 1, p
    assert p.stderr.startswith("prahv: failed:") and p.stderr.strip().count("\n") == 0, p


def test_debug_flag_shows_the_exception():
    from prahv_jax import PrahvFailure, PrahvInputError

    with pytest.raises(PrahvFailure):
        cli.main(["--debug", "trim", "--mach", "10", "--altitude-km", "30", "--alpha-deg", "1", "--elevator-limit-deg", "1"])
    with pytest.raises(PrahvInputError):
        cli.main(["--debug", "trim", "--mach", "1", "--altitude-km", "30", "--alpha-deg", "1"])
