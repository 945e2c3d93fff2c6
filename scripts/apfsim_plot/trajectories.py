"""Robot paths and the formation over the potential (the 2005 paper's Figures 6 and 8).

Draws each robot's path, the formation as its edges (or its outline for large
formations) every --every time units, over filled contours of phi, with the obstacles,
the workspace boundary, the start positions and the target; robots with bodies
(body_radius > 0) as discs to scale at the end, and red crosses where two bodies came
into contact. All paths are one
LineCollection, subsampled to --max-points rows; beyond --max-paths robots, every k-th
robot's path is drawn (every robot's start and end still are), so that runs of 10^5
robots read only what is drawn.

A 3-D run (simulation.dimension = 3) is drawn on 3-D axes (plot_space): the obstacles
and the workspace as spheres, no potential behind the paths; bodies as spheres of their
radius at the end (up to scene3d.MAX_BODY_SPHERES robots, points beyond), red crosses
where two came into contact, and a red diamond at summary.json's deepest overlap.

    python -m apfsim_plot trajectories RUN [-o FILE.png|.pdf|.svg] [--every DT]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import model, scene, scene3d
from .cli import ApfsimError, check_output, robot_colors, setup_matplotlib, add_arguments as add_common_arguments
from .reader import Run, open_run
from .separation import read_summary_contact

SUMMARY = "robot paths and the formation over the potential's contours"


def trajectory_arrays(run: Run, max_points: int | None = None,
                      max_paths: int | None = scene.MAX_PATHS):
    """(rows, robots, paths): the row and robot indices drawn and the positions drawn,
    (len(rows), len(robots), 2)."""
    rows = scene.subsample_rows(run.n_rows, max_points)
    robots = scene.path_robots(run.n_robots, max_paths)
    return rows, robots, run.positions(rows, robots)


CONTACT_ROBOT_ROWS = 2_000_000    # robot-rows searched for contacts (a large swarm: fewer rows)


def contact_rows(n_rows: int, n_robots: int, max_points: int | None) -> np.ndarray:
    """The rows searched for contacts: the paths' rows, fewer for large swarms so that
    at most CONTACT_ROBOT_ROWS robot positions are read (every robot at each row)."""
    cap = max(2, CONTACT_ROBOT_ROWS // max(n_robots, 1))
    limit = cap if not max_points or max_points <= 0 else min(int(max_points), cap)
    return scene.subsample_rows(n_rows, limit)


def contact_marks(run: Run, rows: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Where pairs came into contact (K, 2) (a 3-D run: (K, 3)), at the rows given: a pair's midpoint at the
    first row of each stretch of rows it is in contact (docs/model.md counts entries the
    same way, at every step: between rows drawn a brief contact can be missed)."""
    marks, before = [np.zeros((0, run.dimension))], set()
    for a, q in run.iter_rows(rows):
        for k in range(len(q)):
            pairs = scene.contact_pairs(q[k], radii)
            now = set(map(tuple, pairs.tolist()))
            new = np.array(sorted(now - before), dtype=int).reshape(-1, 2)
            marks.append(scene.contact_points(q[k], new))
            before = now
    return np.concatenate(marks)


