#!/usr/bin/env python3
"""Robot paths and the formation over the potential (the 2005 paper's Figures 6 and 8).

Draws each robot's path, the formation as its edges (or its outline for large
formations) every --every time units, over filled contours of phi, with the obstacles,
the workspace boundary, the start positions and the target. All paths are one
LineCollection and are subsampled to --max-points rows per robot, so runs of 1000+
robots stay fast. The scene-drawing functions here are shared by animate.py and
compare_runs.py.

    plot_trajectories.py OUTDIR [-o FILE.png|.pdf|.svg] [--every DT]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import apfsim_io as aio  # noqa: E402

MAX_LEGEND_ROBOTS = 10
MAX_EDGE_SEGMENTS = 60000      # above this, --polygon auto draws formation outlines


# ---------------------------------------------------------------------------------------
# Data selection (matplotlib-free, so tests can check what is drawn)
# ---------------------------------------------------------------------------------------

def subsample_rows(n_rows: int, max_points: int | None) -> np.ndarray:
    """Row indices to draw: all rows, or max_points of them evenly, first and last kept."""
    if not max_points or max_points <= 0 or n_rows <= max_points:
        return np.arange(n_rows)
    return np.unique(np.linspace(0, n_rows - 1, max(int(max_points), 2)).round().astype(int))


def nice_step(span: float, parts: int = 8) -> float:
    """A round number (1, 2 or 5 times a power of ten) near span / parts."""
    if not span > 0 or not math.isfinite(span):
        return 1.0
    raw = span / parts
    p = 10.0 ** math.floor(math.log10(raw))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * p >= raw * 0.999:
            return m * p
    return 10.0 * p


def snapshot_rows(t: np.ndarray, every: float | None) -> np.ndarray:
    """Rows at t_0, t_0 + every, t_0 + 2 every, ... (the first row at or after each) and
    the last row."""
    if every is None or not every > 0:
        return np.array([0, len(t) - 1]) if len(t) > 1 else np.array([0])
    times = t[0] + every * np.arange(int(math.floor((t[-1] - t[0]) / every + 1e-9)) + 1)
    rows = np.searchsorted(t, times - 1e-9 * max(abs(every), 1.0))
    rows = np.clip(rows, 0, len(t) - 1)
    return np.unique(np.append(rows, len(t) - 1))


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices of the convex hull of points (K, 2), counter-clockwise (monotone chain)."""
    pts = points[np.all(np.isfinite(points), axis=1)]
    pts = np.unique(pts, axis=0)
    if len(pts) <= 2:
        return pts

    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower = half(pts)
    upper = half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def formation_segments(q: np.ndarray, edges: np.ndarray, mode: str) -> np.ndarray:
    """Line segments (K, 2, 2) drawing the formation at positions q (N, 2).

    mode "edges": one segment per edge; "hull": the formation's outline; "none": none.
    """
    if mode == "none" or len(q) < 2:
        return np.zeros((0, 2, 2))
    if mode == "edges":
        return np.stack([q[edges[:, 0]], q[edges[:, 1]]], axis=1)
    hull = convex_hull(q)
    if len(hull) < 2:
        return np.zeros((0, 2, 2))
    return np.stack([hull, np.roll(hull, -1, axis=0)], axis=1)


def polygon_mode(requested: str, n_edges: int, n_snapshots: int) -> str:
    if requested != "auto":
        return requested
    return "edges" if n_edges * max(n_snapshots, 1) <= MAX_EDGE_SEGMENTS else "hull"


def trajectory_arrays(run: aio.Run, max_points: int | None = None):
    """(rows, paths): the row indices drawn and the positions drawn, (len(rows), N, 2)."""
    rows = subsample_rows(len(run.t), max_points)
    return rows, run.q[rows]


# ---------------------------------------------------------------------------------------
# Scene drawing (shared by animate.py and compare_runs.py)
# ---------------------------------------------------------------------------------------

def background_cmap():
    """A light grey ramp, so the robots' colours stay readable on top."""
    import matplotlib
    from matplotlib.colors import LinearSegmentedColormap
    base = matplotlib.colormaps["Greys"]
    return LinearSegmentedColormap.from_list(
        "apfsim_bg", [base(v) for v in np.linspace(0.02, 0.55, 64)])


