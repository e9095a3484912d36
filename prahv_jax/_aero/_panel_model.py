"""The panel aero model (paper Eq. 1-7 on a triangle mesh) and its batch and grid entry points.

Entry points:

* `PanelAeroModel(mesh_or_params, *, pressure_model=DahlemBuck(), x_cg=0.7, ...)`: an
  `AbstractAeroModel`. `model.coefficients(mach, alpha, elevator, altitude)` returns
  `AeroCoefficients` (CL, CD, Cm) and `model.full_coefficients(...)` the full
  `PanelCoefficients`; both are pure and work inside `jax.jit`, `jax.vmap` and `jax.grad` (w.r.t.
  the conditions, and w.r.t. mesh vertices when the model is built inside the differentiated
  function). No input validation happens there.
* `panel_coefficients(mesh_or_params_or_model, mach, alpha, elevator, altitude, *, ...)`: the
  one-call Python API. Validates the conditions, broadcasts them, evaluates them jitted in
  memory-bounded chunks, sharded over all devices when there are several, and returns a
  `PanelCoefficients` of the broadcast shape.
* `panel_grid(model, mach[nM], alpha[na], elevator[nd], altitude[nh])`: the sweep fast path for a
  full tensor grid, returning `PanelCoefficients` of shape (nM, na, nd, nh). It exploits the
  body/fin split: body panels are integrated once per (Mach, alpha), the moving fins once per
  Mach and distinct alpha + elevator (the only angle a rigidly rotated fin sees), and base drag
  and friction (which alone depend on altitude) once per (Mach, altitude). Call it chunk by chunk (e.g. one Mach value at a time) for very large grids.

Memory: the condition batch of one call is processed in chunks sized from `max_memory_bytes`
and the triangle count. An outer `jax.vmap` over `coefficients` turns the chunked loop into one
batched computation of (vmapped size x triangles) numbers, so for large batches pass the
conditions as arrays (or use `panel_grid`) instead of vmapping.

Conventions: SI and radians; body frame of `prahv_jax._geometry._mesh` (x aft from the nose
tip, z up); Cm = M / (qbar S_ref L_ref) about (x_cg, 0, z_cg), nose-up positive. Defaults:
S_ref = pi R_max^2 (largest body cross-section), L_ref = body length, x_cg = 0.7 of the body
length from the nose tip, z_cg = 0.

Faces tagged BASE get no Cp (the base is Eq. 4) and faces tagged FIN_ROOT (= 4, if the mesh has
them) are ignored; BODY and FIN_FIXED faces form the body set; FIN_MOVING faces the fin set.

Multi-device and multi-host: `panel_coefficients` and `panel_grid` split the flat condition batch
over all of `jax.devices()` with `jax.shard_map` on a one-axis `jax.sharding.Mesh` (axis
"cond"); the model's arrays are replicated. On several hosts call `jax.distributed.initialize()`
(coordinator address, process count and id, or the cluster's auto-detection) in every process
before building the model; `jax.devices()` is then the global device list and every process
calls `panel_grid` with the same inputs, each computing its devices' shard. Nothing here is
CPU-specific.
"""

from __future__ import annotations

import math
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import PartitionSpec as P

from .. import constants as c
from .._atmosphere import AbstractAtmosphere, US1976
from .._custom_types import Array, ArrayLike, Float
from .._errors import PrahvInputError
from .._geometry._mesh import BASE, BODY, FIN_FIXED, FIN_MOVING, Mesh, elevator_rotation
from .._validation import check_positive, check_range
from ._base_drag import base_drag_coefficient
from ._coefficients import PanelCoefficients, wind_axis_coefficients
from ._friction import friction_drag_coefficient, reynolds_number
from ._model import AbstractAeroModel, AeroCoefficients, Envelope
from ._panels import PanelSet, chunk_size_for, combine_fin, make_panel_set, numpy_tags_mask, panel_sums, safe_norm, triangle_vectors
from ._pressure import AbstractPressureModel, DahlemBuck

FIN_ROOT: int = 4
"""Tag of fin-root faces (inside the body; ignored by the aerodynamics)."""

