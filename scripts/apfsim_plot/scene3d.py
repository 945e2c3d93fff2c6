"""The 3-D scene of a 3-D run (simulation.dimension = 3, docs/model.md "3-D"), shared by
the trajectories, animate, compare and potential commands: matplotlib 3-D axes
(projection="3d") with equal aspect over a cube, the obstacle balls as translucent
spheres, the workspace ball as a wireframe sphere, the target as a star, the paths and
the formation as 3-D line collections.

Artists carry gids, so that tests can find them: "obstacle:K" and "workspace" (the
spheres), "paths" (or "paths_a", "paths_b"), "formation", "start", "end", "target".
"""

from __future__ import annotations

import numpy as np

from .params import Params

SPHERE_MERIDIANS = 24          # sphere meshes: points along a parallel
SPHERE_PARALLELS = 13          # and along a meridian
VIEW = dict(elev=22.0, azim=-60.0)


def sphere_mesh(center, radius: float, m: int = SPHERE_MERIDIANS, n: int = SPHERE_PARALLELS):
    """X, Y, Z (n, m) of a sphere's mesh (parallels by meridians)."""
    a = np.linspace(0.0, 2.0 * np.pi, m)
    b = np.linspace(0.0, np.pi, n)
    c = np.asarray(center, dtype=float)
    return (c[0] + radius * np.outer(np.sin(b), np.cos(a)),
            c[1] + radius * np.outer(np.sin(b), np.sin(a)),
            c[2] + radius * np.outer(np.cos(b), np.ones_like(a)))


def draw_balls(ax, params: Params):
    """The obstacle balls as translucent grey spheres, the workspace ball as a light
    wireframe sphere. Returns the artists (obstacles first)."""
    out = []
    for k, ob in enumerate(params.obstacles):
        s = ax.plot_surface(*sphere_mesh(ob.center, ob.radius), color="0.35", alpha=0.45,
                            linewidth=0.2, edgecolor="0.2", shade=True)
        s.set_gid(f"obstacle:{k}")
        out.append(s)
    if params.workspace is not None:
        w = ax.plot_wireframe(*sphere_mesh(params.workspace.center, params.workspace.radius),
                              color="0.45", linewidth=0.4, alpha=0.35)
        w.set_gid("workspace")
        out.append(w)
    return out


def draw_paths(ax, paths: np.ndarray, colors, linewidth=1.4, linestyle="solid", alpha=1.0,
               gid="paths"):
    """Robots' paths (T, M, 3) as one Line3DCollection."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection
    lc = Line3DCollection([paths[:, i, :] for i in range(paths.shape[1])], colors=colors,
                          linewidths=linewidth, linestyles=linestyle, alpha=alpha)
    lc.set_gid(gid)
    ax.add_collection3d(lc)
    return lc


def scatter(ax, q: np.ndarray, gid: str, **kw):
    s = ax.scatter(q[:, 0], q[:, 1], q[:, 2], depthshade=False, **kw)
    s.set_gid(gid)
    return s


def draw_target(ax, params: Params, size: float = 220.0):
    return scatter(ax, params.target.reshape(1, 3), "target", s=size, marker="*", c="#F0E442",
                   edgecolors="black", linewidths=1.0)


def draw_markers(ax, params: Params, start: np.ndarray, end: np.ndarray, colors):
    """Start (white), end (the robots' colours) and the target."""
    from .scene import marker_size
    size = marker_size(len(start))
    scatter(ax, start, "start", s=size, facecolors="white", edgecolors="black",
            linewidths=0.9 if len(start) <= 1000 else 0.1)
    scatter(ax, end, "end", s=size, c=colors, edgecolors="black",
            linewidths=0.5 if len(end) <= 1000 else 0.0)
    draw_target(ax, params)


def convex_hull_edges(q: np.ndarray) -> np.ndarray:
    """The edges (K, 2) of the convex hull of points q (N, 3) (Qhull's triangles' sides);
    none when the points span no volume."""
    from scipy.spatial import ConvexHull, QhullError
    pts = q[np.all(np.isfinite(q), axis=1)]
    if len(pts) < 4:
        return np.zeros((0, 2), dtype=int), pts
    try:
        tri = ConvexHull(pts).simplices
    except (QhullError, ValueError):
        return np.zeros((0, 2), dtype=int), pts
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]])
    return np.unique(np.sort(e, axis=1), axis=0), pts


def formation_segments(q: np.ndarray, edges: np.ndarray, mode: str) -> np.ndarray:
    """Segments (K, 2, 3) drawing the formation at q (N, 3): "edges" one per edge, "hull"
    the convex hull's edges, "none" none."""
    if mode == "none" or len(q) < 2:
        return np.zeros((0, 2, 3))
    if mode == "edges":
        return np.stack([q[edges[:, 0]], q[edges[:, 1]]], axis=1)
    e, pts = convex_hull_edges(q)
    return np.stack([pts[e[:, 0]], pts[e[:, 1]]], axis=1) if len(e) else np.zeros((0, 2, 3))


def run_points(run, max_points: int = 400) -> np.ndarray:
    """Positions (K, 3) that bound a 3-D run's trajectories (scene.run_points in R^3)."""
    from .scene import MAX_PATHS, path_robots, subsample_rows
    rows = subsample_rows(run.n_rows, max_points)
    robots = path_robots(run.n_robots, MAX_PATHS)
    ends = run.positions([0, run.n_rows - 1])
    return np.concatenate([run.positions(rows, robots).reshape(-1, 3), ends.reshape(-1, 3)])


def frame_box(ax, box, title: str | None = None):
    """Limits of the cube box (xmin, xmax, ymin, ymax, zmin, zmax), equal aspect, labels."""
    ax.set_xlim(box[0], box[1])
    ax.set_ylim(box[2], box[3])
    ax.set_zlim(box[4], box[5])
    ax.set_box_aspect((box[1] - box[0], box[3] - box[2], box[5] - box[4]))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.view_init(**VIEW)
    if title is not None:
        ax.set_title(title)


def extras(params: Params, formation_label: str | None):
    """Legend entries for the 3-D scene (after the robots')."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    extra = [Line2D([], [], ls="none", marker="o", mfc="white", mec="black", label="start"),
             Line2D([], [], ls="none", marker="*", ms=13, mfc="#F0E442", mec="black",
                    label="target")]
    if formation_label:
        extra.append(Line2D([], [], color="black", lw=0.8, label=formation_label))
    if params.obstacles:
        extra.append(Patch(facecolor="0.35", alpha=0.45, edgecolor="0.2", label="obstacle (ball)"))
    if params.workspace is not None:
        extra.append(Line2D([], [], color="0.45", lw=0.8, label="workspace boundary (sphere)"))
    return extra


def is_3d(ax) -> bool:
    return getattr(ax, "name", "") == "3d"