def draw_potential(ax, params: aio.Params, extent, grid: int = 250, levels: int = 20,
                   colorbar: str | None = "bottom"):
    """Filled contours of phi over extent, masked outside free space."""
    X, Y, Z = aio.potential_grid(params, extent, grid, outside=np.nan)
    finite = Z[np.isfinite(Z)]
    if finite.size == 0:
        return None
    lo, hi = float(finite.min()), float(finite.max())
    if params.potential == "navigation":
        lv = np.linspace(0.0, 1.0, levels + 1)
    else:
        from matplotlib.ticker import MaxNLocator
        lv = MaxNLocator(levels).tick_values(lo, hi if hi > lo else lo + 1.0)
    cf = ax.contourf(X, Y, Z, levels=lv, cmap=background_cmap(), zorder=0)
    ax.contour(X, Y, Z, levels=lv, colors="0.45", linewidths=0.3, alpha=0.7, zorder=1)
    if colorbar:
        cb = ax.figure.colorbar(cf, ax=ax, location=colorbar, shrink=0.7, aspect=40,
                                pad=0.01)
        cb.set_label("potential phi")
    return cf


def draw_obstacles(ax, params: aio.Params):
    """Obstacles as hatched discs, the workspace boundary as a thick circle."""
    from matplotlib.patches import Circle
    for ob in params.obstacles:
        ax.add_patch(Circle(tuple(ob.center), ob.radius, facecolor="0.25", edgecolor="black",
                            hatch="//", linewidth=1.0, alpha=0.85, zorder=2))
    if params.workspace is not None:
        ax.add_patch(Circle(tuple(params.workspace.center), params.workspace.radius,
                            fill=False, edgecolor="black", linewidth=1.8, zorder=2))


def draw_paths(ax, paths: np.ndarray, colors, linewidth=1.4, linestyle="solid",
               alpha=1.0, gid="paths"):
    """All robots' paths (T, N, 2) as one LineCollection."""
    from matplotlib.collections import LineCollection
    segs = [paths[:, i, :] for i in range(paths.shape[1])]
    lc = LineCollection(segs, colors=colors, linewidths=linewidth, linestyles=linestyle,
                        alpha=alpha, zorder=4)
    lc.set_gid(gid)
    ax.add_collection(lc)
    return lc


def path_style(n: int) -> dict:
    """Thinner, lighter lines when there are many robots."""
    if n <= 20:
        return dict(linewidth=1.6, alpha=1.0)
    return dict(linewidth=max(0.3, 1.6 * math.sqrt(20.0 / n)), alpha=0.7)


def draw_markers(ax, params: aio.Params, start: np.ndarray, end: np.ndarray, colors):
    n = len(start)
    size = 36 if n <= 50 else max(4.0, 36 * 50 / n)
    ax.scatter(start[:, 0], start[:, 1], s=size, facecolors="white", edgecolors="black",
               linewidths=0.9, zorder=6, gid="start")
    ax.scatter(end[:, 0], end[:, 1], s=size, c=colors, edgecolors="black", linewidths=0.5,
               zorder=6, gid="end")
    ax.scatter([params.target[0]], [params.target[1]], s=220, marker="*", c="#F0E442",
               edgecolors="black", linewidths=1.0, zorder=7, gid="target")


def frame_scene(ax, extent, title: str):
    """The plane's frame shared by every scene plot: limits, equal axes, labels, title."""
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_title(title)


def legend_handles(names, colors, extra=()):
    """Proxy artists: one line per robot (the first few for large runs), then extras."""
    from matplotlib.lines import Line2D
    handles = []
    n = len(names)
    shown = n if n <= MAX_LEGEND_ROBOTS else 3
    for i in range(shown):
        handles.append(Line2D([], [], color=colors[i], lw=2, label=f"robot {names[i]}"))
    if shown < n:
        handles.append(Line2D([], [], color="none", label=f"... ({n} robots,"))
        handles.append(Line2D([], [], color="none", label="    colour by index)"))
    handles.extend(extra)
    return handles


def scene_extras(params: aio.Params, formation_label: str | None):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    extra = [Line2D([], [], ls="none", marker="o", mfc="white", mec="black", label="start"),
             Line2D([], [], ls="none", marker="*", ms=13, mfc="#F0E442", mec="black",
                    label="target")]
    if formation_label:
        extra.append(Line2D([], [], color="black", lw=0.8, label=formation_label))
    if params.obstacles:
        extra.append(Patch(facecolor="0.25", edgecolor="black", hatch="//", label="obstacle"))
    if params.workspace is not None:
        extra.append(Line2D([], [], color="black", lw=1.8, label="workspace boundary"))
    return extra


