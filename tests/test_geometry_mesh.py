"""Mesh assembly and mesh quantities: closure, tags, fins, convergence, gradients."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import trimesh

from prahv_jax import (
    FIN_ROOT,
    GeometryParams,
    PrahvInputError,
    Resolution,
    body_reference,
    build_mesh,
    elevator_rotation,
    fin_reference,
    mesh_properties,
    panel_geometry,
    resolution_preset,
    triangle_geometry,
)
from prahv_jax._geometry._fins import fin_root_radius
from prahv_jax._geometry._mesh import BASE, BODY, FIN_FIXED, FIN_MOVING
from prahv_jax._geometry._quantities import signed_volume
from tests.helpers import assert_allclose

P = GeometryParams()


@pytest.fixture(scope="module")
def coarse():
    return build_mesh(P, 0.0, resolution="coarse")


@pytest.fixture(scope="module")
def coarse_deflected():
    return build_mesh(P, 0.2, resolution="coarse")


def _shells(mesh):
    tm = trimesh.Trimesh(np.asarray(mesh.vertices), mesh.faces, process=False)
    return tm, tm.split(only_watertight=False)


def test_resolution_presets_and_validation():
    assert resolution_preset("coarse").n_azimuth % 4 == 0
    n = {k: len(build_mesh(resolution=k).faces) for k in ("coarse",)}
    assert 2000 <= n["coarse"] <= 3000
    for res in ("default", "fine"):
        r = resolution_preset(res)
        n_tri = r.n_azimuth * (2 * r.n_axial) + 4 * (4 * r.n_fin_chord * r.n_fin_span + 4 * r.n_fin_chord - 4)
        assert {"default": (10_000, 20_000), "fine": (60_000, 100_000)}[res][0] <= n_tri
    with pytest.raises(PrahvInputError, match="unknown resolution"):
        resolution_preset("medium")
    with pytest.raises(PrahvInputError, match="multiple of 4"):
        resolution_preset(Resolution(20, 30, 4, 2))
    with pytest.raises(PrahvInputError, match="even"):
        resolution_preset(Resolution(20, 32, 5, 2))
    with pytest.raises(PrahvInputError, match="elevator"):
        build_mesh(P, 0.6, resolution="coarse")


@pytest.mark.parametrize("which", ["coarse", "coarse_deflected"])
def test_union_of_closed_outward_shells(which, request):
    mesh = request.getfixturevalue(which)
    tm, shells = _shells(mesh)
    assert tm.is_watertight and tm.is_winding_consistent
    assert len(shells) == 5  # body + four fins, each closed
    for s in shells:
        assert s.is_watertight and s.volume > 0.0
    assert np.all(np.isfinite(np.asarray(mesh.vertices)))
    g = panel_geometry(mesh)
    assert float(jnp.min(g.areas)) > 0.0  # no degenerate triangles


def test_tags(coarse):
    r = resolution_preset("coarse")
    tags = coarse.tags
    counts = {t: int(np.sum(tags == t)) for t in (BODY, BASE, FIN_FIXED, FIN_MOVING, FIN_ROOT)}
    assert counts[BASE] == r.n_azimuth
    assert counts[FIN_ROOT] == 4 * (2 * r.n_fin_chord - 2)
    assert counts[FIN_FIXED] == counts[FIN_MOVING]
    g = panel_geometry(coarse)
    assert_allclose(g.normals[tags == BASE], np.tile([1.0, 0, 0], (r.n_azimuth, 1)), atol=1e-14)
    # fixed fins lie in the x-z plane (|z| > R2), moving fins in the x-y plane at zero elevator
    tri = np.asarray(coarse.triangles)
    assert np.all(np.abs(tri[tags == FIN_FIXED][..., 1]) < 0.05)
    assert np.all(np.abs(tri[tags == FIN_MOVING][..., 2]) < 0.05)
    # root caps are hidden: on or just inside the faceted body surface (r <= R2)
    root = tri[tags == FIN_ROOT]
    assert np.all(np.hypot(root[..., 1], root[..., 2]) <= P.R2 + 1e-12)
    assert np.all(np.hypot(root[..., 1], root[..., 2]) >= P.R2 - 0.002)


def test_moving_fins_are_rigidly_rotated_about_the_hinge(coarse, coarse_deflected):
    moving = np.unique(coarse.faces[np.isin(coarse.tags, (FIN_MOVING,))])
    v0 = coarse.vertices[moving]
    hp = coarse_deflected.hinge_point
    expected = hp + (v0 - hp) @ elevator_rotation(0.2).T
    assert_allclose(coarse_deflected.vertices[moving], expected, rtol=0, atol=1e-14)
    others = np.setdiff1d(np.arange(len(coarse.vertices)), moving)
    assert_allclose(coarse_deflected.vertices[others], coarse.vertices[others], rtol=0, atol=0)
    assert_allclose(hp, [P.hinge_x, 0.0, 0.0])
    # positive elevator: the trailing edges go down (-z)
    te = np.asarray(coarse_deflected.vertices[moving])
    assert te[np.argmax(te[:, 0]), 2] < 0.0


def test_whole_mesh_quantities_default_resolution():
    mesh = build_mesh(P, resolution="default")
    q = mesh_properties(mesh)
    ref = body_reference(P)
    fin = fin_reference(P)
    assert 10_000 <= len(mesh.faces) <= 20_000
    assert abs(float(q.volume) / float(ref.volume + 4 * fin.volume) - 1.0) < 0.01
    assert abs(float(q.wetted_area) / float(ref.lateral_area + 4 * fin.wetted_area) - 1.0) < 0.01
    assert_allclose(q.length, 7.2, rtol=1e-14)
    assert_allclose(q.max_radius, 0.4903, rtol=1e-14)
    n = resolution_preset("default").n_azimuth
    polygon = 0.5 * n * P.R2**2 * np.sin(2 * np.pi / n)  # the base is the inscribed n-gon
    assert_allclose(q.base_area, polygon, rtol=1e-12)
    assert_allclose(q.max_cross_section_area, polygon, rtol=1e-10)


def test_fin_shells_match_analytic_fin(coarse):
    """The fin faces are planar, so each mesh fin equals the analytic solid from r_root to the tip."""
    r = resolution_preset("coarse")
    ref = fin_reference(P, root_radius=fin_root_radius(P, r.n_azimuth))
    g = panel_geometry(coarse)
    tri = coarse.triangles
    n_fin_faces = int(np.sum(np.isin(coarse.tags, (FIN_FIXED, FIN_MOVING, FIN_ROOT)))) // 4
    start = len(coarse.faces) - 4 * n_fin_faces
    for k in range(4):
        sl = slice(start + k * n_fin_faces, start + (k + 1) * n_fin_faces)
        assert_allclose(signed_volume(tri[sl]), ref.volume, rtol=1e-11)
        wet = ~np.isin(coarse.tags[sl], (FIN_ROOT,))
        assert_allclose(jnp.sum(g.areas[sl][wet]), ref.wetted_area, rtol=1e-11)
        assert_allclose(jnp.sum(g.areas[sl][~wet]), ref.root_cap_area, rtol=1e-11)


def test_body_volume_and_area_converge_at_second_order():
    """Body-only (BODY + BASE shell) errors against the exact body of revolution, refining both ways."""
    ref = body_reference(P)
    errs_v, errs_a = [], []
    levels = [Resolution(24, 24, 2, 1), Resolution(48, 48, 2, 1), Resolution(96, 96, 2, 1)]
    for res in levels:
        mesh = build_mesh(P, resolution=res)
        body = np.isin(mesh.tags, (BODY, BASE))
        tri = mesh.triangles[body]
        g = triangle_geometry(tri)
        lateral = jnp.sum(jnp.where(mesh.tags[body] == BODY, g.areas, 0.0))
        errs_v.append(abs(float(signed_volume(tri)) / float(ref.volume) - 1))
        errs_a.append(abs(float(lateral) / float(ref.lateral_area) - 1))
    order_v = np.log2(np.array(errs_v[:-1]) / np.array(errs_v[1:]))
    order_a = np.log2(np.array(errs_a[:-1]) / np.array(errs_a[1:]))
    print("volume errors", errs_v, "orders", order_v, "area errors", errs_a, "orders", order_a)
    assert np.all(np.abs(order_v - 2.0) < 0.15), order_v
    assert np.all(np.abs(order_a - 2.0) < 0.25), order_a
    assert errs_v[-1] < 1e-3 and errs_a[-1] < 1e-3


_DIR = jnp.array([-1.0, 0.0, -0.3]) / jnp.sqrt(1.09)


def _functionals(x):
    """Volume, wetted area and a smooth orientation functional sum A (n.d)^2 of the coarse mesh."""
    p = GeometryParams(n=x[0], R1=x[1], fin_span=x[2])
    mesh = build_mesh(p, x[3], resolution="coarse")
    q = mesh_properties(mesh)
    g = panel_geometry(mesh)
    return jnp.stack([q.volume, q.wetted_area, jnp.sum(g.areas * (g.normals @ _DIR) ** 2)])


def test_gradients_match_central_differences():
    x = jnp.array([0.75, P.R1, P.fin_span, 0.1])
    jac = jax.jit(jax.jacfwd(_functionals))(x)
    jac_rev = jax.jit(jax.jacrev(_functionals))(x)
    f = jax.jit(_functionals)
    h = 1e-6
    fd = jnp.stack([(f(x.at[i].add(h)) - f(x.at[i].add(-h))) / (2 * h) for i in range(4)], axis=1)
    assert np.all(np.isfinite(jac)) and np.all(np.isfinite(jac_rev))
    assert_allclose(jac_rev, jac, rtol=1e-10, atol=1e-14)
    # n, R1, fin span: every functional; elevator: rigid rotation leaves volume and area unchanged
    assert_allclose(jac[:, :3], fd[:, :3], rtol=1e-6)
    assert_allclose(jac[:2, 3], 0.0, atol=1e-12)
    assert_allclose(jac[2, 3], fd[2, 3], rtol=1e-6)
    assert abs(float(jac[2, 3])) > 0.1


_vertex_jac = jax.jit(jax.jacfwd(lambda p, d: build_mesh(p, d, resolution="coarse").vertices, argnums=(0, 1)))
_normal_grad = jax.jit(
    jax.grad(lambda p, d: jnp.sum(panel_geometry(build_mesh(p, d, resolution="coarse")).normals[:, 0]), argnums=(0, 1))
)


@pytest.mark.parametrize("n, elevator", [(0.55, -0.5), (1.0, 0.5), (0.75, 0.0)])
def test_no_nan_in_vertex_jacobian(n, elevator):
    """d(vertices)/d(every parameter and the elevator) is finite, nose tip and fin edges included."""
    p = GeometryParams(n=n)
    for tree in (_vertex_jac(p, elevator), _normal_grad(p, elevator)):
        for leaf in jax.tree_util.tree_leaves(tree):
            assert np.all(np.isfinite(np.asarray(leaf)))


def test_vmap_over_elevator():
    build = jax.jit(jax.vmap(lambda d: build_mesh(P, d, resolution="coarse").vertices))
    v = build(jnp.array([-0.3, 0.0, 0.3]))
    assert v.shape[0] == 3 and np.all(np.isfinite(v))
    assert_allclose(v[1], build_mesh(P, 0.0, resolution="coarse").vertices, atol=1e-15)


def test_triangle_geometry_guards_degenerate_triangles():
    tri = jnp.array([[[0.0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0.0, 0, 0], [2, 0, 0], [0, 2, 0]]])
    g = triangle_geometry(tri)
    assert_allclose(g.areas, [0.0, 2.0])
    assert_allclose(g.normals, [[0, 0, 0], [0, 0, 1.0]])
    grad = jax.jit(jax.grad(lambda t: jnp.sum(triangle_geometry(t).normals) + jnp.sum(triangle_geometry(t).areas)))(tri)
    assert np.all(np.isfinite(grad))