_ENVELOPE = Envelope(
    mach=c.AERO_MACH_RANGE,
    alpha=(-0.5 * math.pi, 0.5 * math.pi),
    elevator=(-math.radians(c.AERO_ELEVATOR_MAX_DEG), math.radians(c.AERO_ELEVATOR_MAX_DEG)),
    altitude=(0.0, c.US76_MAX_GEOMETRIC_ALTITUDE_M),
)


def _as_mesh(mesh_or_params, resolution) -> Mesh:
    if isinstance(mesh_or_params, Mesh):
        return mesh_or_params
    try:
        from .._geometry._assembly import build_mesh
    except ImportError as exc:  # pragma: no cover - the geometry layer provides it
        raise PrahvInputError("expected a Mesh (geometry parameters need prahv_jax._geometry._assembly)") from exc
    kwargs = {} if resolution is None else {"resolution": resolution}
    return build_mesh(mesh_or_params, 0.0, **kwargs)


class PanelAeroModel(AbstractAeroModel):
    """Panel aerodynamics of a triangle mesh (paper Eq. 1-7); final.

    Args:
        mesh_or_params: a `Mesh` (at any elevator; the moving fins are rotated back to 0 about
            `mesh.hinge_point`) or geometry parameters (built with `build_mesh`).
        pressure_model: pressure model (default `DahlemBuck()`).
        x_cg: centre of mass as a fraction of the body length from the nose tip [-] (0.7).
        z_cg: centre-of-mass height [m] (0).
        base_drag: include Eq. 4 base drag.
        friction: include Eq. 5-6 skin friction.
        s_ref: reference area [m^2]; default pi R_max^2, the largest body cross-section.
        l_ref: reference length [m]; default the body length.
        atmosphere: atmosphere for friction (default US1976).
        resolution: mesh resolution passed to `build_mesh` when given parameters.
        max_memory_bytes: bound on the engine's working memory per evaluation [bytes] (2 GB).

    Attributes:
        body: panel set of the fixed surfaces (moment reference: c.g.).
        fin: panel set of the moving fins at elevator 0 (moment reference: hinge point).
        s_ref, l_ref: reference area [m^2] and length [m].
        s_wet: wetted area [m^2]. s_base: base area [m^2]. body_length: [m].

    Example:
        >>> model = PanelAeroModel(mesh)                                   # doctest: +SKIP
        >>> model.coefficients(10.0, 0.05, 0.0, 30e3).CL                    # doctest: +SKIP
    """

    body: PanelSet
    fin: PanelSet
    hinge_minus_cg: Float[Array, "3"]
    z_cg: Float[Array, ""]
    s_ref: Any
    l_ref: Any
    s_wet: Float[Array, ""]
    s_base: Float[Array, ""]
    body_length: Float[Array, ""]
    pressure_model: AbstractPressureModel
    atmosphere: AbstractAtmosphere
    base_drag: bool = eqx.field(static=True)
    friction: bool = eqx.field(static=True)
    max_memory_bytes: int = eqx.field(static=True)

    def __init__(
        self,
        mesh_or_params,
        *,
        pressure_model: AbstractPressureModel = DahlemBuck(),
        x_cg: float = c.PAPER_XCG_FRACTION,
        z_cg: float = 0.0,
        base_drag: bool = True,
        friction: bool = True,
        s_ref: float | None = None,
        l_ref: float | None = None,
        atmosphere: AbstractAtmosphere = US1976(),
        resolution=None,
        max_memory_bytes: int = c.AERO_DEFAULT_MEMORY_BYTES,
    ):
        mesh = _as_mesh(mesh_or_params, resolution)
        arrays = _panel_arrays(
            jnp.asarray(mesh.vertices), jnp.asarray(mesh.hinge_point), jnp.asarray(mesh.elevator),
            mesh.topology, x_cg, z_cg, s_ref, l_ref,
        )
        (self.body, self.fin, self.hinge_minus_cg, self.z_cg, self.s_ref, self.l_ref, self.s_wet,
         self.s_base, self.body_length) = arrays
        self.pressure_model = pressure_model
        self.atmosphere = atmosphere
        self.base_drag = bool(base_drag)
        self.friction = bool(friction)
        self.max_memory_bytes = int(max_memory_bytes)

    @property
    def envelope(self) -> Envelope:
        """Accepted conditions: Mach 1.5-30, |alpha| < 90 deg, |elevator| <= 45 deg, 0-86 km."""
        return _ENVELOPE

    @property
    def n_tri(self) -> int:
        """Number of triangles that carry pressure (body plus moving fins)."""
        return self.body.n_tri + self.fin.n_tri

    def _chunk(self, dtype) -> int:
        return chunk_size_for(
            max(self.body.n_tri, self.fin.n_tri), itemsize=jnp.dtype(dtype).itemsize,
            max_memory_bytes=self.max_memory_bytes,
        )

    def _extras(self, mach, altitude):
        """(CA_base, CD_friction) [-] of broadcast-compatible Mach and altitude."""
        mach = jnp.asarray(mach)
        if self.base_drag:
            ca_base = base_drag_coefficient(mach, self.s_base, self.s_ref)
        else:
            ca_base = jnp.zeros_like(mach)
        if self.friction:
            atm = self.atmosphere(altitude)
            re = reynolds_number(atm.density, mach * atm.speed_of_sound, self.body_length, atm.viscosity)
            cdf = friction_drag_coefficient(re, mach, atm.temperature, self.s_wet, self.s_ref)
        else:
            cdf = jnp.zeros(jnp.broadcast_shapes(jnp.shape(mach), jnp.shape(altitude)), mach.dtype)
        return ca_base, cdf

    def _flat(self, mach, alpha, elevator, altitude, *, sums=panel_sums):
        """Flat (cond,) evaluation; returns the seven coefficient arrays."""
        pm = self.pressure_model
        chunk = self._chunk(self.body.weights.dtype)
        term = pm.condition_term(mach)
        body = sums(self.body, pm, term, alpha, chunk_size=chunk)
        fin = sums(self.fin, pm, term, alpha + elevator, chunk_size=chunk)
        fx, fz, fm = combine_fin(fin, elevator, self.hinge_minus_cg, self.l_ref)
        ca_base, cdf = self._extras(mach, altitude)
        r = wind_axis_coefficients(
            alpha, body[:, 0] + fx, body[:, 1] + fz, body[:, 2] + fm, ca_base, cdf,
            z_cg=self.z_cg, s_ref=self.s_ref, l_ref=self.l_ref,
        )
        return r.CL, r.CD, r.Cm, r.CN, r.CA, r.CA_base, r.CD_friction

    def full_coefficients(
        self,
        mach: Float[ArrayLike, "*batch"],
        alpha: Float[ArrayLike, "*batch"],
        elevator: Float[ArrayLike, "*batch"],
        altitude: Float[ArrayLike, "*batch"],
    ) -> PanelCoefficients:
        """All coefficients (CL, CD, Cm, CN, CA, CA_base, CD_friction) at broadcast conditions.

        Pure and unvalidated (use `panel_coefficients` at an API boundary).

        Args:
            mach: free-stream Mach number [-].
            alpha: angle of attack [rad].
            elevator: elevator deflection [rad], positive raises lift and pitches nose-down.
            altitude: geometric altitude [m].

        Returns:
            `PanelCoefficients` of the broadcast shape.
        """
        dtype = self.body.weights.dtype
        arrs = jnp.broadcast_arrays(*(jnp.asarray(x, dtype) for x in (mach, alpha, elevator, altitude)))
        shape = arrs[0].shape
        out = _jit_local(self, *(a.reshape(-1) for a in arrs))
        return _pack(out, shape, self)

    def coefficients(
        self,
        mach: Float[ArrayLike, "*batch"],
        alpha: Float[ArrayLike, "*batch"],
        elevator: Float[ArrayLike, "*batch"],
        altitude: Float[ArrayLike, "*batch"],
    ) -> AeroCoefficients:
        """CL, CD, Cm [-] at broadcast conditions (Mach [-], alpha [rad], elevator [rad], altitude [m])."""
        r = self.full_coefficients(mach, alpha, elevator, altitude)
        return AeroCoefficients(CL=r.CL, CD=r.CD, Cm=r.Cm)

    def grid(
        self,
        mach: Float[ArrayLike, " nM"],
        alpha: Float[ArrayLike, " na"],
        elevator: Float[ArrayLike, " nd"],
        altitude: Float[ArrayLike, " nh"],
    ) -> PanelCoefficients:
        """Coefficients on the tensor grid mach x alpha x elevator x altitude (pure, unvalidated).

        Body panels are integrated once per (Mach, alpha), fins once per (Mach, alpha, elevator),
        base drag and friction once per (Mach, altitude).

        Args:
            mach: [-] (nM,). alpha: [rad] (na,). elevator: [rad] (nd,). altitude: [m] (nh,).

        Returns:
            `PanelCoefficients` of shape (nM, na, nd, nh).
        """
        return _jit_grid(self, mach, alpha, elevator, altitude, None)