def run_title(run: aio.Run, what: str) -> str:
    p = run.params
    title = f"{p.case}: {what} ({p.potential} potential, {p.n_robots} robots)"
    if run.stopped_early:
        title += f"\nrun stopped at t = {run.t[-1]:.6g} of {p.t_end:.6g}"
    return title


# ---------------------------------------------------------------------------------------
# The figure
# ---------------------------------------------------------------------------------------

def plot(run: aio.Run, every: float | None = None, max_points: int | None = 2000,
         polygon: str = "auto", grid: int = 250, levels: int = 20, figsize=(9.0, 7.5),
         title: str | None = None):
    """Make the figure. Returns (fig, info); info has what was drawn: 'rows', 'paths',
    'snapshot_rows', 'polygon', 'every', 'extent'."""
    import matplotlib.pyplot as plt

    p = run.params
    span = float(run.t[-1] - run.t[0])
    if every is None:
        every = nice_step(span)
    rows, paths = trajectory_arrays(run, max_points)
    snaps = snapshot_rows(run.t, every)
    mode = polygon_mode(polygon, p.n_edges, len(snaps))
    extent = aio.plot_extent(p, run.q[rows])
    colors = aio.robot_colors(p.n_robots)

    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    draw_potential(ax, p, extent, grid, levels)
    draw_obstacles(ax, p)
    from matplotlib.collections import LineCollection
    seg = [formation_segments(run.q[k], p.edges, mode) for k in snaps]
    seg = np.concatenate(seg) if seg else np.zeros((0, 2, 2))
    if len(seg):
        fc = LineCollection(seg, colors="black", linewidths=0.8, alpha=0.75, zorder=3)
        fc.set_gid("formation")
        ax.add_collection(fc)
    draw_paths(ax, paths, colors, **path_style(p.n_robots))
    draw_markers(ax, p, run.q[0], run.q[-1], colors)

    label = None
    if mode != "none" and len(seg):
        label = ("formation outline" if mode == "hull" else "formation") + f", Δt = {every:g}"
    fig.legend(handles=legend_handles(p.names, colors, scene_extras(p, label)),
               loc="outside right upper", fontsize=9, framealpha=0.9)
    frame_scene(ax, extent, title or run_title(run, "trajectories"))
    info = dict(rows=rows, paths=paths, snapshot_rows=snaps, polygon=mode, every=every,
                extent=extent)
    return fig, info


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        description="Plot robot paths and the formation over the potential's contours "
                    "from an apfsim output directory.")
    ap.add_argument("outdir", help="apfsim output directory (Robot*.dat and run.cfg)")
    ap.add_argument("-o", "--output", metavar="FILE",
                    help="image to write; format from the extension: .png, .pdf or .svg "
                         "(default: OUTDIR/trajectories.png)")
    ap.add_argument("--every", type=float, default=None, metavar="DT",
                    help="draw the formation every DT time units (default: about 8 times "
                         "over the run)")
    ap.add_argument("--max-points", type=int, default=2000, metavar="N",
                    help="draw at most N rows of each path, evenly subsampled, first and "
                         "last kept; 0 draws every row (default: 2000)")
    ap.add_argument("--polygon", choices=("auto", "edges", "hull", "none"), default="auto",
                    help="draw the formation as its edges, its outline (convex hull) or "
                         "not at all; auto: edges unless there are too many (default)")
    ap.add_argument("--grid", type=int, default=250, metavar="N",
                    help="potential grid points per axis (default: 250)")
    ap.add_argument("--levels", type=int, default=20, help="contour levels (default: 20)")
    ap.add_argument("--dpi", type=int, default=150, help="raster resolution (default: 150)")
    ap.add_argument("--title", default=None, help="figure title (default: names the case)")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    out = aio.check_output(args.output or Path(args.outdir) / "trajectories.png")
    if args.every is not None and not args.every > 0:
        raise aio.ApfsimError(f"--every must be > 0, got {args.every:g}")
    if args.grid < 2:
        raise aio.ApfsimError(f"--grid must be >= 2, got {args.grid}")
    run = aio.read_run(args.outdir)
    aio.setup_matplotlib()
    fig, _ = plot(run, every=args.every, max_points=args.max_points, polygon=args.polygon,
                  grid=args.grid, levels=args.levels, title=args.title)
    fig.savefig(out, dpi=args.dpi)
    print(f"wrote {out}")


if __name__ == "__main__":
    sys.exit(aio.run_cli(main))
