"""Animation of a run: the formation moving over the potential's contours, with a time
label. GIF through Pillow; MP4 where ffmpeg is installed.

--speed is simulated time per second of animation, --fps the frame rate: frame k shows
the output row at (or just before) t_0 + k * speed / fps, and the last frame the last row.
Robots with bodies (body_radius > 0) are discs to scale; red crosses mark the pairs whose
bodies overlap in the frame.
Each frame reads one output row; the trails (paths so far) of at most --max-paths robots
are read once, on the frames' rows and --trail-points rows spread over the run.

A 3-D run (simulation.dimension = 3) moves on 3-D axes (animate_space): the obstacles and
the workspace as spheres, no potential behind, bodies as spheres of their radius (points
beyond scene3d.MAX_BODY_SPHERES robots) and red crosses at the pairs in contact in the
frame; each frame draws the whole figure.

    python -m apfsim_plot animate RUN -o run.gif [--fps 20] [--speed 1]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import model, scene, scene3d
from .cli import ApfsimError, check_output, robot_colors, setup_matplotlib, add_arguments as add_common_arguments
from .reader import Run, open_run

SUMMARY = "an animation (GIF, or MP4 with ffmpeg) of the formation moving"
VIDEO_FORMATS = (".gif", ".mp4")


def frame_rows(t: np.ndarray, fps: float, speed: float, max_frames: int) -> np.ndarray:
    """Output rows shown by the frames (see the module docstring); at most max_frames,
    evenly thinned when the run would need more."""
    span = float(t[-1] - t[0])
    dt = speed / fps
    n = int(np.floor(span / dt * (1 + 1e-12))) + 1 if dt > 0 and span > 0 else 1
    times = t[0] + dt * np.arange(n)
    rows = np.searchsorted(t, times * (1 + 1e-15) + 1e-300, side="right") - 1
    rows = np.clip(rows, 0, len(t) - 1)
    if rows[-1] != len(t) - 1:
        rows = np.append(rows, len(t) - 1)
    if max_frames and len(rows) > max_frames:
        rows = rows[np.unique(np.linspace(0, len(rows) - 1, max_frames).round().astype(int))]
    return rows


def animate(run: Run, fps: float = 20.0, speed: float = 1.0, max_frames: int = 600,
            trail_points: int = 400, max_paths: int | None = scene.MAX_PATHS,
            grid: int = 160, polygon: str = "auto", figsize=(8.5, 6.0),
            title: str | None = None):
    """Build the figure. Returns (fig, info): info['rows'] are the frames' output rows,
    info['update'](k) sets frame k and returns the artists that move."""
    if run.dimension == 3:
        return animate_space(run, fps, speed, max_frames, trail_points, max_paths, polygon,
                             figsize, title)
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    p = run.params
    rows = frame_rows(run.t, fps, speed, max_frames)
    mode = scene.polygon_mode(polygon, p.n_edges, 1)
    extent = model.plot_extent(p, scene.run_points(run))
    colors = robot_colors(p.n_robots)
    trail_robots = scene.path_robots(p.n_robots, max_paths)
    trail_rows = np.union1d(scene.subsample_rows(run.n_rows, trail_points), rows)
    trail_q = run.positions(trail_rows, trail_robots)
    q0 = run.position(0)

    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    scene.draw_potential(ax, p, extent, grid, 20)
    scene.draw_obstacles(ax, p)
    ax.scatter([p.target[0]], [p.target[1]], s=200, marker="*", c="#F0E442",
               edgecolors="black", linewidths=1.0, zorder=7)
    ax.scatter(q0[:, 0], q0[:, 1], s=scene.marker_size(p.n_robots, 20.0),
               facecolors="white", edgecolors="black",
               linewidths=0.6 if p.n_robots <= 1000 else 0.0, zorder=5)
    style = scene.path_style(len(trail_robots))
    trails = LineCollection([], colors=[colors[i] for i in trail_robots],
                            linewidths=style["linewidth"], alpha=style["alpha"], zorder=4)
    trails.set_gid("trails")
    ax.add_collection(trails)
    formation = LineCollection([], colors="black", linewidths=1.0, zorder=5)
    formation.set_gid("formation")
    ax.add_collection(formation)
    dots = ax.scatter(q0[:, 0], q0[:, 1], s=scene.marker_size(p.n_robots, 40.0), c=colors,
                      edgecolors="black", linewidths=0.6 if p.n_robots <= 1000 else 0.0,
                      zorder=6)
    dots.set_gid("robots")
    # bodies to scale, moved with the robots, and the pairs in contact in the frame
    bodies = body_robots = None
    if p.has_bodies:
        bodies, body_robots = scene.draw_bodies(ax, q0, p, colors)
    touching = scene.draw_contacts(ax, np.zeros((0, 2))) if p.has_bodies else None
    # unicycles: an arrow along each robot's heading, moved and turned with it
    arrows = scene.draw_headings(ax, q0, run.headings([0])[0], extent, colors) if run.unicycle else None
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, ha="left", va="top",
                    fontsize=12, family="monospace", zorder=8,
                    bbox=dict(boxstyle="round", facecolor="white", alpha=0.85))
    label.set_gid("time")
    fig.legend(handles=scene.legend_handles(p.names, colors, scene.scene_extras(
        p, "formation" if mode != "none" else None) + scene.body_extras(p, None)),
        loc="outside right upper", fontsize=8, framealpha=0.9)
    scene.frame_scene(ax, extent, title or scene.run_title(run, "animation"))
    width = max(len(f"{run.t[-1]:.3f}"), 5)

    def update(k):
        r = int(rows[k])
        q = run.position(r)
        upto = int(np.searchsorted(trail_rows, r, side="right"))
        pick = scene.subsample_rows(upto, trail_points)
        trails.set_segments([trail_q[pick, m, :] for m in range(len(trail_robots))])
        formation.set_segments(scene.formation_segments(q, p.edges, mode))
        dots.set_offsets(q)
        label.set_text(f"t = {run.t[r]:{width}.3f}")
        if arrows is not None:
            heading = run.headings([r])[0]
            length = 0.04 * float(extent[1] - extent[0])
            arrows.set_offsets(q)
            arrows.set_UVC(np.cos(heading) * length, np.sin(heading) * length)
        if bodies is None:
            return (trails, formation, dots, label) + ((arrows,) if arrows is not None else ())
        bodies.set_offsets(q[body_robots])
        touching.set_offsets(scene.contact_points(q, scene.contact_pairs(q, p.body_radii)))
        return (trails, formation, bodies, dots, touching, label) + ((arrows,) if arrows is not None else ())

    moving = (trails, formation, dots, label) if bodies is None else \
        (trails, formation, bodies, dots, touching, label)
    if arrows is not None:
        moving = moving + (arrows,)
    for artist in moving:
        artist.set_animated(True)
    update(0)
    # Lay the figure out once, then freeze it: constrained layout on every frame would
    # cost more than drawing the frame.
    fig.canvas.draw()
    fig.set_layout_engine("none")
    return fig, dict(rows=rows, update=update, polygon=mode, extent=extent,
                     trail_robots=trail_robots, artists=moving)


def animate_space(run: Run, fps: float = 20.0, speed: float = 1.0, max_frames: int = 600,
                  trail_points: int = 400, max_paths: int | None = scene.MAX_PATHS,
                  polygon: str = "auto", figsize=(8.5, 6.5), title: str | None = None):
    """A 3-D run's animation on 3-D axes (scene3d): the balls and the target fixed, the
    robots, their trails and the formation moving; info as animate()'s, with 'box' and
    'redraw' True (3-D artists are projected when the whole figure draws: no blitting)."""
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    p = run.params
    rows = frame_rows(run.t, fps, speed, max_frames)
    mode = scene.polygon_mode(polygon, p.n_edges, 1)
    box = model.plot_box(p, scene3d.run_points(run))
    colors = robot_colors(p.n_robots)
    trail_robots = scene.path_robots(p.n_robots, max_paths)
    trail_rows = np.union1d(scene.subsample_rows(run.n_rows, trail_points), rows)
    trail_q = run.positions(trail_rows, trail_robots)
    q0 = run.position(0)

    fig = plt.figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot(projection="3d")
    scene3d.draw_balls(ax, p)
    scene3d.draw_target(ax, p, 200.0)
    scene3d.scatter(ax, q0, "start", s=scene.marker_size(p.n_robots, 20.0), facecolors="white",
                    edgecolors="black", linewidths=0.6 if p.n_robots <= 1000 else 0.0)
    style = scene.path_style(len(trail_robots))
    trails = Line3DCollection([trail_q[:1, m, :] for m in range(len(trail_robots))],
                              colors=[colors[i] for i in trail_robots],
                              linewidths=style["linewidth"], alpha=style["alpha"])
    trails.set_gid("trails")
    ax.add_collection3d(trails)
    formation = Line3DCollection(scene3d.formation_segments(q0, p.edges, mode), colors="black",
                                 linewidths=1.0)
    formation.set_gid("formation")
    ax.add_collection3d(formation)
    dots = scene3d.scatter(ax, q0, "robots", s=scene.marker_size(p.n_robots, 40.0), c=colors,
                           edgecolors="black", linewidths=0.6 if p.n_robots <= 1000 else 0.0)
    label = ax.text2D(0.02, 0.97, "", transform=ax.transAxes, ha="left", va="top",
                      fontsize=12, family="monospace",
                      bbox=dict(boxstyle="round", facecolor="white", alpha=0.85))
    label.set_gid("time")
    # bodies as spheres moved with the robots, and the pairs in contact in the frame
    bodies = scene3d.draw_bodies(ax, q0, p, colors, box)
    touching = scene3d.draw_contacts(ax, np.zeros((0, 3))) if bodies is not None else None
    fig.legend(handles=scene.legend_handles(p.names, colors, scene3d.extras(
        p, "formation" if mode != "none" else None) + scene3d.body_extras(p, bodies, None)),
        loc="outside right upper", fontsize=8, framealpha=0.9)
    if title is None:
        title = scene.run_title(run, "animation in 3-D")
        if bodies is not None:
            title += (f"\n{len(bodies.robots)} bodies as "
                      f"{'spheres' if bodies.spheres else 'points'}, × where two touch")
    scene3d.frame_box(ax, box, title)
    width = max(len(f"{run.t[-1]:.3f}"), 5)

    def update(k):
        r = int(rows[k])
        q = run.position(r)
        upto = int(np.searchsorted(trail_rows, r, side="right"))
        pick = scene.subsample_rows(upto, trail_points)
        trails.set_segments([trail_q[pick, m, :] for m in range(len(trail_robots))])
        formation.set_segments(scene3d.formation_segments(q, p.edges, mode))
        dots._offsets3d = (q[:, 0], q[:, 1], q[:, 2])
        label.set_text(f"t = {run.t[r]:{width}.3f}")
        if bodies is None:
            return (trails, formation, dots, label)
        bodies.move(q)
        c = scene.contact_points(q, scene.contact_pairs(q, p.body_radii)).reshape(-1, 3)
        touching._offsets3d = (c[:, 0], c[:, 1], c[:, 2])
        return (trails, formation, dots, touching, label)

    update(0)
    fig.canvas.draw()
    fig.set_layout_engine("none")
    return fig, dict(rows=rows, update=update, polygon=mode, extent=box, box=box,
                     trail_robots=trail_robots, artists=(trails, formation, dots, label),
                     redraw=True, bodies=bodies, touching=touching)


def render_frames(fig, info):
    """Yield each frame as an RGB array (H, W, 3), drawing only what moves (blitting;
    a 3-D figure, info['redraw']: the whole figure each frame)."""
    canvas = fig.canvas
    if info.get("redraw"):
        for k in range(len(info["rows"])):
            info["update"](k)
            canvas.draw()
            yield np.asarray(canvas.buffer_rgba())[..., :3].copy()
        return
    ax = info["artists"][0].axes
    canvas.draw()                       # static content; animated artists are skipped
    background = canvas.copy_from_bbox(fig.bbox)
    for k in range(len(info["rows"])):
        canvas.restore_region(background)
        for artist in info["update"](k):
            ax.draw_artist(artist)
        yield np.asarray(canvas.buffer_rgba())[..., :3].copy()


def save_gif(fig, info, path, fps: float):
    """Write the frames as a looping GIF with one shared palette (Pillow)."""
    from PIL import Image
    frames = []
    palette = None
    for rgb in render_frames(fig, info):
        im = Image.fromarray(rgb)
        if palette is None:
            palette = im.quantize(colors=255, method=Image.Quantize.MEDIANCUT)
            frames.append(palette)
        else:
            frames.append(im.quantize(palette=palette, dither=Image.Dither.NONE))
    frames[0].save(path, save_all=True, append_images=frames[1:], loop=0,
                   duration=max(int(round(1000.0 / fps)), 10), optimize=False)
    return len(frames)


def save_mp4(fig, info, path, fps: float, dpi: int):
    """Write an MP4 through matplotlib's ffmpeg writer."""
    from matplotlib import animation
    for artist in info["artists"]:
        artist.set_animated(False)
    writer = animation.FFMpegWriter(fps=fps)
    with writer.saving(fig, str(path), dpi):
        for k in range(len(info["rows"])):
            info["update"](k)
            writer.grab_frame()
    return len(info["rows"])


