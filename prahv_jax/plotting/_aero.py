"""Aerodynamics pictures: surface coloured by Cp, and lift/drag curves against alpha (paper Fig. 4/5)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def plot_cp_surface(
    triangles,
    cp,
    path: str | os.PathLike,
    *,
    title: str = "",
    force: bool = False,
) -> Path:
    """Write a PNG of the mesh surface coloured by the pressure coefficient of each triangle.

    Two orthographic views of the surface: from below (x-y plane, the windward side at
    positive alpha) and from the port side (x-z plane). Faces are drawn back to front, so each
    view shows the visible surface. The colour scale runs from 0 (leeward, shadowed) to the
    area-weighted 99th percentile of Cp, so the small stagnation region does not wash out the rest; higher
    values saturate (arrow on the colour bar). With a leeward expansion method (negative Cp) the scale
    is diverging: blue below 0 down to the area-weighted 1st percentile, red above. Faces without
    panel pressure (base) are grey.

    Args:
        triangles: (tri, 3, 3) vertex coordinates [m] at the plotted elevator.
        cp: (tri,) pressure coefficient [-] (NaN for faces without pressure, drawn grey).
        path: output PNG.
        title: figure title (e.g. the flight condition).
        force: overwrite an existing file.

    Returns:
        The path written.

    Example:
        >>> plot_cp_surface(tris, cp, "cp.png", title="Mach 10, alpha 5 deg")  # doctest: +SKIP
    """
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors
    from matplotlib.collections import PolyCollection

    from .._atomic import atomic_path, check_overwrite

    check_overwrite(path, force=force)
    tri = np.asarray(triangles, float)
    cp = np.asarray(cp, float)
    finite = np.isfinite(cp)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area = 0.5 * np.linalg.norm(normal, axis=1)
    vmin, vmax = 0.0, 1.0
    if finite.any():  # area-weighted 1st and 99th percentiles of Cp
        order = np.argsort(cp[finite])
        cum = np.cumsum(area[finite][order])
        vmax = float(cp[finite][order][np.searchsorted(cum, 0.99 * cum[-1])])
        vmin = min(0.0, float(cp[finite][order][np.searchsorted(cum, 0.01 * cum[-1])]))
    vmax = max(vmax, 1e-6)
    if vmin < 0.0:  # a leeward expansion method: diverging scale about Cp = 0
        norm, cmap, extend = colors.TwoSlopeNorm(vmin=vmin, vcenter=0.0, vmax=vmax), matplotlib.colormaps["RdBu_r"], "both"
    else:
        norm, cmap, extend = colors.Normalize(vmin=0.0, vmax=vmax), matplotlib.colormaps["magma_r"], "max"
    face = np.where(finite[:, None], cmap(norm(np.where(finite, cp, 0.0))), np.array([0.55, 0.6, 0.7, 1.0]))
    lo, hi = tri.reshape(-1, 3).min(0), tri.reshape(-1, 3).max(0)
    span = float(np.max(hi - lo))

    fig, axes = plt.subplots(2, 1, figsize=(11, 7.0), constrained_layout=True)
    views = (
        (axes[0], 2, +1, (0, 1), "y [m]", "seen from below (windward side at alpha > 0), nose left"),
        (axes[1], 1, +1, (0, 2), "z [m] (up)", "seen from the port side (y < 0)"),
    )
    for ax, depth_axis, toward, (u, v), ylabel, label in views:
        vis = normal[:, depth_axis] < 0  # faces looking toward -depth_axis (the viewer)
        order = np.argsort(-tri[vis].mean(1)[:, depth_axis] * toward)  # far faces first
        polys = tri[vis][order][:, :, [u, v]]
        if depth_axis == 2:
            polys = polys * np.array([1.0, -1.0])  # looking up from below: mirror y
        ax.add_collection(PolyCollection(polys, facecolors=face[vis][order], edgecolors=face[vis][order], linewidths=0.2))
        ax.set_xlim(lo[0] - 0.03 * span, hi[0] + 0.03 * span)
        ext = max(abs(lo[v]), abs(hi[v])) * 1.1
        ax.set_ylim(-ext, ext)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m] (aft)")
        ax.set_ylabel(ylabel if depth_axis != 2 else "-y [m]")
        ax.set_title(label, fontsize=10)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, label="Cp [-]", extend=extend, shrink=0.9)
    if title:
        fig.suptitle(title, fontsize=10 if len(title) > 90 else 12)  # long method lists fit the width
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return Path(path)


def plot_aero_curves(
    alpha_deg,
    mach,
    cl,
    cd,
    path: str | os.PathLike,
    *,
    title: str = "",
    force: bool = False,
) -> Path:
    """Write a PNG with CL and CD against alpha, one line per Mach number (paper Fig. 4/5 style).

    Args:
        alpha_deg: (na,) angles of attack [deg].
        mach: (nM,) Mach numbers [-].
        cl: (nM, na) lift coefficients [-].
        cd: (nM, na) drag coefficients [-].
        path: output PNG.
        title: figure title (e.g. altitude, elevator, references).
        force: overwrite an existing file.

    Returns:
        The path written.

    Example:
        >>> plot_aero_curves(a, [5, 10], cl, cd, "curves.png")  # doctest: +SKIP
    """
    import matplotlib
    import matplotlib.pyplot as plt

    from .._atomic import atomic_path, check_overwrite

    check_overwrite(path, force=force)
    alpha_deg = np.asarray(alpha_deg, float)
    cl, cd = np.asarray(cl, float), np.asarray(cd, float)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    colours = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.9, len(mach)))
    for i, m in enumerate(mach):
        a1.plot(alpha_deg, cl[i], "o-", ms=3, color=colours[i], label=f"Mach {float(m):g}")
        a2.plot(alpha_deg, cd[i], "o-", ms=3, color=colours[i], label=f"Mach {float(m):g}")
    a1.set_xlabel("angle of attack [deg]")
    a1.set_ylabel("CL [-]")
    a2.set_xlabel("angle of attack [deg]")
    a2.set_ylabel("CD [-]")
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
    a1.axhline(0.0, color="k", lw=0.5)
    a2.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return Path(path)
