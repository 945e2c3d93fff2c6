"""The potential phi as a 3-D surface and a contour plot side by side (the paper's Fig. 3).

The potential is evaluated from a run's own parameters (its resolved configuration) or
from a config file (resolved by `apfsim --check`), over the workspace (navigation
function) or the robots' bounding box grown a little (quadratic potential; the
trajectories too when a run is given). Values outside free space (inside obstacles,
outside the workspace) are masked.

A 3-D run's (or config's) potential is drawn on a plane, --slice AXIS=VALUE (default z =
the target's z): the plane in the 3-D scene, and phi's contours on it with the balls it cuts
as discs (plot_slice).

    python -m apfsim_plot potential RUN-or-CONFIG [-o FILE.png|.pdf|.svg] [--slice z=1]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import model, scene, scene3d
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
         title: str | None = None, cmap: str = "viridis", plane: str | None = None):
    """Make the figure; returns (fig, info) with info['X'], ['Y'], ['Z'] of the contours.
    A 3-D run's potential is drawn on the plane `plane` ("z=1.5"; plot_slice)."""
    if params.dimension == 3:
        return plot_slice(params, run, plane, grid, surface_grid, levels, figsize, title, cmap)
    if plane is not None:
        raise ApfsimError(f"--slice {plane}: a 2-D run's potential is the plane itself "
                          f"(--slice takes a 3-D run, simulation.dimension = 3)")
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


def slice_extent(params: Params, axis: int, run: Run | None = None):
    """(umin, umax, vmin, vmax) of the plane's in-plane axes: the 3-D figure's box there."""
    box = model.plot_box(params, scene3d.run_points(run) if run is not None else None)
    u, v = model.slice_axes(axis)
    return (box[2 * u], box[2 * u + 1], box[2 * v], box[2 * v + 1]), box


