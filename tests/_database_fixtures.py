"""Shared, cached inputs of the database / fit tests (one coarse panel model per test process)."""

from __future__ import annotations

import functools


@functools.lru_cache(maxsize=None)
def coarse_panel_model():
    """The default geometry's panel model on the coarse mesh (x_cg = 0.7)."""
    from prahv_jax._models import panel_model

    return panel_model(resolution="coarse")


@functools.lru_cache(maxsize=None)
def coarse_panel_database():
    """Panel database on the coarse grid and coarse mesh (3,465 conditions)."""
    from prahv_jax._database import grid_by_name, panel_chunk_evaluator, run_sweep
    from prahv_jax._models import panel_attrs

    model = coarse_panel_model()
    attrs = panel_attrs(model, resolution="coarse", pressure_model="dahlem-buck", x_cg=0.7)
    return run_sweep(panel_chunk_evaluator(model), grid_by_name("coarse"), attrs=attrs, chunk_size=7, progress=False)


@functools.lru_cache(maxsize=None)
def paper_database():
    """The paper model swept on the coarse grid."""
    from prahv_jax._database import grid_by_name, model_chunk_evaluator, run_sweep
    from prahv_jax._fit._paper import paper_model

    m = paper_model()
    return run_sweep(
        model_chunk_evaluator(m), grid_by_name("coarse"), attrs={"S_ref_m2": m.s_ref, "L_ref_m": m.l_ref, "x_cg": 0.7},
        chunk_size=7, progress=False,
    )