@eqx.filter_jit
def _panel_arrays(vertices, hinge, elevator, topology, x_cg, z_cg, s_ref, l_ref):
    """Panel sets and reference quantities of a mesh (jitted: one compile per topology)."""
    tags = np.asarray(topology.tags)
    tris = vertices[topology.faces]
    hinge = jnp.asarray(hinge, tris.dtype)
    i_body = numpy_tags_mask(tags, (BODY, FIN_FIXED))
    i_fin = numpy_tags_mask(tags, (FIN_MOVING,))
    i_base = numpy_tags_mask(tags, (BASE,))
    i_wet = numpy_tags_mask(tags, (BODY, FIN_FIXED, FIN_MOVING))
    i_hull = numpy_tags_mask(tags, (BODY,))
    i_len = numpy_tags_mask(tags, (BODY, BASE))
    if len(i_hull) == 0:
        i_hull = np.arange(len(tags))
    if len(i_len) == 0:
        i_len = np.arange(len(tags))
    fin_tris = tris[i_fin]
    if len(i_fin):  # back to elevator 0: v0 = h + R(-e) (v - h)
        rot = elevator_rotation(-jnp.asarray(elevator, tris.dtype))
        fin_tris = hinge + jnp.einsum("ij,tvj->tvi", rot, fin_tris - hinge)
    hull = tris[i_hull].reshape(-1, 3)
    along = tris[i_len].reshape(-1, 3)[:, 0]
    x_min = jnp.min(along)
    length = jnp.max(along) - x_min
    s_ref_v = math.pi * jnp.max(hull[:, 1] ** 2 + hull[:, 2] ** 2) if s_ref is None else jnp.asarray(s_ref, tris.dtype)
    l_ref_v = length if l_ref is None else jnp.asarray(l_ref, tris.dtype)
    cg = jnp.stack([x_min + x_cg * length, jnp.zeros_like(length), jnp.asarray(z_cg, tris.dtype)])
    body = make_panel_set(tris[i_body], cg, s_ref=s_ref_v, l_ref=l_ref_v)
    fin = make_panel_set(fin_tris, hinge, s_ref=s_ref_v, l_ref=l_ref_v)
    s_wet = jnp.sum(safe_norm(triangle_vectors(tris[i_wet])[0]))
    s_base = jnp.sum(safe_norm(triangle_vectors(tris[i_base])[0])) if len(i_base) else jnp.zeros((), tris.dtype)
    return body, fin, hinge - cg, cg[2], s_ref_v, l_ref_v, s_wet, s_base, length