def plot_slice(params: Params, run: Run | None = None, plane: str | None = None,
               grid: int = 200, surface_grid: int = 60, levels: int = 25,
               figsize=(13.0, 5.8), title: str | None = None, cmap: str = "viridis"):
    """A 3-D run's potential on a plane (docs/model.md, "3-D"): `plane` "AXIS=VALUE", by
    default z = the target's z. Left, 3-D axes: the plane coloured by phi (gid "slice"),
    the obstacle balls, the workspace sphere and the target; right, phi's contours on the
    plane, the balls it cuts as discs (radius sqrt(rho^2 - d^2), gids "cut:workspace",
    "cut:obstacle:K"), the target's foot on the plane. info: axis (0, 1, 2), value, axes
    (the in-plane axes), extent, X, Y, Z (the contours' grid: the in-plane coordinates and
    phi, NaN outside free space), discs (model.slice_discs)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle
    from matplotlib.ticker import MaxNLocator

    try:
        axis, value = model.parse_slice(plane, params)
    except ValueError as exc:
        raise ApfsimError(str(exc)) from None
    names = "xyz"
    extent, box = slice_extent(params, axis, run)
    if not box[2 * axis] <= value <= box[2 * axis + 1]:
        raise ApfsimError(f"--slice {names[axis]}={value:g}: the plane is outside the figure's "
                          f"box ({names[axis]} in [{box[2 * axis]:g}, {box[2 * axis + 1]:g}])")
    U, V, Z = model.slice_grid(params, axis, value, extent, grid, outside=np.nan)
    finite = Z[np.isfinite(Z)]
    if finite.size == 0:
        raise ApfsimError(f"the potential has no finite value on the plane {names[axis]} = "
                          f"{value:g} (no free space there)")
    zmin, zmax = (0.0, 1.0) if params.potential == "navigation" else \
        (float(finite.min()), float(finite.max()))
    if zmax <= zmin:
        zmax = zmin + 1.0
    u, v = model.slice_axes(axis)
    discs = model.slice_discs(params, axis, value)
    where = f"{names[axis]} = {value:g}"

    fig = plt.figure(figsize=figsize, layout="constrained")
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    Us, Vs, Zs = model.slice_grid(params, axis, value, extent, surface_grid, outside=np.nan)
    colours = plt.get_cmap(cmap)((np.nan_to_num(Zs, nan=zmin) - zmin) / (zmax - zmin))
    colours[~np.isfinite(Zs)] = (1.0, 1.0, 1.0, 0.0)      # outside free space: see-through
    xyz = [None, None, None]
    xyz[u], xyz[v], xyz[axis] = Us, Vs, np.full_like(Us, value)
    sl = ax3.plot_surface(*xyz, facecolors=colours, rstride=1, cstride=1, linewidth=0,
                          antialiased=False, shade=False)
    sl.set_gid("slice")
    scene3d.draw_balls(ax3, params)
    scene3d.draw_target(ax3, params, 160.0)
    scene3d.frame_box(ax3, box, f"the plane {where} in the workspace")

    lv = MaxNLocator(levels).tick_values(zmin, zmax)
    cf = ax2.contourf(U, V, Z, levels=lv, cmap=cmap)
    ax2.contour(U, V, Z, levels=lv, colors="black", linewidths=0.3, alpha=0.5)
    for kind, k, centre, radius in discs:
        if kind == "obstacle":
            c = Circle(tuple(centre), radius, facecolor="0.55", edgecolor="black", hatch="//",
                       linewidth=1.0)
            c.set_gid(f"cut:obstacle:{k}")
        else:
            c = Circle(tuple(centre), radius, fill=False, edgecolor="black", linewidth=1.8)
            c.set_gid("cut:workspace")
        ax2.add_patch(c)
    dt = float(params.target[axis]) - value
    ax2.plot([params.target[u]], [params.target[v]], ls="none", marker="*", ms=15,
             mfc="#F0E442", mec="black", gid="target",
             label="target" if abs(dt) < 1e-12 else f"target's foot ({names[axis]} {dt:+.3g} off)")
    ax2.legend(loc="upper right", fontsize=9, framealpha=0.9)
    ax2.set_xlim(extent[0], extent[1])
    ax2.set_ylim(extent[2], extent[3])
    ax2.set_aspect("equal")
    ax2.set_xlabel(names[u])
    ax2.set_ylabel(names[v])
    ax2.set_title(f"contours on {where} (balls cut as discs; white: outside free space)")
    cb = fig.colorbar(cf, ax=ax2, shrink=0.85)
    cb.set_label("phi")
    if title is None:
        what = (f"navigation function, kappa = {params.kappa:g}, "
                f"{len(params.obstacles)} obstacle ball{'s' if len(params.obstacles) != 1 else ''}"
                if params.potential == "navigation" else "quadratic potential")
        title = f"{params.case}: potential phi on the plane {where} ({what})"
    fig.suptitle(title)
    return fig, dict(axis=axis, value=value, axes=(u, v), extent=extent, box=box, X=U, Y=V,
                     Z=Z, discs=discs)


def add_arguments(ap):
    add_common_arguments(ap, "potential.png in the run's directory, or CONFIGNAME_potential.png in "
                             "the current directory", dpi=150,
                         runs=(("source", "RUN-or-CONFIG", "apfsim run (output directory or trajectory.h5), "
                                                           "or an apfsim config file (resolved by apfsim --check)"),),
                         grid=300, levels=25)
    ap.add_argument("--surface-grid", type=int, default=100, metavar="N",
                    help="surface grid points per axis (default: 100)")
    ap.add_argument("--slice", metavar="AXIS=VALUE", default=None, dest="plane",
                    help="a 3-D run's plane (x=, y= or z= a number; default: z = the "
                         "target's z)")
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
                      levels=args.levels, title=args.title, plane=args.plane)
        fig.savefig(out, dpi=args.dpi)
    finally:
        if r is not None:
            r.close()
    print(f"wrote {out}")
