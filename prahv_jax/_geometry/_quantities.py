"""Mesh quantities: panel normals, areas and centroids, and whole-mesh totals.

All functions are vectorised over triangles, jit-able and differentiable; the only host-side
data are the static face tags. Zero-area triangles get a zero normal and zero area (guarded
square root), never NaN.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, Float, Scalar
from .._safe_math import safe_norm, safe_reciprocal, safe_sqrt
from ._mesh import BASE, FIN_FIXED, FIN_MOVING, FIN_ROOT, Mesh


class PanelGeometry(NamedTuple):
    """Per-triangle geometry.

    Attributes:
        normals: outward unit normals [-], (tri, 3).
        areas: triangle areas [m^2], (tri,).
        centroids: triangle centroids [m], (tri, 3).
    """

    normals: Float[Array, "tri 3"]
    areas: Float[Array, "tri"]
    centroids: Float[Array, "tri 3"]


def triangle_vectors(triangles: Float[Array, "*tri 3 3"]) -> tuple[Float[Array, "*tri 3"], Float[Array, "*tri 3"]]:
    """Area vectors A n [m^2] and centroids [m] of triangles (counter-clockwise from outside).

    Args:
        triangles: vertex coordinates [m].

    Returns:
        (area_vector, centroid): area_vector = (v1 - v0) x (v2 - v0) / 2 [m^2], centroid [m].
    """
    v0, v1, v2 = triangles[..., 0, :], triangles[..., 1, :], triangles[..., 2, :]
    area_vec = 0.5 * jnp.cross(v1 - v0, v2 - v0)
    centroid = (v0 + v1 + v2) / 3.0
    return area_vec, centroid


@jax.jit
def triangle_geometry(triangles: Float[Array, "tri 3 3"]) -> PanelGeometry:
    """Outward unit normals, areas and centroids of counter-clockwise triangles.

    n = (v1 - v0) x (v2 - v0) / |...|,  A = |(v1 - v0) x (v2 - v0)| / 2,  c = (v0 + v1 + v2) / 3.

    Args:
        triangles: vertex coordinates [m], (tri, 3, 3), counter-clockwise seen from outside.

    Returns:
        A `PanelGeometry`.

    Example:
        >>> import jax.numpy as jnp
        >>> g = triangle_geometry(jnp.array([[[0., 0, 0], [1, 0, 0], [0, 1, 0]]]))
        >>> print(g.normals, g.areas)
        [[0. 0. 1.]] [0.5]
    """
    area_vec, centroid = triangle_vectors(triangles)
    area = safe_norm(area_vec)
    return PanelGeometry(normals=area_vec * safe_reciprocal(area)[..., None], areas=area, centroids=centroid)


def panel_geometry(mesh: Mesh) -> PanelGeometry:
    """Normals, areas and centroids of every triangle of `mesh` (see `triangle_geometry`).

    Example:
        >>> from prahv_jax import build_mesh
        >>> panel_geometry(build_mesh(resolution="coarse")).areas.shape
        (2544,)
    """
    return triangle_geometry(mesh.triangles)


def signed_volume(triangles: Float[Array, "tri 3 3"]) -> Scalar:
    """Enclosed volume by the divergence theorem, sum of v0 . (v1 x v2) / 6 [m^3].

    Positive for a closed, outward-wound surface (or union of such shells).

    Example:
        >>> import jax.numpy as jnp
        >>> tet = jnp.array([[[0., 0, 0], [0, 1, 0], [1, 0, 0]], [[0., 0, 0], [1, 0, 0], [0, 0, 1]],
        ...                  [[0., 0, 0], [0, 0, 1], [0, 1, 0]], [[1., 0, 0], [0, 1, 0], [0, 0, 1]]])
        >>> round(float(signed_volume(tet)), 6)  # 1/6
        0.166667
    """
    v0, v1, v2 = triangles[..., 0, :], triangles[..., 1, :], triangles[..., 2, :]
    return jnp.sum(v0 * jnp.cross(v1, v2)) / 6.0


class MeshProperties(NamedTuple):
    """Whole-mesh quantities (all differentiable).

    Attributes:
        volume: enclosed volume by the divergence theorem, all shells [m^3].
        wetted_area: area of all faces except BASE and FIN_ROOT [m^2].
        base_area: area of the BASE faces [m^2].
        fin_wetted_area: area of the FIN_FIXED and FIN_MOVING faces [m^2].
        length: x extent of the body (vertices of non-fin faces) [m].
        max_radius: largest distance from the x axis of a body vertex [m].
        max_cross_section_area: frontal area of the body, sum of A max(-n_x, 0) over the non-fin
            faces, equal to the largest cross-section for a body whose radius never decreases
            aft (the PRAHV body; for an imported mesh everything but the base counts) [m^2].
    """

    volume: Scalar
    wetted_area: Scalar
    base_area: Scalar
    fin_wetted_area: Scalar
    length: Scalar
    max_radius: Scalar
    max_cross_section_area: Scalar


@jax.jit
def mesh_properties(mesh: Mesh) -> MeshProperties:
    """Volume, wetted/base/fin areas, length, max radius and frontal area of `mesh`.

    Args:
        mesh: a closed, outward-wound `Mesh`.

    Returns:
        A `MeshProperties` [m, m^2, m^3].

    Example:
        >>> from prahv_jax import build_mesh
        >>> p = mesh_properties(build_mesh())
        >>> round(float(p.length), 6), round(float(p.max_radius), 6)
        (7.2, 0.4903)
    """
    tags = mesh.tags
    tri = mesh.triangles
    g = triangle_geometry(tri)
    wet = ~np.isin(tags, (BASE, FIN_ROOT))
    fin = np.isin(tags, (FIN_FIXED, FIN_MOVING))
    body_faces = ~np.isin(tags, (FIN_FIXED, FIN_MOVING, FIN_ROOT))
    body_vert = np.unique(mesh.faces[body_faces])
    vb = mesh.vertices[body_vert]
    r2 = vb[:, 1] ** 2 + vb[:, 2] ** 2
    r2_max = jnp.max(r2)
    max_radius = safe_sqrt(r2_max)
    frontal = jnp.sum(jnp.where(body_faces, g.areas * jnp.maximum(-g.normals[:, 0], 0.0), 0.0))
    return MeshProperties(
        volume=signed_volume(tri),
        wetted_area=jnp.sum(jnp.where(wet, g.areas, 0.0)),
        base_area=jnp.sum(jnp.where(tags == BASE, g.areas, 0.0)),
        fin_wetted_area=jnp.sum(jnp.where(fin, g.areas, 0.0)),
        length=jnp.max(vb[:, 0]) - jnp.min(vb[:, 0]),
        max_radius=max_radius,
        max_cross_section_area=frontal,
    )