def _pack(out, shape, model) -> PanelCoefficients:
    cl, cd, cm, cn, ca, cab, cdf = (o.reshape(shape) for o in out)
    return PanelCoefficients(CL=cl, CD=cd, Cm=cm, CN=cn, CA=ca, CA_base=cab, CD_friction=cdf,
                             s_ref=model.s_ref, l_ref=model.l_ref)


def _grid(model: PanelAeroModel, mach, alpha, elevator, altitude, sums, fin_alpha=None, fin_index=None) -> PanelCoefficients:
    dtype = model.body.weights.dtype
    m, a, d, h = (jnp.asarray(x, dtype).reshape(-1) for x in (mach, alpha, elevator, altitude))
    nm, na, nd, nh = m.shape[0], a.shape[0], d.shape[0], h.shape[0]
    pm = model.pressure_model
    chunk = model._chunk(dtype)
    term = pm.condition_term(m)
    t_b = jax.tree_util.tree_map(lambda t: jnp.repeat(t, na), term)
    a_b = jnp.tile(a, nm)
    body = sums(model.body, pm, t_b, a_b, chunk_size=chunk).reshape(nm, na, 1, 3)
    if fin_alpha is None:  # fins at every alpha + elevator
        t_f = jax.tree_util.tree_map(lambda t: jnp.repeat(t, na * nd), term)
        a_f = jnp.tile((a[:, None] + d[None, :]).reshape(-1), nm)
        fin = sums(model.fin, pm, t_f, a_f, chunk_size=chunk).reshape(nm, na, nd, 3)
    else:  # fins only at the distinct alpha + elevator values, gathered back
        nu = fin_alpha.shape[0]
        t_f = jax.tree_util.tree_map(lambda t: jnp.repeat(t, nu), term)
        a_f = jnp.tile(jnp.asarray(fin_alpha, dtype), nm)
        fin = sums(model.fin, pm, t_f, a_f, chunk_size=chunk).reshape(nm, nu, 3)
        fin = fin[:, fin_index].reshape(nm, na, nd, 3)
    fx, fz, fm = combine_fin(fin, d[None, None, :], model.hinge_minus_cg, model.l_ref)
    ca_w = (body[..., 0] + fx)[..., None]
    cn = (body[..., 1] + fz)[..., None]
    cm = (body[..., 2] + fm)[..., None]
    ca_base, cdf = model._extras(m[:, None], h[None, :])  # (nM, 1), (nM, nh)
    ca_base = jnp.broadcast_to(ca_base, (nm, nh))
    r = wind_axis_coefficients(
        a[None, :, None, None], ca_w, cn, cm, ca_base[:, None, None, :], cdf[:, None, None, :],
        z_cg=model.z_cg, s_ref=model.s_ref, l_ref=model.l_ref,
    )
    return r


