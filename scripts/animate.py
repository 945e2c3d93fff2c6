#!/usr/bin/env python3
"""Animation of a run: the formation moving over the potential's contours, with a time
label. GIF through Pillow; MP4 where ffmpeg is installed.

--speed is simulated time per second of animation, --fps the frame rate: frame k shows
the output row at (or just before) t_0 + k * speed / fps, and the last frame the last row.

    animate.py OUTDIR -o run.gif [--fps 20] [--speed 1]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import apfsim_io as aio  # noqa: E402
import plot_trajectories as pt  # noqa: E402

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


def animate(run: aio.Run, fps: float = 20.0, speed: float = 1.0, max_frames: int = 600,
            trail_points: int = 400, grid: int = 160, polygon: str = "auto",
            figsize=(8.5, 6.0), title: str | None = None):
    """Build the figure. Returns (fig, info): info['rows'] are the frames' output rows,
    info['update'](k) sets frame k and returns the artists that move."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    p = run.params
    rows = frame_rows(run.t, fps, speed, max_frames)
    mode = pt.polygon_mode(polygon, p.n_edges, 1)
    extent = aio.plot_extent(p, run.q)
    colors = aio.robot_colors(p.n_robots)

    fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    pt.draw_potential(ax, p, extent, grid, 20)
    pt.draw_obstacles(ax, p)
    ax.scatter([p.target[0]], [p.target[1]], s=200, marker="*", c="#F0E442",
               edgecolors="black", linewidths=1.0, zorder=7)
    ax.scatter(run.q[0, :, 0], run.q[0, :, 1], s=20 if p.n_robots <= 50 else 3,
               facecolors="white", edgecolors="black", linewidths=0.6, zorder=5)
    style = pt.path_style(p.n_robots)
    trails = LineCollection([], colors=colors, linewidths=style["linewidth"],
                            alpha=style["alpha"], zorder=4)
    trails.set_gid("trails")
    ax.add_collection(trails)
    formation = LineCollection([], colors="black", linewidths=1.0, zorder=5)
    formation.set_gid("formation")
    ax.add_collection(formation)
    size = 40 if p.n_robots <= 50 else max(3.0, 40 * 50 / p.n_robots)
    dots = ax.scatter(run.q[0, :, 0], run.q[0, :, 1], s=size, c=colors, edgecolors="black",
                      linewidths=0.6, zorder=6)
    dots.set_gid("robots")
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, ha="left", va="top",
                    fontsize=12, family="monospace", zorder=8,
                    bbox=dict(boxstyle="round", facecolor="white", alpha=0.85))
    label.set_gid("time")
    fig.legend(handles=pt.legend_handles(p.names, colors, pt.scene_extras(
        p, "formation" if mode != "none" else None)),
        loc="outside right upper", fontsize=8, framealpha=0.9)
    pt.frame_scene(ax, extent, title or pt.run_title(run, "animation"))
    width = max(len(f"{run.t[-1]:.3f}"), 5)

    def update(k):
        r = int(rows[k])
        q = run.q[r]
        idx = pt.subsample_rows(r + 1, trail_points)
        trails.set_segments([run.q[idx, i, :] for i in range(p.n_robots)])
        formation.set_segments(pt.formation_segments(q, p.edges, mode))
        dots.set_offsets(q)
        label.set_text(f"t = {run.t[r]:{width}.3f}")
        return trails, formation, dots, label

    for artist in (trails, formation, dots, label):
        artist.set_animated(True)
    update(0)
    # Lay the figure out once, then freeze it: constrained layout on every frame would
    # cost more than drawing the frame.
    fig.canvas.draw()
    fig.set_layout_engine("none")
    return fig, dict(rows=rows, update=update, polygon=mode, extent=extent,
                     artists=(trails, formation, dots, label))


def render_frames(fig, info):
    """Yield each frame as an RGB array (H, W, 3), drawing only what moves (blitting)."""
    canvas = fig.canvas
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


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        description="Animate an apfsim run: the formation moving over the potential's "
                    "contours, with a time label. Writes a GIF (Pillow) or, where ffmpeg "
                    "is installed, an MP4.")
    ap.add_argument("outdir", help="apfsim output directory (Robot*.dat and run.cfg)")
    ap.add_argument("-o", "--output", metavar="FILE",
                    help="animation to write: .gif, or .mp4 when ffmpeg is installed "
                         "(default: OUTDIR/run.gif)")
    ap.add_argument("--fps", type=float, default=20.0, help="frames per second (default: 20)")
    ap.add_argument("--speed", type=float, default=1.0,
                    help="simulated time per second of animation (default: 1)")
    ap.add_argument("--max-frames", type=int, default=600, metavar="N",
                    help="at most N frames, thinned evenly beyond (default: 600)")
    ap.add_argument("--trail-points", type=int, default=400, metavar="N",
                    help="points per robot in the path drawn so far (default: 400)")
    ap.add_argument("--polygon", choices=("auto", "edges", "hull", "none"), default="auto",
                    help="formation drawn as its edges, its outline, or not (default: auto)")
    ap.add_argument("--grid", type=int, default=160, metavar="N",
                    help="potential grid points per axis (default: 160)")
    ap.add_argument("--dpi", type=int, default=80, help="resolution (default: 80)")
    ap.add_argument("--title", default=None, help="title (default: names the case)")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    out = aio.check_output(args.output or Path(args.outdir) / "run.gif", VIDEO_FORMATS)
    if not args.fps > 0 or not args.speed > 0:
        raise aio.ApfsimError("--fps and --speed must be > 0")
    if args.max_frames < 1 or args.grid < 2:
        raise aio.ApfsimError("--max-frames must be >= 1 and --grid >= 2")
    aio.setup_matplotlib()
    mp4 = out.suffix.lower() == ".mp4"
    if mp4:
        from matplotlib import animation
        if not animation.writers.is_available("ffmpeg"):
            raise aio.ApfsimError(f"{out}: writing .mp4 needs ffmpeg, which is not "
                                  f"installed; write a .gif instead")
    run = aio.read_run(args.outdir)
    import matplotlib
    with matplotlib.rc_context({"figure.dpi": args.dpi}):
        fig, info = animate(run, fps=args.fps, speed=args.speed,
                            max_frames=args.max_frames, trail_points=args.trail_points,
                            grid=args.grid, polygon=args.polygon, title=args.title)
        n = save_mp4(fig, info, out, args.fps, args.dpi) if mp4 else \
            save_gif(fig, info, out, args.fps)
    print(f"wrote {out} ({n} frames)")


if __name__ == "__main__":
    sys.exit(aio.run_cli(main))