def plot(run: Run, every: float | None = None, max_points: int | None = 2000,
         max_paths: int | None = scene.MAX_PATHS, polygon: str = "auto", grid: int = 250,
         levels: int = 20, figsize=(9.0, 7.5), title: str | None = None):
    """Make the figure. Returns (fig, info); info has what was drawn: 'rows', 'robots',
    'paths', 'snapshot_rows', 'polygon', 'every', 'extent'."""
    if run.dimension == 3:
        return plot_space(run, every, max_points, max_paths, polygon, figsize, title)
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    p = run.params
    span = float(run.t[-1] - run.t[0])
    if every is None:
        every = scene.nice_step(span)
    rows, robots, paths = trajectory_arrays(run, max_points, max_paths)
    snaps = scene.snapshot_rows(run.t, every)
    mode = scene.polygon_mode(polygon, p.n_edges, len(snaps))
    colors = robot_colors(p.n_robots)

    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    seg, start, end = [], None, None
    snap_q = []
    for a, q in run.iter_rows(snaps):
        for k in range(len(q)):
            r = snaps[a + k]
            seg.append(scene.formation_segments(q[k], p.edges, mode))
            if r == 0:
                start = q[k]
            if r == run.n_rows - 1:
                end = q[k]
            snap_q.append(np.array([np.nanmin(q[k], axis=0), np.nanmax(q[k], axis=0)]))
    if start is None:
        start = run.position(0)
    extent = model.plot_extent(p, np.concatenate([paths.reshape(-1, 2), start, end]
                                                 + snap_q))
    scene.draw_potential(ax, p, extent, grid, levels)
    scene.draw_obstacles(ax, p)
    seg = np.concatenate(seg) if seg else np.zeros((0, 2, 2))
    if len(seg):
        fc = LineCollection(seg, colors="black", linewidths=0.8, alpha=0.75, zorder=3)
        fc.set_gid("formation")
        ax.add_collection(fc)
    scene.draw_paths(ax, paths, [colors[i] for i in robots], **scene.path_style(len(robots)))
    scene.draw_markers(ax, p, start, end, colors)
    if run.unicycle:  # unicycles with their headings, at the start and the end
        scene.draw_headings(ax, start, run.headings([0])[0], extent, "black", gid="start_headings")
        scene.draw_headings(ax, end, run.headings([run.n_rows - 1])[0], extent, colors, gid="end_headings")
    # bodies to scale at the last row, and where pairs of bodies touched (each entry into
    # contact at the rows drawn, at the pair's midpoint); nothing for points
    contacts = np.zeros((0, 2))
    n_contacts = None
    if p.has_bodies:
        scene.draw_bodies(ax, end, p, colors)
        contacts = contact_marks(run, contact_rows(run.n_rows, p.n_robots, max_points),
                                 p.body_radii)
        n_contacts = len(contacts)
        if n_contacts:
            scene.draw_contacts(ax, contacts)

    label = None
    if mode != "none" and len(seg):
        label = ("formation outline" if mode == "hull" else "formation") + f", Δt = {every:g}"
    fig.legend(handles=scene.legend_handles(p.names, colors, scene.scene_extras(p, label)
                                          + scene.body_extras(p, n_contacts)),
               loc="outside right upper", fontsize=9, framealpha=0.9)
    if title is None:
        title = scene.run_title(run, "trajectories")
        if len(robots) < p.n_robots:
            title += (f"\npaths of {len(robots)} of the {p.n_robots} robots "
                      f"(every {robots[1] - robots[0]}-th)")
    scene.frame_scene(ax, extent, title)
    info = dict(rows=rows, robots=robots, paths=paths, snapshot_rows=snaps, polygon=mode,
                every=every, extent=extent, contacts=contacts)
    return fig, info


