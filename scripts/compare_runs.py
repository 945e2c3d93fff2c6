#!/usr/bin/env python3
"""Compare two runs: both runs' paths overlaid, and the position difference
|q_A(t) - q_B(t)| of each robot versus time (e.g. step vs stage coupling, rk4 vs arkode).

Robots are matched by name. The difference is taken on common times: the output times of
the run with fewer rows inside the overlap of both time ranges, the other run linearly
interpolated onto them (no interpolation at all when both runs have those exact times).

    compare_runs.py RUN_A RUN_B [-o FILE.png|.pdf|.svg]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import apfsim_io as aio  # noqa: E402
import plot_trajectories as pt  # noqa: E402
from plot_formation import LINESTYLES, MAX_LINES, wants_log  # noqa: E402


def _interp_positions(t_new, t, q):
    """q (T, M, 2) at times t, linearly interpolated to t_new."""
    out = np.empty((len(t_new),) + q.shape[1:])
    for i in range(q.shape[1]):
        for c in range(2):
            out[:, i, c] = np.interp(t_new, t, q[:, i, c])
    return out


def common_positions(a: aio.Run, b: aio.Run):
    """(t, names, qa, qb, interpolated): positions of the robots both runs have, on
    common times (see the module docstring). `interpolated` names the run that was
    interpolated, or None."""
    names = [n for n in a.names if n in set(b.names)]
    if not names:
        raise aio.ApfsimError(f"{a.path} and {b.path} have no robot name in common")
    ia = [a.names.index(n) for n in names]
    ib = [b.names.index(n) for n in names]
    lo, hi = max(a.t[0], b.t[0]), min(a.t[-1], b.t[-1])
    if hi < lo:
        raise aio.ApfsimError(f"the runs' time ranges do not overlap "
                              f"([{a.t[0]:g}, {a.t[-1]:g}] and [{b.t[0]:g}, {b.t[-1]:g}])")
    ma = (a.t >= lo) & (a.t <= hi)
    mb = (b.t >= lo) & (b.t <= hi)
    ta, tb = a.t[ma], b.t[mb]
    qa, qb = a.q[ma][:, ia], b.q[mb][:, ib]
    if len(ta) == len(tb) and np.array_equal(ta, tb):
        return ta, names, qa, qb, None
    if len(ta) <= len(tb):
        return ta, names, qa, _interp_positions(ta, tb, qb), "B"
    return tb, names, _interp_positions(tb, ta, qa), qb, "A"


def position_difference(a: aio.Run, b: aio.Run) -> dict:
    """What the difference panel plots: t (T,), names, diff (T, M) = |q_A - q_B|,
    interpolated ('A', 'B' or None)."""
    t, names, qa, qb, which = common_positions(a, b)
    d = qa - qb
    return dict(t=t, names=names, diff=np.hypot(d[..., 0], d[..., 1]), interpolated=which,
                qa=qa, qb=qb)


def _scene_key(p: aio.Params):
    discs = ([p.workspace] if p.workspace is not None else []) + p.obstacles
    return tuple((float(d.center[0]), float(d.center[1]), d.radius) for d in discs)


def _label(run: aio.Run) -> str:
    p = run.params
    return f"{run.path.name or run.path}: {p.coupling} coupling, {p.integrator}"


def plot(a: aio.Run, b: aio.Run, max_points: int | None = 2000, grid: int = 200,
         figsize=(15.0, 6.5), title: str | None = None):
    """Make the figure; returns (fig, info) with the drawn paths and the difference."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    pa = a.params
    rows_a, paths_a = pt.trajectory_arrays(a, max_points)
    rows_b, paths_b = pt.trajectory_arrays(b, max_points)
    diff = position_difference(a, b)
    extent = aio.plot_extent(pa, np.concatenate([a.q[rows_a].reshape(-1, 2),
                                                 b.q[rows_b].reshape(-1, 2)]))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=figsize, layout="constrained",
                                  width_ratios=[1.0, 1.15])

    pt.draw_potential(ax, pa, extent, grid, 20, colorbar=None)
    pt.draw_obstacles(ax, pa)
    if _scene_key(b.params) != _scene_key(pa):
        pt.draw_obstacles(ax, b.params)
    ca = aio.robot_colors(pa.n_robots)
    index_b = {n: i for i, n in enumerate(a.names)}
    cb = [ca[index_b[n]] if n in index_b else "0.3" for n in b.names]
    style = pt.path_style(max(pa.n_robots, b.params.n_robots))
    pt.draw_paths(ax, paths_a, ca, gid="paths_a", **style)
    pt.draw_paths(ax, paths_b, cb, linestyle=(0, (4, 2)), gid="paths_b",
                  linewidth=style["linewidth"] * 1.4, alpha=style["alpha"] * 0.8)
    pt.draw_markers(ax, pa, a.q[0], a.q[-1], ca)
    ax.scatter(b.q[-1, :, 0], b.q[-1, :, 1], s=30 if b.params.n_robots <= 50 else 4,
               marker="s", c=cb, edgecolors="black", linewidths=0.5, zorder=6, gid="end_b")
    pt.frame_scene(ax, extent, "paths")
    handles = pt.legend_handles(pa.names, ca, [
        Line2D([], [], color="black", lw=1.5, label=f"A  {_label(a)}"),
        Line2D([], [], color="black", lw=1.5, ls=(0, (4, 2)), label=f"B  {_label(b)}"),
        Line2D([], [], ls="none", marker="o", mfc="0.6", mec="black", label="end A"),
        Line2D([], [], ls="none", marker="s", mfc="0.6", mec="black", label="end B"),
    ])
    ax.legend(handles=handles, fontsize=8, loc="upper left", framealpha=0.9)

    t, dd, names = diff["t"], diff["diff"], diff["names"]
    logscale = wants_log(dd, "auto", 1.5)
    if len(names) <= MAX_LINES:
        for k, n in enumerate(names):
            ax2.plot(t, dd[:, k], color=ca[index_b[n]], lw=1.4,
                     ls=LINESTYLES[k % len(LINESTYLES)], label=f"robot {n}",
                     gid=f"difference:{k}")
    else:
        ax2.plot(t, np.nanmax(dd, axis=1), color=aio.OKABE_ITO[1], lw=1.4,
                 label=f"max over {len(names)} robots", gid="difference:max")
        ax2.plot(t, np.nanmean(dd, axis=1), color=aio.OKABE_ITO[0], lw=1.4, label="mean",
                 gid="difference:mean")
    if logscale:
        ax2.set_yscale("log")
    ax2.set_xlabel("t")
    ax2.set_ylabel("position difference |q_A - q_B|")
    note = {None: "same output times",
            "A": "run A interpolated onto run B's times",
            "B": "run B interpolated onto run A's times"}[diff["interpolated"]]
    ax2.set_title(f"position difference ({note})")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8, loc="best")
    if title is None:
        title = f"{pa.case} vs {b.params.case}: A = {a.path}, B = {b.path}"
        if set(a.names) != set(b.names):
            title += f" ({len(names)} robots in common)"
    fig.suptitle(title)
    return fig, dict(rows_a=rows_a, paths_a=paths_a, rows_b=rows_b, paths_b=paths_b,
                     **diff)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        description="Compare two apfsim runs: their paths overlaid and the position "
                    "difference of each robot versus time.")
    ap.add_argument("run_a", metavar="RUN_A", help="first apfsim output directory")
    ap.add_argument("run_b", metavar="RUN_B", help="second apfsim output directory")
    ap.add_argument("-o", "--output", metavar="FILE",
                    help="image to write; format from the extension: .png, .pdf or .svg "
                         "(default: compare.png in the current directory)")
    ap.add_argument("--max-points", type=int, default=2000, metavar="N",
                    help="draw at most N rows of each path; 0 draws all (default: 2000)")
    ap.add_argument("--grid", type=int, default=200, metavar="N",
                    help="potential grid points per axis (default: 200)")
    ap.add_argument("--dpi", type=int, default=150, help="raster resolution (default: 150)")
    ap.add_argument("--title", default=None, help="figure title (default: names the runs)")
    return ap


def main(argv=None):
    args = build_parser().parse_args(argv)
    out = aio.check_output(args.output or "compare.png")
    a = aio.read_run(args.run_a)
    b = aio.read_run(args.run_b)
    aio.setup_matplotlib()
    fig, info = plot(a, b, max_points=args.max_points, grid=args.grid, title=args.title)
    fig.savefig(out, dpi=args.dpi)
    dd = info["diff"]
    if np.isfinite(dd).any():
        k, m = np.unravel_index(np.nanargmax(dd), dd.shape)
        print(f"max |q_A - q_B| = {dd[k, m]:.6g} (robot {info['names'][m]}, "
              f"t = {info['t'][k]:.6g})")
    print(f"wrote {out}")


if __name__ == "__main__":
    sys.exit(aio.run_cli(main))
