"""Plain NumPy implementation of the panel engine (Eq. 1-3 and 7 pressure part), as a baseline.

Used by benchmarks/panel_throughput.py (speed ratio) and tests/test_panels.py (equality). It is
written the obvious way: per chunk of conditions, rotate the moving-fin normals and centroids,
take the impact angle with arcsin, evaluate Dahlem-Buck as printed (bracket bounded by 5), and sum
forces and moments about the centre of mass.
"""

from __future__ import annotations

import math

import numpy as np

GAMMA = 1.4
BODY, BASE, FIN_FIXED, FIN_MOVING = 0, 1, 2, 3


def stagnation_k(mach):
    """K(M) [-], Rayleigh pitot (paper Eq. 2), gamma 1.4."""
    m2 = np.asarray(mach, float) ** 2
    g = GAMMA
    return 2.0 / (g * m2) * (((g + 1) / (2 * g * m2 - g + 1)) ** (1 / (g - 1)) * ((g + 1) / 2 * m2) ** (g / (g - 1)) - 1.0)


def dahlem_buck(sin_delta, k):
    """Cp [-] from sin(delta) [-] (any shape) and K [-] (broadcast)."""
    delta = np.arcsin(np.clip(sin_delta, -1.0, 1.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        bracket = np.minimum(1.0 / np.sin(4.0 * np.where(delta > 0, delta, 1.0)) ** 0.75 + 1.0, 5.0)
    cp = np.where(delta > math.radians(22.5), k, bracket) * np.sin(delta) ** 2
    return np.where(delta > 0, cp, 0.0)


def panel_geometry(vertices, faces):
    """(unit normals, areas, centroids) of triangles."""
    t = np.asarray(vertices)[np.asarray(faces)]
    cross = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
    area = 0.5 * np.linalg.norm(cross, axis=1)
    return cross / (2.0 * area[:, None]), area, t.mean(axis=1)


def numpy_pressure_coefficients(vertices, faces, tags, hinge, mach, alpha, elevator, *, x_cg_m, z_cg_m,
                                s_ref, l_ref, chunk=64, dtype=np.float64):
    """Pressure CA_w, CN and Cm about (x_cg_m, 0, z_cg_m) for 1-D condition arrays.

    Args:
        vertices [m], faces, tags: the mesh at elevator 0. hinge: hinge point [m].
        mach [-], alpha [rad], elevator [rad]: 1-D arrays. x_cg_m, z_cg_m [m], s_ref [m^2], l_ref [m].

    Returns:
        (CA_w, CN, Cm) arrays [-].
    """
    tags = np.asarray(tags)
    keep = np.isin(tags, (BODY, FIN_FIXED, FIN_MOVING))
    n, area, cen = (x.astype(dtype) for x in panel_geometry(vertices, np.asarray(faces)[keep]))
    moving = tags[keep] == FIN_MOVING
    cg = np.array([x_cg_m, 0.0, z_cg_m], dtype)
    hinge = np.asarray(hinge, dtype)
    nb, ab, rb = n[~moving], area[~moving], cen[~moving] - cg
    nf, af, cf = n[moving], area[moving], cen[moving] - hinge
    out = np.empty((3, len(mach)), dtype)
    for i in range(0, len(mach), chunk):
        m = np.asarray(mach[i:i + chunk], dtype)
        a = np.asarray(alpha[i:i + chunk], dtype)
        d = np.asarray(elevator[i:i + chunk], dtype)
        k = stagnation_k(m).astype(dtype)[:, None]
        v = np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], -1)  # (c, 3)
        # body panels
        cp = dahlem_buck(-(v @ nb.T), k)  # (c, tb)
        fb = -(cp * ab)[:, :, None] * nb  # (c, tb, 3)
        fx, fz = fb[..., 0].sum(1), fb[..., 2].sum(1)
        my = (rb[None, :, 2] * fb[..., 0] - rb[None, :, 0] * fb[..., 2]).sum(1)
        if len(nf):
            cd, sd = np.cos(d)[:, None], np.sin(d)[:, None]
            nxr = cd * nf[None, :, 0] + sd * nf[None, :, 2]  # R(d) n
            nzr = -sd * nf[None, :, 0] + cd * nf[None, :, 2]
            rx = hinge[0] - cg[0] + cd * cf[None, :, 0] + sd * cf[None, :, 2]
            rz = hinge[2] - cg[2] - sd * cf[None, :, 0] + cd * cf[None, :, 2]
            s = -(nxr * v[:, None, 0] + nzr * v[:, None, 2])
            cpf = dahlem_buck(s, k) * af
            ffx, ffz = -cpf * nxr, -cpf * nzr
            fx = fx + ffx.sum(1)
            fz = fz + ffz.sum(1)
            my = my + (rz * ffx - rx * ffz).sum(1)
        out[0, i:i + chunk] = fx / s_ref
        out[1, i:i + chunk] = fz / s_ref
        out[2, i:i + chunk] = my / (s_ref * l_ref)
    return out[0], out[1], out[2]
