"""The plane scene shared by the trajectories, animate and compare commands: which rows
and robots are drawn (matplotlib-free, so tests can check what is drawn), and the
drawing of the potential, the obstacles, the paths, the markers and the legend."""

from __future__ import annotations

import math

import numpy as np

from . import model
from .params import Params

MAX_LEGEND_ROBOTS = 10
MAX_EDGE_SEGMENTS = 60000      # above this, polygon "auto" draws formation outlines
MAX_PATHS = 1000               # robots whose paths are drawn (every k-th beyond)


# ---------------------------------------------------------------------------------------
# Selection
# ---------------------------------------------------------------------------------------

def subsample_rows(n_rows: int, max_points: int | None) -> np.ndarray:
    """Row indices to draw: all rows, or max_points of them evenly, first and last kept."""
    if not max_points or max_points <= 0 or n_rows <= max_points:
        return np.arange(n_rows)
    return np.unique(np.linspace(0, n_rows - 1, max(int(max_points), 2)).round().astype(int))


def path_robots(n_robots: int, max_paths: int | None) -> np.ndarray:
    """Indices of the robots whose paths are drawn: all, or every k-th (the first kept)
    so that at most max_paths are."""
    if not max_paths or max_paths <= 0 or n_robots <= max_paths:
        return np.arange(n_robots)
    return np.arange(0, n_robots, int(math.ceil(n_robots / max_paths)))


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


def _cross(o, a, b):
    return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) \
        - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Vertices of the convex hull of points (K, 2), counter-clockwise (monotone chain).
    Points strictly inside the polygon of the extreme points in 8 directions cannot be
    vertices and are discarded first (vectorized), so large formations stay fast."""
    pts = points[np.all(np.isfinite(points), axis=1)]
    if len(pts) > 64:
        keys = (pts[:, 0], pts[:, 0] + pts[:, 1], pts[:, 1], pts[:, 1] - pts[:, 0],
                -pts[:, 0], -pts[:, 0] - pts[:, 1], -pts[:, 1], pts[:, 0] - pts[:, 1])
        poly = pts[[int(np.argmax(k)) for k in keys]]      # counter-clockwise order
        poly = poly[np.r_[True, np.any(poly[1:] != poly[:-1], axis=1)]]
        if len(poly) > 1 and np.all(poly[-1] == poly[0]):
            poly = poly[:-1]
        if len(poly) >= 3:
            nxt = np.roll(poly, -1, axis=0)
            inside = np.ones(len(pts), dtype=bool)
            for a, b in zip(poly, nxt):
                inside &= _cross(a, b, pts) > 0
            pts = pts[~inside]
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


def run_points(run, max_points: int = 400) -> np.ndarray:
    """Positions that bound a run's trajectories: the drawn robots' paths at a few
    hundred rows, and every robot at the first and the last row."""
    rows = subsample_rows(run.n_rows, max_points)
    robots = path_robots(run.n_robots, MAX_PATHS)
    ends = run.positions([0, run.n_rows - 1])
    return np.concatenate([run.positions(rows, robots).reshape(-1, 2), ends.reshape(-1, 2)])


def run_title(run, what: str) -> str:
    p = run.params
    title = f"{p.case}: {what} ({p.potential} potential, {p.n_robots} robots)"
    if run.stopped_early:
        title += f"\nrun stopped at t = {run.t[-1]:.6g} of {p.t_end:.6g}"
    return title


# ---------------------------------------------------------------------------------------
# Drawing
# ---------------------------------------------------------------------------------------

def background_cmap():
    """A light grey ramp, so the robots' colours stay readable on top."""
    import matplotlib
    from matplotlib.colors import LinearSegmentedColormap
    base = matplotlib.colormaps["Greys"]
    return LinearSegmentedColormap.from_list(
        "apfsim_bg", [base(v) for v in np.linspace(0.02, 0.55, 64)])


def draw_potential(ax, params: Params, extent, grid: int = 250, levels: int = 20,
                   colorbar: str | None = "bottom"):
    """Filled contours of phi over extent, masked outside free space."""
    X, Y, Z = model.potential_grid(params, extent, grid, outside=np.nan)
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


def draw_obstacles(ax, params: Params):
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
    """Robots' paths (T, M, 2) as one LineCollection."""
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


def marker_size(n: int, base: float = 36.0) -> float:
    return base if n <= 50 else max(0.5, base * 50 / n)


def draw_markers(ax, params: Params, start: np.ndarray, end: np.ndarray, colors):
    size = marker_size(len(start))
    ax.scatter(start[:, 0], start[:, 1], s=size, facecolors="white", edgecolors="black",
               linewidths=0.9 if len(start) <= 1000 else 0.1, zorder=6, gid="start")
    ax.scatter(end[:, 0], end[:, 1], s=size, c=colors, edgecolors="black",
               linewidths=0.5 if len(end) <= 1000 else 0.0, zorder=6, gid="end")
    ax.scatter([params.target[0]], [params.target[1]], s=220, marker="*", c="#F0E442",
               edgecolors="black", linewidths=1.0, zorder=7, gid="target")