# --- host-level entry points: validation, jit, sharding -------------------------------------

def _device_mesh():
    devices = jax.devices()
    if len(devices) < 2:
        return None
    return jax.sharding.Mesh(np.array(devices), ("cond",))


def _sharded_sums(mesh):
    """`panel_sums` with the flat condition batch split over `mesh` (padded to a multiple)."""
    if mesh is None:
        return panel_sums
    ndev = mesh.devices.size

    def sums(panels, model, term, alpha, *, chunk_size):
        n = alpha.shape[0]
        pad = (-n) % ndev
        if pad:
            extend = lambda x: jnp.concatenate([x, jnp.broadcast_to(x[-1:], (pad,))])  # noqa: E731
            term = jax.tree_util.tree_map(extend, term)
            alpha = extend(alpha)
        arrays, static = eqx.partition((panels, model), eqx.is_array)

        def local(arrays, t, a):
            p, m = eqx.combine(arrays, static)
            return panel_sums(p, m, t, a, chunk_size=chunk_size)

        f = jax.shard_map(local, mesh=mesh, in_specs=(P(), P("cond"), P("cond")), out_specs=P("cond"))
        return f(arrays, term, alpha)[:n]

    return sums


@eqx.filter_jit
def _jit_local(model, mach, alpha, elevator, altitude):
    return model._flat(mach, alpha, elevator, altitude)


@eqx.filter_jit
def _jit_flat(model, mach, alpha, elevator, altitude, mesh):
    return model._flat(mach, alpha, elevator, altitude, sums=_sharded_sums(mesh))


@eqx.filter_jit
def _jit_grid(model, mach, alpha, elevator, altitude, mesh, fin_alpha=None, fin_index=None):
    return _grid(model, mach, alpha, elevator, altitude, _sharded_sums(mesh), fin_alpha, fin_index)