def add_arguments(ap):
    add_common_arguments(ap, "run.gif in the run's directory", dpi=80,
                         output_help="animation to write: .gif, or .mp4 when ffmpeg is installed",
                         max_paths=scene.MAX_PATHS, polygon=True, grid=160)
    ap.add_argument("--fps", type=float, default=20.0, help="frames per second (default: 20)")
    ap.add_argument("--speed", type=float, default=1.0,
                    help="simulated time per second of animation (default: 1)")
    ap.add_argument("--max-frames", type=int, default=600, metavar="N",
                    help="at most N frames, thinned evenly beyond (default: 600)")
    ap.add_argument("--trail-points", type=int, default=400, metavar="N",
                    help="points per robot in the path drawn so far (default: 400)")


def run(args):
    out = check_output(args.output, VIDEO_FORMATS) if args.output else None
    if not args.fps > 0 or not args.speed > 0:
        raise ApfsimError("--fps and --speed must be > 0")
    if args.max_frames < 1 or args.grid < 2:
        raise ApfsimError("--max-frames must be >= 1 and --grid >= 2")
    setup_matplotlib()
    if out is not None and out.suffix.lower() == ".mp4":
        from matplotlib import animation
        if not animation.writers.is_available("ffmpeg"):
            raise ApfsimError(f"{out}: writing .mp4 needs ffmpeg, which is not "
                              f"installed; write a .gif instead")
    import matplotlib
    with open_run(args.run) as r:
        out = out or check_output(Path(r.path) / "run.gif", VIDEO_FORMATS)
        with matplotlib.rc_context({"figure.dpi": args.dpi}):
            fig, info = animate(r, fps=args.fps, speed=args.speed,
                                max_frames=args.max_frames, trail_points=args.trail_points,
                                max_paths=args.max_paths, grid=args.grid,
                                polygon=args.polygon, title=args.title)
            n = save_mp4(fig, info, out, args.fps, args.dpi) if out.suffix.lower() == ".mp4" \
                else save_gif(fig, info, out, args.fps)
    print(f"wrote {out} ({n} frames)")
