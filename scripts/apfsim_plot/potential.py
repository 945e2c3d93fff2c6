"""The potential phi as a 3-D surface and a contour plot side by side (the paper's Fig. 3).

The potential is evaluated from a run's own parameters (its resolved configuration) or
from a config file (resolved by `apfsim --check`), over the workspace (navigation
function) or the robots' bounding box grown a little (quadratic potential; the
trajectories too when a run is given). Values outside free space (inside obstacles,
outside the workspace) are masked.

    python -m apfsim_plot potential RUN-or-CONFIG [-o FILE.png|.pdf|.svg]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import model, scene
from .cli import ApfsimError, check_output, setup_matplotlib, add_arguments as add_common_arguments
from .params import Params
from .reader import HDF5_NAME, HDF5_SUFFIXES, Run, load_params_or_run

SUMMARY = "the potential phi as a 3-D surface and contours"


def compute_grid(params: Params, run: Run | None = None, n: int = 200, extent=None):
    """(extent, X, Y, PHI): phi on an n x n grid, NaN outside free space."""
    if extent is None:
        extent = model.plot_extent(params, scene.run_points(run) if run is not None else None)
    X, Y, Z = model.potential_grid(params, extent, n, outside=np.nan)
    return extent, X, Y, Z


def free_space_triangulation(params: Params, extent, n: int):
    """(triangulation, z) of free space for the 3-D surface: the grid points in free
    space plus points on every boundary circle (where the navigation function is 1),
    triangles outside free space masked, so that the surface ends cleanly at the
    obstacles and the workspace boundary instead of in a jagged staircase."""
    from matplotlib.tri import Triangulation

    xs = np.linspace(extent[0], extent[1], n)
    ys = np.linspace(extent[2], extent[3], n)
    X, Y = np.meshgrid(xs, ys)
    pts = [np.column_stack([X.ravel(), Y.ravel()])]
    step = min(xs[1] - xs[0], ys[1] - ys[0])
    discs = ([params.workspace] if params.workspace is not None else []) + params.obstacles
    for d in discs:
        k = max(16, int(2 * np.pi * d.radius / step))
        a = np.linspace(0.0, 2 * np.pi, k, endpoint=False)
        pts.append(d.center + d.radius * np.column_stack([np.cos(a), np.sin(a)]))
    pts = np.concatenate(pts)
    free = model.free_space(params, pts[:, 0], pts[:, 1])
    boundary = np.zeros(len(pts), dtype=bool)
    boundary[n * n:] = True
    # A boundary point counts when no *other* disc takes it out of free space.
    tol = 1e-9 * max(abs(extent[1] - extent[0]), 1.0)
    obs_c, ws_c = model.clearance(params, pts)
    margins = [obs_c[:, k] for k in range(obs_c.shape[1])]
    if ws_c is not None:
        margins.append(ws_c)
    on_edge_ok = np.all(np.stack(margins) > -tol, axis=0) if margins else boundary
    keep = free | (boundary & on_edge_ok)
    pts = pts[keep]
    z = model.phi(params, pts[:, 0], pts[:, 1])     # apfsim's own values
    if params.potential == "navigation":
        z[boundary[keep]] = 1.0                     # its value on every boundary
    tri = Triangulation(pts[:, 0], pts[:, 1])
    cx = pts[tri.triangles, 0].mean(axis=1)
    cy = pts[tri.triangles, 1].mean(axis=1)
    tri.set_mask(~model.free_space(params, cx, cy))
    return tri, z


def plot(params: Params, run: Run | None = None, grid: int = 200,
         surface_grid: int = 100, levels: int = 25, figsize=(13.0, 5.8),
         title: str | None = None, cmap: str = "viridis"):
    """Make the figure; returns (fig, info) with info['X'], ['Y'], ['Z'] of the contours."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle
    from matplotlib.ticker import MaxNLocator

    extent, X, Y, Z = compute_grid(params, run, grid)
    _, Xs, Ys, Zs = compute_grid(params, run, surface_grid, extent)
    finite = Z[np.isfinite(Z)]
    if finite.size == 0:
        raise ApfsimError("the potential has no finite value over the plotted area "
                          "(no free space there)")
    zmin, zmax = float(finite.min()), float(finite.max())
    if params.potential == "navigation":
        zmin, zmax = 0.0, 1.0
    if zmax <= zmin:
        zmax = zmin + 1.0

    fig = plt.figure(figsize=figsize, layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)

    has_discs = params.workspace is not None or bool(params.obstacles)
    if has_discs:
        tri, tz = free_space_triangulation(params, extent, surface_grid)
        surf = ax3.plot_trisurf(tri, tz, cmap=cmap, vmin=zmin, vmax=zmax, linewidth=0,
                                antialiased=False)
    else:
        surf = ax3.plot_surface(Xs, Ys, Zs, cmap=cmap, vmin=zmin, vmax=zmax, rstride=1,
                                cstride=1, linewidth=0, antialiased=False)
    surf.set_gid("surface")
    ax3.set_xlim(extent[0], extent[1])
    ax3.set_ylim(extent[2], extent[3])
    ax3.set_zlim(zmin, zmax)
    wx, wy = extent[1] - extent[0], extent[3] - extent[2]
    ax3.set_box_aspect((wx, wy, 0.6 * max(wx, wy)))
    ax3.set_xlabel("x")
    ax3.set_ylabel("y")
    ax3.set_zlabel("phi")
    ax3.view_init(elev=30, azim=-125)
    ax3.set_title("surface")

    lv = MaxNLocator(levels).tick_values(zmin, zmax)
    cf = ax2.contourf(X, Y, Z, levels=lv, cmap=cmap)
    ax2.contour(X, Y, Z, levels=lv, colors="black", linewidths=0.3, alpha=0.5)
    for ob in params.obstacles:
        ax2.add_patch(Circle(tuple(ob.center), ob.radius, facecolor="0.55",
                             edgecolor="black", hatch="//", linewidth=1.0))
    if params.workspace is not None:
        ax2.add_patch(Circle(tuple(params.workspace.center), params.workspace.radius,
                             fill=False, edgecolor="black", linewidth=1.8))
    ax2.plot([params.target[0]], [params.target[1]], ls="none", marker="*", ms=15,
             mfc="#F0E442", mec="black", label="target")
    ax2.plot(params.positions[:, 0], params.positions[:, 1], ls="none", marker="o",
             ms=5 if params.n_robots <= 50 else (2 if params.n_robots <= 5000 else 0.5),
             mfc="white", mec="black", label="robots' start")
    ax2.legend(loc="upper right", fontsize=9, framealpha=0.9)
    ax2.set_xlim(extent[0], extent[1])
    ax2.set_ylim(extent[2], extent[3])
    ax2.set_aspect("equal")
    ax2.set_xlabel("x")
    ax2.set_ylabel("y")
    ax2.set_title("contours" + (" (white: outside free space)" if has_discs else ""))
    cb = fig.colorbar(cf, ax=ax2, shrink=0.85)
    cb.set_label("phi")

    if title is None:
        what = (f"navigation function, kappa = {params.kappa:g}, "
                f"{len(params.obstacles)} obstacle{'s' if len(params.obstacles) != 1 else ''}"
                if params.potential == "navigation" else "quadratic potential")
        title = f"{params.case}: potential phi ({what})"
    fig.suptitle(title)
    return fig, dict(extent=extent, X=X, Y=Y, Z=Z)