def distinct_fin_angles(alpha: np.ndarray, elevator: np.ndarray, *, tol: float = 1e-12):
    """Distinct values of alpha + elevator on a grid (the only angle the moving fins see).

    Args:
        alpha: (na,) [rad]. elevator: (nd,) [rad].
        tol: values closer than this [rad] are treated as one (the first is used).

    Returns:
        (values (nu,) [rad], index (na * nd,) into values for the flattened alpha x elevator grid).
    """
    sums = (np.asarray(alpha, float)[:, None] + np.asarray(elevator, float)[None, :]).ravel()
    key = np.round(sums / tol).astype(np.int64)
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    return sums[first], inverse.reshape(-1)


def validate_conditions(mach, alpha, elevator, altitude) -> None:
    """Refuse conditions outside the panel model's envelope with `PrahvInputError`.

    Args:
        mach: [-], accepted 1.5..30. alpha: [rad], |alpha| < pi/2. elevator: [rad], |d| <= 45 deg.
        altitude: [m], 0..86 km (US76).
    """
    check_range("mach", mach, *c.AERO_MACH_RANGE)
    check_range("alpha", alpha, -0.5 * math.pi, 0.5 * math.pi, unit="rad", inclusive=False)
    emax = math.radians(c.AERO_ELEVATOR_MAX_DEG)
    check_range("elevator", elevator, -emax, emax, unit="rad")
    check_range("altitude", altitude, 0.0, c.US76_MAX_GEOMETRIC_ALTITUDE_M, unit="m")


def _model_from(mesh_or_params_or_model, kwargs) -> PanelAeroModel:
    if isinstance(mesh_or_params_or_model, PanelAeroModel):
        if kwargs:
            raise PrahvInputError(f"options {sorted(kwargs)} cannot be applied to an existing PanelAeroModel")
        return mesh_or_params_or_model
    for key in ("s_ref", "l_ref"):
        if kwargs.get(key) is not None:
            check_positive(key, kwargs[key], unit="m^2" if key == "s_ref" else "m")
    if "x_cg" in kwargs:
        check_range("x_cg", kwargs["x_cg"], -1.0, 2.0, unit="of the body length")
    return PanelAeroModel(mesh_or_params_or_model, **kwargs)


def panel_coefficients(
    mesh_or_params,
    mach: Float[ArrayLike, "*batch"],
    alpha: Float[ArrayLike, "*batch"],
    elevator: Float[ArrayLike, "*batch"],
    altitude: Float[ArrayLike, "*batch"],
    **options,
) -> PanelCoefficients:
    """Panel-method coefficients of a mesh at a batch of flight conditions (validated, jitted).

    Args:
        mesh_or_params: a `Mesh`, geometry parameters, or a ready `PanelAeroModel`.
        mach: free-stream Mach number [-], 1.5..30.
        alpha: angle of attack [rad], |alpha| < pi/2.
        elevator: elevator deflection [rad], |elevator| <= 45 deg.
        altitude: geometric altitude [m], 0..86,000.
        **options: keyword-only options of `PanelAeroModel` (pressure_model, x_cg [-], z_cg [m],
            base_drag, friction, s_ref [m^2], l_ref [m], resolution, max_memory_bytes); not
            allowed with a ready model.

    Returns:
        `PanelCoefficients` of the broadcast shape of the conditions, with s_ref [m^2] and
        l_ref [m]. The batch is evaluated in chunks bounded by max_memory_bytes, split over all
        devices when there are several.

    Raises:
        PrahvInputError: a condition outside the envelope, NaN, or a bad option.

    Example:
        >>> r = panel_coefficients(mesh, 10.0, 0.05, 0.0, 30e3)            # doctest: +SKIP
        >>> float(r.CL)                                                    # doctest: +SKIP
    """
    validate_conditions(mach, alpha, elevator, altitude)
    shapes = [np.shape(x) for x in (mach, alpha, elevator, altitude)]
    try:
        np.broadcast_shapes(*shapes)
    except ValueError:
        raise PrahvInputError(
            f"mach, alpha, elevator, altitude must broadcast to one shape, got shapes {', '.join(map(str, shapes))}"
        ) from None
    model = _model_from(mesh_or_params, options)
    dtype = model.body.weights.dtype
    arrs = np.broadcast_arrays(*(np.asarray(x, dtype) for x in (mach, alpha, elevator, altitude)))
    shape = arrs[0].shape
    out = _jit_flat(model, *(jnp.asarray(a.reshape(-1)) for a in arrs), _device_mesh())
    return _pack(out, shape, model)


