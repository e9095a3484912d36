"""The aero-model resolver `aero_model_by_name` (paper | fit | panel) and its on-disk fit cache."""

import numpy as np
import pytest

from prahv_jax import PolynomialAeroModel, PrahvInputError, aero_model_by_name, fit_database, paper_model, units
from prahv_jax._aero._panel_model import PanelAeroModel
from tests._database_fixtures import coarse_panel_database
from tests.helpers import assert_allclose


def test_paper_and_unknown_names():
    m = aero_model_by_name("paper")
    assert m.name == "paper" and m.s_ref == paper_model().s_ref
    with pytest.raises(PrahvInputError, match="valid: paper, fit, panel"):
        aero_model_by_name("cfd")
    with pytest.raises(PrahvInputError, match="x_cg"):
        aero_model_by_name("paper", x_cg=0.65)


def test_panel_model_of_the_default_geometry():
    m = aero_model_by_name("panel", resolution="coarse")
    assert isinstance(m, PanelAeroModel)
    assert_allclose(m.s_ref, np.pi * 0.4903**2, rtol=1e-3)
    assert_allclose(m.l_ref, 7.2, rtol=1e-12)
    with pytest.raises(PrahvInputError, match="resolution"):
        aero_model_by_name("panel", resolution="ultra")


def test_fit_model_is_cached_and_equals_a_direct_fit(tmp_path, monkeypatch):
    monkeypatch.setenv("PRAHV_CACHE_DIR", str(tmp_path))
    m1 = aero_model_by_name("fit", resolution="coarse")
    files = list(tmp_path.glob("fit-paper-*.json"))
    assert len(files) == 1
    m2 = aero_model_by_name("fit", resolution="coarse")  # from the cache
    assert isinstance(m2, PolynomialAeroModel) and m2.basis_cd == m1.basis_cd
    direct = fit_database(coarse_panel_database(), basis="paper").model
    for name in ("coef_cl", "coef_cd", "coef_cm"):
        assert_allclose(getattr(m1, name), getattr(direct, name), rtol=1e-10, atol=1e-16)
        assert_allclose(getattr(m2, name), getattr(m1, name), rtol=0)
    assert_allclose(m2.s_ref, direct.s_ref, rtol=0)
    c = m2.coefficients(10.0, 2.0 * units.DEG, 0.0, 30e3)
    assert np.isfinite(float(c.CL))
    files[0].write_text("{damaged")  # a damaged entry is recomputed, not an error
    m3 = aero_model_by_name("fit", resolution="coarse")
    assert_allclose(m3.coef_cl, m1.coef_cl, rtol=0)
