"""Panel pressure integration (paper Eq. 3) as one matrix product per chunk of conditions.

Body frame (see `prahv_jax._geometry._mesh`): x aft from the nose tip, z up, free stream
V_hat = (cos alpha, 0, sin alpha), impact angle sin(delta) = -n . V_hat. A panel of area A,
outward normal n and centroid r carries the force F = -qbar Cp A n and, about a reference point
r0, the nose-up-positive moment M_y = F_x (z - z0) - F_z (x - x0) = ((r - r0) x F)_y.

Because V_hat has no y component, sin(delta) = -(n_x cos alpha + n_z sin alpha) and the
coefficients of a set of panels at one condition are

    [C_x, C_z, C_m] = Cp(sin delta, M) @ W,
    W = [-A n_x / S_ref, -A n_z / S_ref, -A ((r - r0)_z n_x - (r - r0)_x n_z) / (S_ref L_ref)],

so a chunk of conditions costs one (cond x tri) elementwise Cp kernel and one (cond x tri) @
(tri x 3) product. C_x is the axial force coefficient CA (positive aft), C_z the normal force
coefficient CN (positive up).

Moving fins: a fin rotated rigidly by R(d) about the hinge point h sees the free stream
R(d)^T V_hat = (cos(alpha + d), 0, sin(alpha + d)) in its own elevator-0 frame, so its panel
sums are the same kernel at alpha + d on the elevator-0 geometry (with r0 = h); the result is
rotated back with R(d) and its moment moved from h to the centre of mass (`combine_fin`).

Six degrees of freedom (SPEC section 7) use the same kernel with a 3-D flow: a panel set whose
moment reference is r0 sees, per unit free-stream speed, the local velocity
u_i = U - w x (r_i - r0) (U the flow seen at r0, w = omega / V_inf [1/m] the body rate), so

    sin(delta_i) = -n_i . u_i / |u_i|,   Cp_i = |u_i|^2 Cp_model(sin delta_i, M),

and six sums [C_x, C_z, C_m, C_y, C_mx, C_mz] = Cp @ [W, W_lat] with the lateral columns
W_lat = [-A n_y / S_ref, -A ((r - r0) x n)_x / (S_ref L_ref), -A ((r - r0) x n)_z / (S_ref L_ref)]
(force and moment components of this frame; `prahv_jax._aero._six_dof` turns them into Missile
DATCOM axes). The kernel has three static modes: "pitch" (the longitudinal one above, U in the
x-z plane, three sums), "flow" (any U, no rates, |u| = |U| = 1) and "rates" (local velocity).
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, ArrayLike, Float, Int
from .._geometry._quantities import triangle_vectors
from .._safe_math import safe_norm, safe_reciprocal
from ._pressure import AbstractPressureModel


class PanelSet(eqx.Module):
    """Per-triangle data of a set of panels, reduced to what the kernel needs.

    A set may carry leading axes (e.g. one per fin, `stack_panel_sets`); the kernel maps over them.

    Attributes:
        nx, ny, nz: components of the outward unit normal [-].
        rx, ry, rz: centroid minus the set's moment reference point [m].
        weights: reduction matrix W [-]: its columns give (C_x, C_z, C_m) per unit Cp of each
            triangle (area [m^2] divided by S_ref [m^2], moment arm [m] divided by L_ref [m]).
        weights_lateral: (C_y, C_mx, C_mz) per unit Cp [-]: side force and the moments about x
            and z of this frame (the moment reference is the set's).
        component: component index per triangle (`_component_methods.COMPONENTS`: body, nose,
            fins) [-], read by per-component pressure models only.
        blocks: static layout, or None: the number of triangles of each component [-] when the
            triangles are sorted by component (the first blocks[0] are body, the next blocks[1]
            nose, then fins), so a per-component pressure model evaluates each method on its own
            contiguous slice only; None (component known only as a traced array, e.g. a geometry
            built inside a differentiated function) makes it select by `component` instead.
    """

    nx: Float[Array, "*set tri"]
    nz: Float[Array, "*set tri"]
    weights: Float[Array, "*set tri 3"]
    ny: Float[Array, "*set tri"]
    rx: Float[Array, "*set tri"]
    ry: Float[Array, "*set tri"]
    rz: Float[Array, "*set tri"]
    weights_lateral: Float[Array, "*set tri 3"]
    component: Int[Array, "*set tri"]
    blocks: tuple[int, ...] | None = eqx.field(static=True, default=None)

    @property
    def n_tri(self) -> int:
        """Number of triangles in the set (all leading axes together)."""
        return int(np.prod(self.nx.shape))


def make_panel_set(
    triangles: Float[Array, "tri 3 3"],
    reference_point: Float[ArrayLike, "3"],
    *,
    s_ref: Float[ArrayLike, ""],
    l_ref: Float[ArrayLike, ""],
    component: Int[ArrayLike, " tri"] | None = None,
    blocks: tuple[int, ...] | None = None,
) -> PanelSet:
    """Build the kernel's per-triangle data.

    Args:
        triangles: vertex coordinates [m], counter-clockwise seen from outside.
        reference_point: moment reference point r0 [m].
        s_ref: reference area [m^2].
        l_ref: reference length [m].
        component: component index per triangle [-] (default 0, body).
        blocks: triangles per component [-] when `triangles` are sorted by component (see
            `PanelSet.blocks`; `component_order` gives the order), else None.

    Returns:
        The `PanelSet`. Degenerate (zero-area) triangles get a zero normal and zero weights.

    Example:
        >>> tri = jnp.array([[[0., 0, 0], [0, 1, 0], [1, 0, 0]]])  # normal -z
        >>> print(make_panel_set(tri, jnp.zeros(3), s_ref=1.0, l_ref=1.0).nz)
        [-1.]
    """
    area_vec, centroid = triangle_vectors(triangles)
    area = safe_norm(area_vec)
    inv = safe_reciprocal(area)
    r = centroid - jnp.asarray(reference_point)
    arm = r[:, 2] * area_vec[:, 0] - r[:, 0] * area_vec[:, 2]  # ((r - r0) x A n)_y
    weights = jnp.stack(
        [-area_vec[:, 0] / s_ref, -area_vec[:, 2] / s_ref, -arm / (s_ref * l_ref)], axis=-1
    )
    arm_x = r[:, 1] * area_vec[:, 2] - r[:, 2] * area_vec[:, 1]  # ((r - r0) x A n)_x
    arm_z = r[:, 0] * area_vec[:, 1] - r[:, 1] * area_vec[:, 0]  # ((r - r0) x A n)_z
    lateral = jnp.stack(
        [-area_vec[:, 1] / s_ref, -arm_x / (s_ref * l_ref), -arm_z / (s_ref * l_ref)], axis=-1
    )
    comp = jnp.zeros(triangles.shape[0], jnp.int32) if component is None else jnp.asarray(component, jnp.int32)
    if blocks is not None:
        blocks = tuple(int(b) for b in blocks)
        if sum(blocks) != triangles.shape[0] or min(blocks) < 0:
            raise ValueError(f"blocks {blocks} do not add up to the {triangles.shape[0]} triangles")
    return PanelSet(
        nx=area_vec[:, 0] * inv, nz=area_vec[:, 2] * inv, weights=weights, ny=area_vec[:, 1] * inv,
        rx=r[:, 0], ry=r[:, 1], rz=r[:, 2], weights_lateral=lateral, component=comp, blocks=blocks,
    )


def component_order(indices: np.ndarray, static_component: np.ndarray | None) -> tuple[np.ndarray, tuple[int, ...] | None]:
    """Face indices of a panel set sorted by component, and the set's `PanelSet.blocks` (host-side).

    Args:
        indices: face indices of the set [-].
        static_component: component index of every face of the mesh [-] (host array), or None when
            it is known only as a traced array.

    Returns:
        (indices stably sorted by component, triangles per component), or (indices, None).

    Example:
        >>> component_order(np.array([0, 1, 2]), np.array([2, 0, 1]))
        (array([1, 2, 0]), (1, 1, 1))
    """
    indices = np.asarray(indices)
    if static_component is None:
        return indices, None
    comp = np.asarray(static_component)[indices]
    order = np.argsort(comp, kind="stable")
    n_comp = max(3, int(comp.max()) + 1) if len(comp) else 3
    return indices[order], tuple(int(n) for n in np.bincount(comp, minlength=n_comp))


def stack_panel_sets(sets: list[PanelSet]) -> PanelSet:
    """Stack panel sets along a new leading axis, padding each to the largest with inert panels.

    A padding panel has a zero normal, arm and weights, so it adds nothing to any sum. Each set
    keeps its own moment reference point.

    Args:
        sets: panel sets without leading axes.

    Returns:
        One `PanelSet` with leading axis len(sets).
    """
    n = max(max(p.nx.shape[0] for p in sets), 1)

    def pad(x):
        extra = n - x.shape[0]
        return jnp.concatenate([x, jnp.zeros((extra,) + x.shape[1:], x.dtype)]) if extra else x

    # a common layout survives only if every set is one and the same component (the inert padding
    # panels may take any method: their weights are zero)
    kinds, mixed = set(), False
    for p in sets:
        used = [] if p.blocks is None else [k for k, b in enumerate(p.blocks) if b > 0]
        mixed = mixed or p.blocks is None or len(used) > 1
        kinds.update((len(p.blocks), k) for k in used)
    blocks = None
    if not mixed and len(kinds) <= 1:
        size, k = kinds.pop() if kinds else (len(sets[0].blocks), 0)
        blocks = tuple(n if j == k else 0 for j in range(size))
    sets = [dataclasses.replace(p, blocks=blocks) for p in sets]
    return jax.tree_util.tree_map(lambda *xs: jnp.stack([pad(x) for x in xs]), *sets)


KERNEL_MODES: tuple[str, ...] = ("pitch", "flow", "rates")
"""Static modes of the panel kernel: flow in the x-z plane, any flow direction, local velocity."""


def _kernel(panels: PanelSet, weights, model: AbstractPressureModel, term, flow, mode: str):
    """Sums of one condition (vmapped by lax.map into a matrix product).

    `flow` is (cos a, sin a) in mode "pitch" (returns (C_x, C_z, C_m), `weights` = W), (U_x, U_y,
    U_z) in mode "flow" and (U_x, U_y, U_z, w_x, w_y, w_z) in mode "rates" (both return
    (C_x, C_z, C_m, C_y, C_mx, C_mz), `weights` = [W, W_lat]).
    """
    if mode == "pitch":
        cos_a, sin_a = flow
        s = -(panels.nx * cos_a + panels.nz * sin_a)
        cp = model.panel_cp(s, term, panels.component, blocks=panels.blocks)
        return cp @ weights
    if mode == "flow":
        ux, uy, uz = flow
        s = -(panels.nx * ux + panels.ny * uy + panels.nz * uz)
        return model.panel_cp(s, term, panels.component, blocks=panels.blocks) @ weights
    ux, uy, uz, wx, wy, wz = flow
    # u_i = U - w x r_i, the local velocity per unit free-stream speed
    vx = ux - (wy * panels.rz - wz * panels.ry)
    vy = uy - (wz * panels.rx - wx * panels.rz)
    vz = uz - (wx * panels.ry - wy * panels.rx)
    u2 = vx * vx + vy * vy + vz * vz
    nu = -(panels.nx * vx + panels.ny * vy + panels.nz * vz)
    return model.panel_cp_local(nu, u2, term, panels.component, blocks=panels.blocks) @ weights


def surface_sums(
    panels: PanelSet,
    model: AbstractPressureModel,
    term,
    flow: tuple,
    *,
    mode: str,
    chunk_size: int,
) -> Float[Array, "cond *set k"]:
    """Coefficient sums of a panel set over a flat batch of conditions, in any kernel mode.

    The condition batch is processed `chunk_size` conditions at a time (`jax.lax.map` with
    `batch_size`), so the working memory is about chunk_size x n_tri x 3 numbers. A set with
    leading axes (`stack_panel_sets`) is mapped over them; the flow components then carry the
    same axes after the condition axis.

    Args:
        panels: the panel set.
        model: pressure model.
        term: per-condition pressure-model term (`model.condition_term(mach)`) [-], leading size cond.
        flow: per-condition flow components, see `_kernel` (cos/sin [-], U [-], w [1/m]).
        mode: one of `KERNEL_MODES` (static).
        chunk_size: conditions per chunk (>= 1).

    Returns:
        (C_x, C_z, C_m) in mode "pitch", (C_x, C_z, C_m, C_y, C_mx, C_mz) otherwise [-], per
        condition (and per leading set index): forces on qbar S_ref, moments on qbar S_ref L_ref
        about the set's reference point, in the frame the flow is given in.
    """
    if mode not in KERNEL_MODES:
        raise ValueError(f"unknown kernel mode {mode!r} (valid: {', '.join(KERNEL_MODES)})")
    n = flow[0].shape[0]
    k = 3 if mode == "pitch" else 6
    lead = panels.nx.shape[:-1]
    if panels.n_tri == 0:
        return jnp.zeros((n, *lead, k), panels.weights.dtype)
    weights = panels.weights if mode == "pitch" else jnp.concatenate([panels.weights, panels.weights_lateral], axis=-1)
    one = lambda p, w, t, f: _kernel(p, w, model, t, f, mode)  # noqa: E731
    for _ in lead:  # map over the sets' leading axes (one flow per set)
        one = jax.vmap(one, in_axes=(0, 0, None, 0))
    args = (term, tuple(flow))
    if n <= chunk_size:
        return jax.vmap(lambda t, f: one(panels, weights, t, f))(*args)
    return jax.lax.map(lambda a: one(panels, weights, *a), args, batch_size=chunk_size)


def panel_sums(
    panels: PanelSet,
    model: AbstractPressureModel,
    term,
    alpha: Float[Array, " cond"],
    *,
    chunk_size: int,
) -> Float[Array, "cond 3"]:
    """Coefficient sums (C_x, C_z, C_m) of a panel set over a flat batch of conditions.

    The condition batch is processed `chunk_size` conditions at a time (`jax.lax.map` with
    `batch_size`), so the working memory is about chunk_size x n_tri x 3 numbers.

    Args:
        panels: the panel set.
        model: pressure model.
        term: per-condition pressure-model term (`model.condition_term(mach)`, an array or a
            tuple of arrays of leading size cond) [-].
        alpha: angle of attack seen by the panels [rad].
        chunk_size: conditions per chunk (>= 1).

    Returns:
        (C_x, C_z, C_m) [-] per condition: axial force (aft +), normal force (up +), nose-up moment
        about the set's reference point.
    """
    return surface_sums(panels, model, term, (jnp.cos(alpha), jnp.sin(alpha)), mode="pitch", chunk_size=chunk_size)


def combine_fin(
    fin: Float[Array, "*batch 3"],
    elevator: Float[ArrayLike, "*batch"],
    hinge_minus_cg: Float[ArrayLike, "3"],
    l_ref: Float[ArrayLike, ""],
) -> tuple[Float[Array, "*batch"], Float[Array, "*batch"], Float[Array, "*batch"]]:
    """Body-frame (C_x, C_z, C_m about the c.g.) of moving fins from their elevator-0 sums.

    Args:
        fin: (C_x, C_z, C_m about the hinge) of the fins in their elevator-0 frame at alpha + d.
        elevator: elevator angle d [rad].
        hinge_minus_cg: hinge point minus centre of mass [m].
        l_ref: reference length [m].

    Returns:
        (C_x, C_z, C_m) in the body frame, moment about the centre of mass.
    """
    d = jnp.asarray(elevator)
    cd, sd = jnp.cos(d), jnp.sin(d)
    fx0, fz0, m0 = fin[..., 0], fin[..., 1], fin[..., 2]
    fx = cd * fx0 + sd * fz0  # R(d) = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    fz = -sd * fx0 + cd * fz0
    h = jnp.asarray(hinge_minus_cg)
    m = m0 + (h[2] * fx - h[0] * fz) / l_ref
    return fx, fz, m


def chunk_size_for(n_tri: int, *, itemsize: int, max_memory_bytes: int, cache_bytes: int = 8 * 1024**2) -> int:
    """Conditions per chunk: small enough to keep a (chunk x tri) slab near cache size, and far
    below `max_memory_bytes` (about 6 live slabs of chunk x tri numbers are assumed).

    Args:
        n_tri: triangles in the largest panel set.
        itemsize: bytes per number (4 or 8).
        max_memory_bytes: bound on the working memory [bytes].
        cache_bytes: target slab size [bytes].

    Returns:
        Chunk size (>= 1).
    """
    n_tri = max(int(n_tri), 1)
    by_cache = cache_bytes // (itemsize * n_tri)
    by_memory = max_memory_bytes // (6 * itemsize * n_tri)
    return int(max(1, min(by_cache, by_memory, 4096)))


def numpy_tags_mask(tags: np.ndarray, wanted: tuple[int, ...]) -> np.ndarray:
    """Indices of faces whose tag is in `wanted` (host-side, static)."""
    return np.flatnonzero(np.isin(np.asarray(tags), np.asarray(wanted)))
