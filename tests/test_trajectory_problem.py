"""Glide problem definition: case names, boundary values, validation."""

from __future__ import annotations

import pytest

from prahv_jax import PrahvInputError, US1976, paper_model, units
from prahv_jax._trajectory._problem import TABLE3_CASES, glide_problem, parse_case
from tests.helpers import assert_allclose


def test_table3_case_values():
    b = parse_case("B(30,10-5,5)")
    # US76 published speed of sound at 30 km is 301.71 m/s (REFERENCES.md)
    assert_allclose(b.h0, 30e3)
    assert_allclose(b.v0, 10 * 301.71, rtol=2e-5)
    assert_allclose(b.hf, 5e3)
    assert_allclose(b.vf, 5 * float(US1976()(5e3).speed_of_sound))


@pytest.mark.parametrize("name", TABLE3_CASES)
def test_table3_cases_parse(name):
    b = parse_case(name)
    assert b.vf < b.v0 and b.name == name


@pytest.mark.parametrize("name", [" b( 50 , 10 - 5 , 3 ) ", "B(50.0,10.0-5.0,3.0)", "B(5e1,10-5,3)"])
def test_robust_spelling(name):
    b = parse_case(name)
    assert_allclose([b.h0, b.hf], [50e3, 5e3])


@pytest.mark.parametrize(
    "name", ["B(30,10,5,5)", "B(30;10-5,5)", "C(30,10-5,5)", "B(30,10-5)", "", "B(a,10-5,5)", "B(30,10-5,5)x"]
)
def test_malformed_names(name):
    with pytest.raises(PrahvInputError, match="malformed case name"):
        parse_case(name)


@pytest.mark.parametrize(
    "name, what", [("B(70,10-5,5)", "h0_km"), ("B(30,12-5,5)", "mach0"), ("B(30,10-5,1)", "machf"), ("B(30,5-5,10)", "final speed")]
)
def test_out_of_range_names(name, what):
    with pytest.raises(PrahvInputError, match=what):
        parse_case(name)


def test_options_validated():
    aero = paper_model()
    with pytest.raises(PrahvInputError, match="objective"):
        glide_problem(aero, "B(30,10-5,5)", objective="speed")
    with pytest.raises(PrahvInputError, match="q_max"):
        glide_problem(aero, "B(30,10-5,5)", q_max_w_m2=-1.0)
    with pytest.raises(PrahvInputError, match="elevator_limit_deg"):
        glide_problem(aero, "B(30,10-5,5)", elevator_limit_deg=45.0)
    with pytest.raises(PrahvInputError, match="mass_kg"):
        glide_problem(aero, "B(30,10-5,5)", mass_kg=0.0)
    p = glide_problem(aero, "B(50,10-5,3)", q_max_w_m2=2.8e6, elevator_limit_deg=20.0)
    assert p.q_max == 2.8e6 and abs(p.elevator_limit - 20 * units.DEG) < 1e-15
    assert p.vehicle.mass == 900.0
