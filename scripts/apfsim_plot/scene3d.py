"""The 3-D scene of a 3-D run (simulation.dimension = 3, docs/model.md "3-D"), shared by
the trajectories, animate, compare and potential commands: matplotlib 3-D axes
(projection="3d") with equal aspect over a cube, the obstacle balls as translucent
spheres, the workspace ball as a wireframe sphere, the target as a star, the paths and
the formation as 3-D line collections.

Artists carry gids, so that tests can find them: "obstacle:K" and "workspace" (the
spheres), "paths" (or "paths_a", "paths_b"), "formation", "start", "end", "target";
robots' bodies "body:I" (robot I's sphere) or "bodies" (points, beyond MAX_BODY_SPHERES),
"contacts" (entries into contact), "summary_contact" and "summary_pair" (summary.json's
deepest overlap).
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


# ---------------------------------------------------------------------------------------
# Bodies and robot-robot contact in 3-D (docs/model.md, "Bodies and contact"): the
# plane's discs become balls
# ---------------------------------------------------------------------------------------

MAX_BODY_SPHERES = 64          # bodies drawn as sphere surfaces up to this many robots
BODY_MERIDIANS = 12            # a body's low-resolution sphere: points along a parallel
BODY_PARALLELS = 7             # and along a meridian (both ends the poles)


def body_sphere_mesh(center, radius: float):
    """A body's sphere mesh (sphere_mesh at low resolution)."""
    return sphere_mesh(center, radius, BODY_MERIDIANS, BODY_PARALLELS)


class Bodies3D:
    """The bodies of the robots `robots` (radius > 0) at positions q (N, 3): sphere
    surfaces to scale (one Poly3DCollection each, gid "body:<i>", i the robot's index) for
    up to MAX_BODY_SPHERES robots; beyond, one scatter of points (gid "bodies"), whose
    marker area follows the radius against the box drawn (approximately to scale: a
    projected marker cannot be exact). move(q) redraws them at new positions (animate)."""

    def __init__(self, ax, q: np.ndarray, radii: np.ndarray, robots: np.ndarray, colors,
                 box, max_spheres: int | None = None):
        self.ax, self.radii, self.robots = ax, np.asarray(radii, dtype=float), robots
        self.colors = colors
        self.spheres = len(robots) <= (MAX_BODY_SPHERES if max_spheres is None else max_spheres)
        self.artists = []
        self.points = None
        if not self.spheres:
            width_pt = 72.0 * ax.figure.get_figwidth() * 0.6          # about the cube's width
            span = max(box[1] - box[0], box[3] - box[2], box[5] - box[4], 1e-300)
            area = (2.0 * self.radii[robots] / span * width_pt) ** 2
            self.points = scatter(ax, q[robots], "bodies", s=np.maximum(area, 1.0),
                                  c=[colors[i] for i in robots], alpha=0.35, linewidths=0.0)
        self.move(q)

    def move(self, q: np.ndarray):
        if not self.spheres:
            p = q[self.robots]
            self.points._offsets3d = (p[:, 0], p[:, 1], p[:, 2])
            return
        for a in self.artists:
            a.remove()
        self.artists = []
        for i in self.robots:
            s = self.ax.plot_surface(*body_sphere_mesh(q[i], self.radii[i]), color=self.colors[i],
                                     alpha=0.5, linewidth=0.15, edgecolor="0.15", shade=True)
            s.set_gid(f"body:{i}")
            self.artists.append(s)


def draw_bodies(ax, q: np.ndarray, params: Params, colors, box):
    """The bodies at q (N, 3) (Bodies3D), or None when every radius is 0."""
    from .scene import body_robots
    if not params.has_bodies:
        return None
    return Bodies3D(ax, q, params.body_radii, body_robots(params.body_radii), colors, box)


def draw_contacts(ax, points: np.ndarray, gid: str = "contacts"):
    """Robot-robot contacts (K, 3) as red crosses (the plane's scene.draw_contacts)."""
    n = max(len(points), 1)
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    return scatter(ax, points, gid, s=60.0 if n <= 50 else max(1.0, 3000.0 / n), marker="x",
                   c="#D00000", linewidths=1.6 if n <= 50 else 0.5)


def summary_contact_mark(run, contact):
    """summary.json's robot_contact's deepest approach (min_separation: the pair and t)
    as (pair (2,), t, point (3,): the midpoint of the pair's centres at the output row
    nearest to t), or None (contact off, no pair closer than the skin, no summary)."""
    m = (contact or {}).get("min_separation")
    if not m or m.get("robot_indices") is None or m.get("t") is None:
        return None
    i, j = (int(k) for k in m["robot_indices"])
    if not (0 <= i < run.n_robots and 0 <= j < run.n_robots):
        return None
    row = int(np.argmin(np.abs(np.asarray(run.t) - float(m["t"]))))
    q = run.position(row)
    return dict(pair=(i, j), names=tuple(m.get("robots") or (str(i), str(j))),
                t=float(m["t"]), min=float(m["min"]), row=row, point=0.5 * (q[i] + q[j]),
                centres=np.stack([q[i], q[j]]))


def draw_summary_contact(ax, mark):
    """The deepest approach of summary.json: a black-edged red diamond at the pair's
    midpoint and a red segment between the two centres (gids "summary_contact",
    "summary_pair")."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection
    seg = Line3DCollection([mark["centres"]], colors="#D00000", linewidths=1.4)
    seg.set_gid("summary_pair")
    ax.add_collection3d(seg)
    return scatter(ax, mark["point"].reshape(1, 3), "summary_contact", s=90.0, marker="D",
                   facecolors="#D00000", edgecolors="black", linewidths=1.0)


def body_extras(params: Params, bodies, n_contacts: int | None, mark=None):
    """Legend entries for the 3-D bodies and contacts (none without bodies)."""
    if not params.has_bodies:
        return []
    from matplotlib.lines import Line2D
    r = params.body_radii[params.body_radii > 0]
    size = f"r = {r[0]:g}" if np.all(r == r[0]) else f"r = {r.min():g} .. {r.max():g}"
    kind = "sphere to scale" if bodies is None or bodies.spheres else "point, about to scale"
    extra = [Line2D([], [], ls="none", marker="o", ms=10, mfc="0.7", mec="black", alpha=0.6,
                    label=f"body, {kind} ({size})")]
    if n_contacts is not None:
        extra.append(Line2D([], [], ls="none", marker="x", ms=8, mec="#D00000", mew=1.6,
                            label=f"robot-robot contact ({n_contacts})"))
    if mark is not None:
        a, b = mark["names"]
        extra.append(Line2D([], [], ls="none", marker="D", ms=7, mfc="#D00000", mec="black",
                            label=f"deepest: {a}-{b}, {mark['min']:.3g} at t = {mark['t']:.3g}"))
    return extra