def plot_space(run: Run, every: float | None = None, max_points: int | None = 2000,
               max_paths: int | None = scene.MAX_PATHS, polygon: str = "auto",
               figsize=(9.0, 7.5), title: str | None = None):
    """A 3-D run's figure (scene3d): 3-D axes with the paths, the formation every `every`,
    the start and end positions, the target, the obstacle balls and the workspace sphere;
    no potential behind them (a volume: `potential --slice` draws it on a plane). info as
    plot()'s, with 'box' (the cube drawn) for 'extent'."""
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    p = run.params
    span = float(run.t[-1] - run.t[0])
    if every is None:
        every = scene.nice_step(span)
    rows, robots, paths = trajectory_arrays(run, max_points, max_paths)
    snaps = scene.snapshot_rows(run.t, every)
    mode = scene.polygon_mode(polygon, p.n_edges, len(snaps))
    colors = robot_colors(p.n_robots)
    snap_q = run.positions(snaps)
    start, end = run.positions([0, run.n_rows - 1])
    box = model.plot_box(p, np.concatenate([paths.reshape(-1, 3), start, end,
                                            snap_q.reshape(-1, 3)]))

    fig = plt.figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot(projection="3d")
    scene3d.draw_balls(ax, p)
    seg = np.concatenate([scene3d.formation_segments(q, p.edges, mode) for q in snap_q])
    if len(seg):
        fc = Line3DCollection(seg, colors="black", linewidths=0.8, alpha=0.75)
        fc.set_gid("formation")
        ax.add_collection3d(fc)
    scene3d.draw_paths(ax, paths, [colors[i] for i in robots], **scene.path_style(len(robots)))
    scene3d.draw_markers(ax, p, start, end, colors)
    # bodies as spheres at the last row, the entries into contact at the rows drawn (as
    # the plane's), and summary.json's deepest approach (its pair's midpoint)
    bodies, mark, contacts, n_contacts = None, None, np.zeros((0, 3)), None
    if p.has_bodies:
        bodies = scene3d.draw_bodies(ax, end, p, colors, box)
        contacts = contact_marks(run, contact_rows(run.n_rows, p.n_robots, max_points),
                                 p.body_radii)
        n_contacts = len(contacts)
        if n_contacts:
            scene3d.draw_contacts(ax, contacts)
        mark = scene3d.summary_contact_mark(run, read_summary_contact(run))
        if mark is not None and mark["min"] < 0:
            scene3d.draw_summary_contact(ax, mark)
        else:
            mark = None
    label = None
    if mode != "none" and len(seg):
        label = ("formation outline" if mode == "hull" else "formation") + f", Δt = {every:g}"
    fig.legend(handles=scene.legend_handles(p.names, colors, scene3d.extras(p, label)
                                          + scene3d.body_extras(p, bodies, n_contacts, mark)),
               loc="outside right upper", fontsize=9, framealpha=0.9)
    if title is None:
        title = scene.run_title(run, "trajectories in 3-D")
        if bodies is not None:
            title += (f"\n{len(bodies.robots)} bodies as "
                      f"{'spheres' if bodies.spheres else 'points'}, {n_contacts} contact"
                      f"{'s' if n_contacts != 1 else ''} at the rows drawn")
        if len(robots) < p.n_robots:
            title += (f"\npaths of {len(robots)} of the {p.n_robots} robots "
                      f"(every {robots[1] - robots[0]}-th)")
    scene3d.frame_box(ax, box, title)
    info = dict(rows=rows, robots=robots, paths=paths, snapshot_rows=snaps, polygon=mode,
                every=every, extent=box, box=box, contacts=contacts, bodies=bodies,
                summary_contact=mark)
    return fig, info


def add_arguments(ap):
    add_common_arguments(ap, "trajectories.png in the run's directory", dpi=150, max_points=2000,
                         max_paths=scene.MAX_PATHS, polygon=True, grid=250, levels=20)
    ap.add_argument("--every", type=float, default=None, metavar="DT",
                    help="draw the formation every DT time units (default: about 8 times "
                         "over the run)")


def run(args):
    if args.every is not None and not args.every > 0:
        raise ApfsimError(f"--every must be > 0, got {args.every:g}")
    if args.grid < 2:
        raise ApfsimError(f"--grid must be >= 2, got {args.grid}")
    out = check_output(args.output) if args.output else None
    with open_run(args.run) as r:
        out = out or check_output(Path(r.path) / "trajectories.png")
        setup_matplotlib()
        fig, _ = plot(r, every=args.every, max_points=args.max_points,
                      max_paths=args.max_paths, polygon=args.polygon, grid=args.grid,
                      levels=args.levels, title=args.title)
        fig.savefig(out, dpi=args.dpi)
    print(f"wrote {out}")