def draw_headings(ax, q: np.ndarray, heading: np.ndarray, extent, colors, gid: str = "headings"):
    """Unicycles drawn with their heading: an arrow from each robot's centre q along
    (cos theta, sin theta), 4 % of the plot's width long (docs/model.md, "Robot models")."""
    length = 0.04 * float(extent[1] - extent[0])
    u, v = np.cos(heading) * length, np.sin(heading) * length
    return ax.quiver(q[:, 0], q[:, 1], u, v, color=colors, angles="xy", scale_units="xy", scale=1,
                     width=0.004, zorder=7, gid=gid)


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


def scene_extras(params: Params, formation_label: str | None):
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


# ---------------------------------------------------------------------------------------
# Bodies and robot-robot contact (docs/model.md, "Bodies and contact")
# ---------------------------------------------------------------------------------------

MAX_BODIES = 20000             # body circles drawn at most (every k-th robot beyond)


def body_robots(radii: np.ndarray, max_bodies: int = MAX_BODIES) -> np.ndarray:
    """Indices of the robots whose bodies are drawn: those of radius > 0, every k-th
    beyond max_bodies (so that a 10^6-robot figure stays drawable)."""
    idx = np.flatnonzero(np.asarray(radii) > 0)
    if max_bodies and len(idx) > max_bodies:
        idx = idx[::int(math.ceil(len(idx) / max_bodies))]
    return idx


def contact_pairs(q: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """The pairs (K, 2), i < j, whose bodies overlap at positions q (N, 2) (a 3-D run's
    (N, 3): |.| in R^3): |q_i - q_j| < r_i + r_j (the contact test of docs/model.md). A k-d tree finds the
    candidates within 2 r_max, so 10^4 and more robots cost little."""
    radii = np.asarray(radii, dtype=float)
    if len(q) < 2 or not np.any(radii > 0):
        return np.zeros((0, 2), dtype=int)
    from scipy.spatial import cKDTree
    ok = np.all(np.isfinite(q), axis=1)
    idx = np.flatnonzero(ok)
    pairs = cKDTree(q[idx]).query_pairs(2.0 * float(radii.max()), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=int)
    i, j = idx[pairs[:, 0]], idx[pairs[:, 1]]
    d = model.distances(q[i] - q[j])
    keep = d < radii[i] + radii[j]
    out = np.stack([np.minimum(i, j), np.maximum(i, j)], axis=1)[keep]
    return out[np.lexsort((out[:, 1], out[:, 0]))] if len(out) else out


def body_patches(ax, q: np.ndarray, radii: np.ndarray, robots: np.ndarray, colors):
    """The bodies of the robots `robots` at positions q (N, 2) as one collection of
    circles to scale (widths in data units: an EllipseCollection, whose centres an
    animation moves with set_offsets), or None when there are none."""
    if len(robots) == 0:
        return None
    from matplotlib.collections import EllipseCollection
    d = 2.0 * np.asarray(radii, dtype=float)[robots]
    ec = EllipseCollection(d, d, np.zeros(len(robots)), units="xy", offsets=q[robots],
                           offset_transform=ax.transData,
                           facecolors=[colors[i] for i in robots], edgecolors="black",
                           linewidths=0.6 if len(robots) <= 1000 else 0.1, alpha=0.45,
                           zorder=5)
    ec.set_gid("bodies")
    return ec


def draw_bodies(ax, q: np.ndarray, params: Params, colors, max_bodies: int = MAX_BODIES):
    """Bodies at q (N, 2) to scale; nothing (None) when every radius is 0. Returns the
    collection and the robots drawn."""
    robots = body_robots(params.body_radii, max_bodies) if params.has_bodies else np.zeros(0, int)
    pc = body_patches(ax, q, params.body_radii, robots, colors)
    if pc is not None:
        ax.add_collection(pc)
    return pc, robots


def contact_points(q: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Where to mark each contact (K, 2) (3-D: (K, 3)): the midpoint of the pair's centres."""
    if len(pairs) == 0:
        return np.zeros((0, np.shape(q)[-1]))
    return 0.5 * (q[pairs[:, 0]] + q[pairs[:, 1]])


def draw_contacts(ax, points: np.ndarray, gid: str = "contacts"):
    """Robot-robot contacts as red crosses (smaller when there are many)."""
    n = max(len(points), 1)
    return ax.scatter(points[:, 0], points[:, 1], s=60.0 if n <= 50 else max(1.0, 3000.0 / n),
                      marker="x", c="#D00000", linewidths=1.6 if n <= 50 else 0.5, zorder=8,
                      gid=gid)


def body_extras(params: Params, n_contacts: int | None):
    """Legend entries for the bodies and the contacts (none without bodies)."""
    if not params.has_bodies:
        return []
    from matplotlib.lines import Line2D
    r = params.body_radii[params.body_radii > 0]
    size = f"r = {r[0]:g}" if np.all(r == r[0]) else f"r = {r.min():g} .. {r.max():g}"
    extra = [Line2D([], [], ls="none", marker="o", ms=10, mfc="0.7", mec="black", alpha=0.6,
                    label=f"body, to scale ({size})")]
    if n_contacts is not None:
        extra.append(Line2D([], [], ls="none", marker="x", ms=8, mec="#D00000", mew=1.6,
                            label=f"robot-robot contact ({n_contacts})"))
    return extra