def add_arguments(ap):
    add_common_arguments(ap, "potential.png in the run's directory, or CONFIGNAME_potential.png in "
                             "the current directory", dpi=150,
                         runs=(("source", "RUN-or-CONFIG", "apfsim run (output directory or trajectory.h5), "
                                                           "or an apfsim config file (resolved by apfsim --check)"),),
                         grid=300, levels=25)
    ap.add_argument("--surface-grid", type=int, default=100, metavar="N",
                    help="surface grid points per axis (default: 100)")
    ap.add_argument("--apfsim", metavar="PROGRAM", default=None,
                    help="the apfsim program that resolves a config file (default: "
                         "$APFSIM, apfsim on PATH, or build/release/apfsim)")


def run(args):
    src = Path(args.source)
    if src.is_dir():
        default = src / "potential.png"
    elif src.suffix.lower() in HDF5_SUFFIXES or src.name == HDF5_NAME:
        default = src.parent / "potential.png"
    else:
        default = Path(src.stem + "_potential.png")
    out = check_output(args.output or default)
    if args.grid < 2 or args.surface_grid < 2:
        raise ApfsimError("--grid and --surface-grid must be >= 2")
    params, r = load_params_or_run(src, apfsim=args.apfsim)
    try:
        setup_matplotlib()
        fig, _ = plot(params, r, grid=args.grid, surface_grid=args.surface_grid,
                      levels=args.levels, title=args.title)
        fig.savefig(out, dpi=args.dpi)
    finally:
        if r is not None:
            r.close()
    print(f"wrote {out}")
