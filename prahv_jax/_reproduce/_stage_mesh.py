"""Stage "mesh": the Table 1 vehicle as a mesh, its measured dimensions next to Table 1, STL, Fig. 3b."""

from __future__ import annotations

import numpy as np

from .. import constants as c
from ._context import Context, verdict


def stage_mesh(ctx: Context) -> None:
    """Build the mesh, compare its measured dimensions with Table 1, write the STL and Fig. 3b.

    Args:
        ctx: run context (writes ``prahv.stl`` and ``figures/fig03b_mesh.png``).
    """
    import jax.numpy as jnp

    from .._geometry._assembly import build_mesh
    from .._geometry._io import save_mesh
    from .._geometry._parameters import GeometryParams
    from .._geometry._profile import body_reference, nose_shape, profile_radius
    from .._geometry._quantities import mesh_properties

    sec = ctx.report.section("Geometry: Table 1 and Fig. 3b")
    params = GeometryParams()
    mesh = build_mesh(params, resolution=ctx.settings.resolution)
    props = mesh_properties(mesh)
    ref = body_reference(params)
    shape = nose_shape(params)
    verts = np.asarray(mesh.vertices)
    # radius of the mesh ring nearest x = L1 (measured on the mesh, not from the parameters)
    r = np.hypot(verts[:, 1], verts[:, 2])
    near_l1 = np.abs(verts[:, 0] - float(params.L1)) < 1e-9
    y1_mesh = 2.0 * float(np.max(r[near_l1])) if np.any(near_l1) else None
    scale = c.PAPER_TABLE1_METRES["L3"] / c.PAPER_TABLE1_PIXELS["L3"]
    rows = []
    measured = {
        "L1": (float(params.L1), "station of the nose end (parameter; a mesh ring sits there)"),
        "L2": (float(params.L2), "station of the frustum end (parameter)"),
        "L3": (float(props.length), "x extent of the mesh"),
        "Rn": (float(shape.x_c), "tip-sphere centre station = its radius (tip at x = 0)"),
        "y1": (y1_mesh if y1_mesh is not None else 2.0 * float(profile_radius(params, jnp.asarray(params.L1))), "2 x mesh radius at x = L1"),
        "y2": (2.0 * float(props.max_radius), "2 x largest mesh radius"),
    }
    for key in ("L1", "L2", "L3", "Rn", "y1", "y2"):
        paper_m = c.PAPER_TABLE1_METRES[key]
        px = c.PAPER_TABLE1_PIXELS.get(key)
        proj, how = measured[key]
        rows.append([key, px, None if px is None else px * scale, paper_m, proj, how, verdict(proj, paper_m, rtol=1e-3)])
    sec.text(
        "Table 1 of the paper next to the project's mesh. y1 and y2 are read as diameters (SPEC section 1: "
        "101.2 px of 743 px on a 7.2 m body is 0.98 m, the Iskander diameter). The column 'pixels x 7.2/743' "
        "re-derives the paper's metres from its own pixel row. Agreement threshold 0.1%."
    )
    sec.table(
        ["quantity", "paper pixels", "pixels x 7.2/743 [m]", "paper [m]", "project mesh [m]", "how measured", "verdict"],
        rows, caption="Table 1: dimensions of the 3D PRAHV model",
    )
    n_tri = int(len(mesh.faces))
    vol_err = (float(props.volume) - float(ref.volume)) / float(ref.volume)
    sec.table(
        ["property", "value", "note"],
        [
            ["triangles", n_tri, f"resolution '{ctx.settings.resolution}'"],
            ["nose exponent n [-]", float(params.n), "not given by the paper; chosen (SPEC section 1)"],
            ["volume [m^3]", float(props.volume), f"exact body of revolution without fins {float(ref.volume):.5g}; mesh with fins - exact body: {100 * vol_err:+.2f}% (flat facets cut the round body)"],
            ["wetted area [m^2]", float(props.wetted_area), "all faces but base and fin roots"],
            ["base area [m^2]", float(props.base_area), f"exact pi R2^2 = {float(ref.base_area):.5g}"],
            ["fin wetted area [m^2]", float(props.fin_wetted_area), "four fins, chosen from Iskander pictures"],
        ],
        caption="Mesh quantities",
    )
    stl = ctx.path("prahv.stl")
    save_mesh(mesh, stl, force=True)
    ctx.add_file(stl, f"vehicle mesh, binary STL [m], {n_tri} triangles")
    ctx.results["mesh"] = {"triangles": n_tri, "volume_m3": float(props.volume), "wetted_area_m2": float(props.wetted_area)}
    try:
        from ..plotting._mesh import plot_mesh
    except ImportError as exc:  # pragma: no cover - plotting module of the geometry helper
        sec.text(f"Fig. 3b not drawn: {exc}")
        return
    png = plot_mesh(build_mesh(params, 10.0 * np.pi / 180.0, resolution=ctx.settings.resolution), ctx.path("figures/fig03b_mesh.png"),
                    params=params, force=True, title=f"PRAHV mesh ({n_tri} triangles), elevator 10 deg")
    ctx.add_figure(sec, png, "Fig. 3b: the PRAHV mesh (3D view and side profile with stations L1, L2, L3), elevator deflected 10 deg")
