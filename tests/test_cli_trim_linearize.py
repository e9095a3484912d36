"""``prahv trim`` and ``prahv linearize``: exit codes 0/1/2, JSON keys, values."""

from __future__ import annotations

import json

import numpy as np
import pytest

from prahv_jax.cli import main
from tests.helpers import assert_allclose


def _run(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_trim_json(capsys):
    rc, out, _ = _run(capsys, "trim", "--model", "paper", "--mach", "10", "--altitude-km", "30", "--alpha-deg", "1", "--json")
    assert rc == 0
    res = json.loads(out)
    assert {"elevator_deg", "cm_residual", "dcm_dcl"} <= set(res)
    assert_allclose(res["elevator_deg"], 7.583420763, rtol=1e-9)
    assert abs(res["cm_residual"]) < 1e-12


@pytest.mark.parametrize(
    "argv, rc_expected, message",
    [
        (["--mach", "10", "--altitude-km", "30", "--alpha-deg", "9"], 1, "no pitch trim inside the elevator range"),
        (["--mach", "10", "--altitude-km", "30", "--alpha-deg", "1", "--elevator-limit-deg", "5"], 1, "[-5, 5] deg"),
        (["--mach", "25", "--altitude-km", "30", "--alpha-deg", "1"], 2, "--mach = 25 is outside the valid range"),
        (["--mach", "10", "--altitude-km", "30", "--alpha-deg", "12"], 2, "--alpha-deg = 12 deg is outside"),
        (["--mach", "10", "--altitude-km", "30"], 2, "--alpha-deg"),
        (["--mach", "ten", "--altitude-km", "30", "--alpha-deg", "1"], 2, "expected a number"),
        (["--mach", "10", "--altitude-km", "30", "--alpha-deg", "1", "--elevator-limit-deg", "-3"], 2, "elevator-limit"),
    ],
)
def test_trim_exit_codes(capsys, argv, rc_expected, message):
    rc, out, err = _run(capsys, "trim", *argv, "--json")
    assert rc == rc_expected
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_linearize_json_paper_convention(capsys):
    rc, out, _ = _run(capsys, "linearize", "--model", "paper", "--mass-kg", "2900", "--inertia-kg-m2", "1e7", "--mach", "10",
                      "--altitude-km", "30", "--alpha-deg", "1", "--units", "paper", "--json")
    assert rc == 0
    res = json.loads(out)
    assert {"x0", "u0", "A", "B", "poles_real", "poles_imag", "state_names"} <= set(res)
    assert res["state_names"] == ["h", "v", "gamma", "alpha", "q"]
    a, b = np.array(res["A"]), np.array(res["B"])
    assert a.shape == (5, 5) and b.shape == (5, 1)
    assert_allclose(res["x0"][3], 1.0, rtol=1e-12)  # alpha in degrees
    assert_allclose(res["u0"][0], 7.583420763, rtol=1e-9)
    assert_allclose(a[2, 3], 3.496e-4, rtol=0.02)  # Eq. 12 entry that agrees
    assert sorted(np.round(res["poles_real"], 3)) == sorted(np.round(np.linalg.eigvals(a).real, 3))


def test_linearize_defaults_si_and_refusals(capsys):
    rc, out, _ = _run(capsys, "linearize", "--json")
    assert rc == 0 and json.loads(out)["units"] == "si"
    for argv, msg in ((["--mass-kg", "0"], "--mass-kg must be a finite positive"),
                      (["--inertia-kg-m2", "-1"], "--inertia-kg-m2 must be"),
                      (["--units", "furlong"], "invalid choice"),
                      (["--gamma-deg", "95"], "--gamma-deg")):
        rc, _, err = _run(capsys, "linearize", *argv)
        assert rc == 2 and msg in err
    rc, _, err = _run(capsys, "linearize", "--alpha-deg", "9")
    assert rc == 1 and "no pitch trim" in err