def panel_grid(
    model: PanelAeroModel,
    mach: Float[ArrayLike, " nM"],
    alpha: Float[ArrayLike, " na"],
    elevator: Float[ArrayLike, " nd"],
    altitude: Float[ArrayLike, " nh"],
) -> PanelCoefficients:
    """Coefficients on a full tensor grid of conditions (validated, jitted, sharded).

    Body panels are integrated once per (Mach, alpha), the moving fins once per Mach and
    distinct value of alpha + elevator (the only angle they see; on a grid in whole degrees,
    61 values instead of 21 x 41 pairs), base drag and friction once per (Mach, altitude).

    Args:
        model: the panel model.
        mach: Mach numbers [-] (nM,), 1.5..30.
        alpha: angles of attack [rad] (na,).
        elevator: elevator angles [rad] (nd,).
        altitude: geometric altitudes [m] (nh,).

    Returns:
        `PanelCoefficients` of shape (nM, na, nd, nh).

    Example:
        >>> r = panel_grid(model, [10.0], [0.0, 0.1], [0.0], [30e3])       # doctest: +SKIP
        >>> r.CL.shape                                                     # doctest: +SKIP
        (1, 2, 1, 1)
    """
    if not isinstance(model, PanelAeroModel):
        raise PrahvInputError(f"panel_grid needs a PanelAeroModel, got {type(model).__name__}")
    vals = [np.atleast_1d(np.asarray(x, float)) for x in (mach, alpha, elevator, altitude)]
    for name, v in zip(("mach", "alpha", "elevator", "altitude"), vals):
        if v.ndim != 1 or v.size == 0:
            raise PrahvInputError(f"{name} must be a non-empty 1-D array of grid values, got shape {v.shape}")
    validate_conditions(*vals)
    dtype = model.body.weights.dtype
    fin_alpha, fin_index = distinct_fin_angles(vals[1], vals[2])
    return _jit_grid(model, *(jnp.asarray(v, dtype) for v in vals), _device_mesh(),
                     jnp.asarray(fin_alpha, dtype), jnp.asarray(fin_index, jnp.int32))


def surface_pressure(
    mesh: Mesh,
    mach: float,
    alpha: float,
    elevator: float,
    *,
    pressure_model: AbstractPressureModel = DahlemBuck(),
) -> tuple[Float[Array, "tri 3 3"], Float[Array, " tri"]]:
    """Per-triangle Cp of a mesh at one condition, with the moving fins at `elevator`.

    Args:
        mesh: the mesh (any elevator it was built at).
        mach: Mach number [-]. alpha: angle of attack [rad]. elevator: elevator angle [rad].
        pressure_model: pressure model.

    Returns:
        (triangles [m] with the fins at `elevator`, Cp [-] per triangle; NaN on BASE and FIN_ROOT
        faces, which carry no panel pressure).

    Example:
        >>> tris, cp = surface_pressure(mesh, 10.0, 0.1, 0.0)             # doctest: +SKIP
    """
    tags = np.asarray(mesh.tags)
    tris = jnp.asarray(mesh.vertices)[mesh.faces]
    hinge = jnp.asarray(mesh.hinge_point, tris.dtype)
    rot = elevator_rotation(jnp.asarray(elevator, tris.dtype) - jnp.asarray(mesh.elevator, tris.dtype))
    rotated = hinge + jnp.einsum("ij,tvj->tvi", rot, tris - hinge)
    tris = jnp.where(jnp.asarray(tags == FIN_MOVING)[:, None, None], rotated, tris)
    area_vec, _ = triangle_vectors(tris)
    area = safe_norm(area_vec)
    n = area_vec / jnp.where(area > 0, area, 1.0)[:, None]
    sin_delta = -(n[:, 0] * jnp.cos(alpha) + n[:, 2] * jnp.sin(alpha))
    cp = pressure_model(sin_delta, jnp.asarray(mach, tris.dtype))
    carries = np.isin(tags, (BODY, FIN_FIXED, FIN_MOVING))
    return tris, jnp.where(jnp.asarray(carries), cp, jnp.nan)
