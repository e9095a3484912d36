"""The four tail fins: closed thin solids in a "+" layout on the cylinder.

Each fin is a trapezoidal planform in its own plane (root chord, tip chord, exposed span from
the body surface r = R2, leading-edge sweep, root trailing edge at ``fin_te_x``) with a diamond
(double-wedge) section of constant thickness ratio, ridge at mid-chord. In local fin coordinates
(x axial, s radial distance from the axis, h across the fin) a section at span station s is

    x = x_le(s) + xi c(s),   h = +-tau c(s) min(xi, 1 - xi),   0 <= xi <= 1,

with x_le(s) = fin_te_x - c_root + (s - R2) tan(sweep) and c(s) linear from c_root at s = R2 to
c_tip at s = R2 + span. Each of the four side faces is exactly planar (h is linear in x and s),
so mesh and analytic fin quantities agree to round-off.

Closure. A fin is its own closed shell: side faces, a tip cap and a root cap (tag FIN_ROOT) in
the plane s = r_root. The root is placed where the faceted body (a regular n_azimuth-gon with a
vertex at each fin azimuth) passes through the section's ridge corners,
r_root = R2 - tan(pi / n_azimuth) h_max, so the fin meets the body surface without a gap (the
leading and trailing edge of the root lie ~1 mm inside the body at 64 segments). The vehicle is
thus a union of five closed, outward-wound shells; the enclosed volume counts the tiny overlap
(~2e-5 m^3 per fin) twice. FIN_ROOT faces are hidden: not wetted, ignored by aerodynamics.

Layout "+": fins at azimuth 0 (+y) and pi (-y) form the elevator (tag FIN_MOVING) and rotate
rigidly about the hinge line {x = hinge_x, z = 0} parallel to y:
``v = hinge_point + elevator_rotation(elevator) @ (v0 - hinge_point)``, v0 the vertex at zero
elevator; the fins at pi/2 (+z) and 3 pi/2 (-z) are fixed (FIN_FIXED). At a deflection the root
cap turns in its own plane, so its corners leave a small gap to the body, as on a real
all-moving fin.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, ArrayLike, Float, Scalar
from .._errors import PrahvInputError
from ._mesh import FIN_FIXED, FIN_MOVING, FIN_ROOT, NO_FIN, Mesh, Topology, rotate_about_hinge
from ._parameters import GeometryParams

FIN_AZIMUTHS: tuple[float, ...] = (0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi)
"""Azimuth of each fin [rad], measured from +y towards +z."""
FIN_MOVING_FLAGS: tuple[bool, ...] = (True, False, True, False)
"""Which fins are part of the elevator (the horizontal pair)."""
FIN_NAMES: tuple[str, ...] = ("right", "top", "left", "bottom")
"""Fin k (index 0..3, called delta_1..delta_4 in 6-DOF work) seen from behind: +y (right), +z
(top), -y (left), -z (bottom)."""


def fin_hinge_axes() -> np.ndarray:
    """Unit hinge axis of each fin [-], (4, 3): the fin's outward span direction (0, cos phi, sin phi).

    A fin deflected by delta_k [rad] is turned by `axis_rotation(axis_k, delta_k)` about the
    hinge point, right-handed about its outward span axis; for fin 0 (+y) that is exactly the
    elevator rotation (trailing edge down for delta > 0).

    Example:
        >>> fin_hinge_axes()[1].tolist()
        [0.0, 0.0, 1.0]
    """
    az = np.asarray(FIN_AZIMUTHS)
    return np.stack([np.zeros(4), np.round(np.cos(az)), np.round(np.sin(az))], -1) + 0.0  # no -0.0


def face_fin_ids(topology, vertices) -> np.ndarray:
    """The fin (0..3, order of `FIN_AZIMUTHS`) of every face, NO_FIN for faces of no fin (host side).

    Uses `topology.fin_ids` when the mesh records it; otherwise fin faces (tags FIN_FIXED,
    FIN_MOVING, FIN_ROOT) are assigned to the fin whose azimuth is nearest to their centroid's
    (documented fallback for meshes built without fin ids).

    Args:
        topology: the mesh `Topology`.
        vertices: vertex positions [m] (used only by the fallback).

    Returns:
        (tri,) int array.
    """
    if topology.fin_ids is not None:
        return np.asarray(topology.fin_ids, int)
    tags = np.asarray(topology.tags)
    ids = np.full(len(tags), NO_FIN, int)
    is_fin = np.isin(tags, (FIN_FIXED, FIN_MOVING, FIN_ROOT))
    if np.any(is_fin):
        cen = np.asarray(vertices, float)[np.asarray(topology.faces)[is_fin]].mean(axis=1)
        phi = np.arctan2(cen[:, 2], cen[:, 1])
        gap = np.abs(np.angle(np.exp(1j * (phi[:, None] - np.asarray(FIN_AZIMUTHS)[None, :]))))
        ids[is_fin] = np.argmin(gap, axis=1)
    return ids


def with_fin_ids(mesh: Mesh) -> Mesh:
    """`mesh` with `Topology.fin_ids` filled in by `face_fin_ids` when it lacks them (host side).

    Raises:
        PrahvInputError: the mesh has fin faces, no fin ids, and its vertices are traced (the
            geometric fallback needs concrete vertices; build such meshes with fin ids).
    """
    topo = mesh.topology
    if topo.fin_ids is not None or not np.any(np.isin(np.asarray(topo.tags), (FIN_FIXED, FIN_MOVING, FIN_ROOT))):
        return mesh
    try:
        vertices = np.asarray(mesh.vertices, float)
    except jax.errors.TracerArrayConversionError:  # the fallback cannot run under jit/grad
        raise PrahvInputError("the mesh has fin faces but no fin ids, and its vertices are traced: "
                              "give its Topology fin_ids") from None
    ids = face_fin_ids(topo, vertices)
    return Mesh(vertices=mesh.vertices, topology=Topology(topo.faces, topo.tags, ids),
                hinge_point=mesh.hinge_point, elevator=mesh.elevator)


def fin_root_radius(params: GeometryParams, n_azimuth: int) -> Scalar:
    """Radial station of the fin root cap [m], where the faceted body meets the ridge corners.

    Solves r_root = R2 - tan(pi / n_azimuth) * tau c(r_root) / 2 with c linear in s.

    Example:
        >>> float(fin_root_radius(GeometryParams(), 64))  # ~1 mm below R2
        0.4893...
    """
    a = np.tan(np.pi / n_azimuth)
    tau, cr = params.fin_thickness_ratio, params.fin_root_chord
    k = (params.fin_tip_chord - params.fin_root_chord) / params.fin_span
    return jnp.asarray(params.R2 - (a * tau * cr / 2.0) / (1.0 + a * tau * k / 2.0), dtype=float)


def hinge_point(params: GeometryParams) -> Float[Array, "3"]:
    """A point on the elevator hinge line (parallel to y through (hinge_x, 0, 0)) [m].

    Example:
        >>> print(hinge_point(GeometryParams()))
        [6.8 0.  0. ]
    """
    zero = jnp.zeros((), dtype=float)
    return jnp.stack([jnp.asarray(params.hinge_x, dtype=float), zero, zero])


def _section_pattern(n_chord: int) -> tuple[np.ndarray, np.ndarray]:
    """Chord fraction xi and side sign of the 2 n_chord points of a section loop.

    Loop order: leading edge, upper side (+h) aft, trailing edge, lower side forward.
    """
    k = np.arange(2 * n_chord)
    xi = np.where(k <= n_chord, k, 2 * n_chord - k) / n_chord
    side = np.where((k > 0) & (k < n_chord), 1.0, np.where(k > n_chord, -1.0, 0.0))
    return xi, side


def fin_local_vertices(
    params: GeometryParams, n_chord: int, n_span: int, r_root: Float[ArrayLike, ""]
) -> Float[Array, "vert 3"]:
    """Vertices of one fin at zero elevator in local (x, s, h) coordinates [m].

    Args:
        params: the geometry.
        n_chord: chordwise intervals (even, so the ridge is a station).
        n_span: spanwise intervals.
        r_root: radial station of the root cap [m].

    Returns:
        ((n_span + 1) * 2 n_chord, 3) local coordinates: loop j (span station j) holds vertices
        j * 2 n_chord ... (j + 1) * 2 n_chord - 1 in section-loop order.

    Example:
        >>> v = fin_local_vertices(GeometryParams(), 8, 4, 0.489)
        >>> v.shape
        (80, 3)
    """
    xi, side = _section_pattern(n_chord)
    s_tip = params.R2 + params.fin_span
    eta = jnp.arange(n_span + 1) / n_span
    s = r_root + (s_tip - r_root) * eta  # (span,)
    chord = params.fin_root_chord + (params.fin_tip_chord - params.fin_root_chord) * (s - params.R2) / params.fin_span
    x_le = params.fin_te_x - params.fin_root_chord + (s - params.R2) * jnp.tan(params.fin_sweep)
    x = x_le[:, None] + xi[None, :] * chord[:, None]
    h = side[None, :] * params.fin_thickness_ratio * chord[:, None] * np.minimum(xi, 1.0 - xi)[None, :]
    ss = jnp.broadcast_to(s[:, None], x.shape)
    return jnp.stack([x, ss, h], axis=-1).reshape(-1, 3)


def _local_to_body(local: Float[Array, "vert 3"], azimuth: float) -> Float[Array, "vert 3"]:
    c, s = float(np.round(np.cos(azimuth))), float(np.round(np.sin(azimuth)))
    x, r, h = local[:, 0], local[:, 1], local[:, 2]
    return jnp.stack([x, r * c - h * s, r * s + h * c], axis=-1)


def fins_vertices(
    params: GeometryParams, elevator: Float[ArrayLike, ""], *, n_chord: int, n_span: int, n_azimuth: int
) -> Float[Array, "fin vert 3"]:
    """Body-frame vertices of the four fins [m], the horizontal pair rotated by `elevator` [rad].

    Args:
        params: the geometry.
        elevator: elevator deflection [rad] (positive: trailing edges down).
        n_chord, n_span: fin grid intervals (static).
        n_azimuth: body azimuthal segments (static; sets the root radius).

    Returns:
        (4, verts_per_fin, 3) vertices, fins in the order of `FIN_AZIMUTHS`.

    Example:
        >>> fins_vertices(GeometryParams(), 0.1, n_chord=8, n_span=4, n_azimuth=32).shape
        (4, 80, 3)
    """
    local = fin_local_vertices(params, n_chord, n_span, fin_root_radius(params, n_azimuth))
    hp = hinge_point(params)
    out = []
    for az, moving in zip(FIN_AZIMUTHS, FIN_MOVING_FLAGS):
        v0 = _local_to_body(local, az)
        out.append(rotate_about_hinge(v0, hp, jnp.asarray(elevator, dtype=float)) if moving else v0)
    return jnp.stack(out)


def fin_faces(n_chord: int, n_span: int) -> tuple[np.ndarray, np.ndarray]:
    """Faces (outward, counter-clockwise seen from outside) of one fin shell, and a root mask.

    Args:
        n_chord: chordwise intervals (even, >= 2).
        n_span: spanwise intervals (>= 1).

    Returns:
        (faces (tri, 3) int, is_root (tri,) bool): indices into `fin_local_vertices`' rows.

    Example:
        >>> faces, is_root = fin_faces(2, 1)
        >>> faces.shape, int(is_root.sum())
        ((12, 3), 2)
    """
    m = 2 * n_chord
    j = np.arange(n_span)[:, None]
    k = np.arange(m)[None, :]
    a0 = j * m + k
    a1 = j * m + (k + 1) % m
    b0 = a0 + m
    b1 = a1 + m
    side = np.concatenate(
        [np.stack([a0, a1, b1], -1).reshape(-1, 3), np.stack([a0, b1, b0], -1).reshape(-1, 3)]
    )
    # cap in loop order (normal along +s): LE fan, upper/lower strip, TE fan
    cap = [(0, 1, m - 1)]
    for i in range(1, n_chord - 1):
        cap += [(i, i + 1, m - i - 1), (i, m - i - 1, m - i)]
    cap += [(n_chord, n_chord + 1, n_chord - 1)]
    cap = np.asarray(cap)
    tip = cap + n_span * m
    root = cap[:, ::-1]
    faces = np.concatenate([side, tip, root]).astype(np.int32)
    is_root = np.concatenate([np.zeros(len(side) + len(tip), bool), np.ones(len(root), bool)])
    return faces, is_root


def fin_tags(n_chord: int, n_span: int, moving: bool) -> np.ndarray:
    """Per-face tags of one fin shell: FIN_MOVING or FIN_FIXED, and FIN_ROOT for the root cap.

    Example:
        >>> fin_tags(2, 1, True).tolist()[-2:]
        [4, 4]
    """
    _, is_root = fin_faces(n_chord, n_span)
    return np.where(is_root, FIN_ROOT, FIN_MOVING if moving else FIN_FIXED).astype(np.int8)


class FinReference(NamedTuple):
    """Exact quantities of one fin solid between two radial stations (planar faces).

    Attributes:
        volume: volume [m^3].
        wetted_area: side faces and tip cap, root cap excluded [m^2].
        planform_area: area of the trapezoid projected on the fin plane [m^2].
        root_cap_area: area of the root cap [m^2].
    """

    volume: Scalar
    wetted_area: Scalar
    planform_area: Scalar
    root_cap_area: Scalar


def fin_reference(params: GeometryParams, *, root_radius: Float[ArrayLike, ""] | None = None) -> FinReference:
    """Analytic volume and areas of one fin from `root_radius` (default R2, the exposed fin) to its tip.

    Args:
        params: the geometry.
        root_radius: radial station where the fin starts [m]; None for the body radius R2.

    Returns:
        A `FinReference` [m^3, m^2].

    Example:
        >>> ref = fin_reference(GeometryParams())
        >>> round(float(ref.planform_area), 5)  # 0.55 m * (1.0 + 0.45) / 2
        0.39875
    """
    tau = params.fin_thickness_ratio
    sa = params.R2 if root_radius is None else root_radius
    sb = params.R2 + params.fin_span
    dc = (params.fin_tip_chord - params.fin_root_chord) / params.fin_span
    ca = params.fin_root_chord + dc * (sa - params.R2)
    cb = params.fin_tip_chord
    ds = sb - sa
    planform = ds * (ca + cb) / 2.0
    volume = 0.5 * tau * ds * (ca**2 + ca * cb + cb**2) / 3.0
    tan_le = jnp.tan(params.fin_sweep)
    tan_te = tan_le + dc
    front = 0.5 * planform * jnp.sqrt(1.0 + tau**2 * (1.0 + tan_le**2))
    rear = 0.5 * planform * jnp.sqrt(1.0 + tau**2 * (1.0 + tan_te**2))
    tip = 0.5 * tau * cb**2
    return FinReference(
        volume=jnp.asarray(volume, dtype=float),
        wetted_area=2.0 * (front + rear) + tip,
        planform_area=jnp.asarray(planform, dtype=float),
        root_cap_area=jnp.asarray(0.5 * tau * ca**2, dtype=float),
    )
