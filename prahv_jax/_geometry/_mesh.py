"""The triangle-mesh container shared by geometry and aerodynamics.

Axes (body frame): x along the body axis from the nose tip (x = 0) to the base (x = L3), so the
free stream comes from -x; z up (the lift direction at positive alpha); y = z cross x.
The free-stream direction at angle of attack alpha is V_hat = (cos alpha, 0, sin alpha).

A `Mesh` holds differentiable vertex positions and a static `Topology` (faces and a tag per
face). Tags: BODY (surface of revolution), BASE (flat base disc), FIN_FIXED (vertical fins),
FIN_MOVING (the horizontal pair, rotated by the elevator about the hinge line), FIN_ROOT (the
hidden root cap closing each fin shell; not wetted, ignored by aerodynamics). The topology may
also say which fin each face belongs to (`Topology.fin_ids`, for the four independently hinged
fins of 6-DOF aerodynamics).

Missile DATCOM body axes (SPEC section 7: x_b out of the nose, y_b right, z_b down) are these
axes turned 180 deg about y: x_b = -x, y_b = y, z_b = -z.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, ArrayLike, Float

BODY: int = 0
BASE: int = 1
FIN_FIXED: int = 2
FIN_MOVING: int = 3
FIN_ROOT: int = 4
"""Root cap of a fin shell, on or just inside the body surface: closes the fin's shell, is not
wetted, and aerodynamics must ignore it."""
TAG_NAMES: dict[int, str] = {
    BODY: "body", BASE: "base", FIN_FIXED: "fin_fixed", FIN_MOVING: "fin_moving", FIN_ROOT: "fin_root"
}


NO_FIN: int = -1
"""Fin index of a face that belongs to no fin (`Topology.fin_ids`)."""


class Topology:
    """Immutable host-side connectivity: faces (tri, 3) int32, tags (tri,) int8 and, optionally,
    the fin each face belongs to, fin_ids (tri,) int8 (0..3 in the order of
    `prahv_jax._geometry._fins.FIN_AZIMUTHS`, `NO_FIN` elsewhere; None when the mesh does not say).

    Hashable (by content) so it can be a static field of a jitted pytree.
    """

    __slots__ = ("faces", "tags", "fin_ids", "_hash")

    def __init__(self, faces, tags=None, fin_ids=None):
        faces = np.ascontiguousarray(np.asarray(faces, dtype=np.int32))
        if faces.ndim != 2 or faces.shape[1] != 3:
            raise ValueError(f"faces must have shape (n_tri, 3), got {faces.shape}")
        tags = np.zeros(len(faces), np.int8) if tags is None else np.ascontiguousarray(np.asarray(tags, np.int8))
        if tags.shape != (len(faces),):
            raise ValueError(f"tags must have shape ({len(faces)},), got {tags.shape}")
        if fin_ids is not None:
            fin_ids = np.ascontiguousarray(np.asarray(fin_ids, np.int8))
            if fin_ids.shape != (len(faces),):
                raise ValueError(f"fin_ids must have shape ({len(faces)},), got {fin_ids.shape}")
            fin_ids.setflags(write=False)
        faces.setflags(write=False)
        tags.setflags(write=False)
        object.__setattr__(self, "faces", faces)
        object.__setattr__(self, "tags", tags)
        object.__setattr__(self, "fin_ids", fin_ids)
        ids = b"" if fin_ids is None else fin_ids.tobytes()
        object.__setattr__(self, "_hash", hash((faces.tobytes(), tags.tobytes(), ids)))

    def __setattr__(self, name, value):
        raise AttributeError("Topology is immutable")

    def __hash__(self):
        return self._hash

    def __eq__(self, other):
        return (
            isinstance(other, Topology)
            and self._hash == other._hash
            and np.array_equal(self.faces, other.faces)
            and np.array_equal(self.tags, other.tags)
            and (self.fin_ids is None) == (other.fin_ids is None)
            and (self.fin_ids is None or np.array_equal(self.fin_ids, other.fin_ids))
        )

    def __repr__(self):
        return f"Topology(n_tri={len(self.faces)})"


class Mesh(eqx.Module):
    """A closed triangle mesh of the vehicle in the body frame.

    Attributes:
        vertices: vertex positions [m], differentiable.
        topology: faces and per-face tags (static).
        hinge_point: a point on the elevator hinge line [m] (ignored when there is no moving fin).
        elevator: elevator angle the vertices were built at [rad].
    """

    vertices: Float[Array, "vert 3"]
    topology: Topology = eqx.field(static=True)
    hinge_point: Float[Array, "3"] = eqx.field(default_factory=lambda: jnp.zeros(3))
    elevator: Float[ArrayLike, ""] = 0.0

    @property
    def faces(self) -> np.ndarray:
        """Vertex indices of each triangle, (tri, 3), counter-clockwise seen from outside."""
        return self.topology.faces

    @property
    def tags(self) -> np.ndarray:
        """Per-face tag (BODY, BASE, FIN_FIXED, FIN_MOVING), (tri,)."""
        return self.topology.tags

    @property
    def triangles(self) -> Float[Array, "tri 3 3"]:
        """Vertex coordinates of each triangle [m]."""
        return self.vertices[self.topology.faces]


def elevator_rotation(elevator: Float[ArrayLike, "*batch"]) -> Float[Array, "*batch 3 3"]:
    """Rotation matrix of the moving fins for elevator angle `elevator` [rad].

    Rotation about +y by `elevator`: a point aft of the hinge (dx > 0) moves down (-z) for a
    positive elevator, so positive elevator raises lift and pitches the nose down.
    """
    d = jnp.asarray(elevator)
    c, s = jnp.cos(d), jnp.sin(d)
    z, o = jnp.zeros_like(d), jnp.ones_like(d)
    return jnp.stack(
        [jnp.stack([c, z, s], -1), jnp.stack([z, o, z], -1), jnp.stack([-s, z, c], -1)], axis=-2
    )


def rotate_about_hinge(
    points: Float[ArrayLike, "*batch 3"], hinge: Float[ArrayLike, "3"], elevator: Float[ArrayLike, ""]
) -> Float[Array, "*batch 3"]:
    """Points of a moving fin rotated rigidly by `elevator` about the hinge: ``h + R(e) (p - h)``.

    Args:
        points: coordinates [m], (..., 3).
        hinge: hinge point [m], (3,).
        elevator: rotation angle [rad] (`elevator_rotation`).

    Returns:
        Rotated coordinates [m], shape of `points`.

    Example:
        >>> import jax.numpy as jnp
        >>> p = rotate_about_hinge(jnp.array([1.0, 0.0, 0.0]), jnp.zeros(3), jnp.pi / 2)
        >>> bool(jnp.allclose(p, jnp.array([0.0, 0.0, -1.0]), atol=1e-6))  # aft of the hinge moves down
        True
    """
    points = jnp.asarray(points)
    hinge = jnp.asarray(hinge, points.dtype)
    rot = elevator_rotation(jnp.asarray(elevator, points.dtype))
    return hinge + jnp.einsum("ij,...j->...i", rot, points - hinge)


def axis_rotation(axis: Float[ArrayLike, "3"], angle: Float[ArrayLike, "*batch"]) -> Float[Array, "*batch 3 3"]:
    """Rotation by `angle` [rad] about the unit vector `axis` [-] (right-hand rule, Rodrigues).

    R = cos(a) I + sin(a) [e]_x + (1 - cos(a)) e e^T. About +y it is `elevator_rotation`: a fin
    turned about its outward span axis by a positive angle has its trailing edge moved the way
    the elevator moves the +y fin's.

    Example:
        >>> import jax.numpy as jnp
        >>> bool(jnp.allclose(axis_rotation(jnp.array([0.0, 1.0, 0.0]), 0.3), elevator_rotation(0.3)))
        True
    """
    e = jnp.asarray(axis)
    a = jnp.asarray(angle)
    c, s = jnp.cos(a)[..., None, None], jnp.sin(a)[..., None, None]
    zero = jnp.zeros_like(e[0])
    cross = jnp.stack(
        [jnp.stack([zero, -e[2], e[1]]), jnp.stack([e[2], zero, -e[0]]), jnp.stack([-e[1], e[0], zero])]
    )
    return c * jnp.eye(3, dtype=cross.dtype) + s * cross + (1.0 - c) * jnp.outer(e, e)
