"""Compare two runs: both runs' paths overlaid, and the position difference
|q_A(t) - q_B(t)| of each robot versus time (e.g. step vs stage coupling, rk4 vs arkode,
a text run vs an HDF5 run).

Robots are matched by name. The difference is taken on common times: the output times of
the run with fewer rows inside the overlap of both time ranges, the other run linearly
interpolated onto them (no interpolation at all when both runs have those exact times).
It is computed a block of rows at a time; more than MAX_LINES robots are summarized (max
and mean over robots), on at most ROW_BUDGET / robots common times.

    python -m apfsim_plot compare RUN_A RUN_B [-o FILE.png|.pdf|.svg]
"""

from __future__ import annotations

import warnings

import numpy as np

from . import model, scene, scene3d
from .cli import OKABE_ITO, ApfsimError, check_output, robot_colors, setup_matplotlib, add_arguments as add_common_arguments
from .formation import LINESTYLES, MAX_LINES, ROW_BUDGET, wants_log
from .reader import BLOCK_ELEMENTS, Run, open_run
from .trajectories import trajectory_arrays

SUMMARY = "two runs' paths overlaid and their position difference versus time"


def _interpolated(run: Run, robots, t_new: np.ndarray) -> np.ndarray:
    """Positions (len(t_new), M, 2) of run's robots, linearly interpolated in time
    (np.interp's formula), reading only the rows that bracket t_new."""
    t = run.t
    if len(t) == 1:
        return np.repeat(run.positions([0], robots), len(t_new), axis=0)
    j = np.clip(np.searchsorted(t, t_new, side="right") - 1, 0, len(t) - 2)
    need = np.union1d(j, j + 1)
    q = run.positions(need, robots)
    lo = q[np.searchsorted(need, j)]
    hi = q[np.searchsorted(need, j + 1)]
    slope = (hi - lo) / (t[j + 1] - t[j])[:, None, None]
    return slope * (t_new - t[j])[:, None, None] + lo


def position_difference(a: Run, b: Run, max_rows: int | None = None) -> dict:
    """What the difference panel plots, on common times (see the module docstring):
    t (T,), names (M robots both runs have), diff (T, M) = |q_A - q_B| for up to
    MAX_LINES robots (else None), max (T,) and argmax (T,, an index into names) and
    mean (T,) over the robots, interpolated ('A', 'B' or None)."""
    in_b = set(b.names)
    names = [n for n in a.names if n in in_b]
    if not names:
        raise ApfsimError(f"{a.source} and {b.source} have no robot name in common")
    index_a = {n: i for i, n in enumerate(a.names)}
    index_b = {n: i for i, n in enumerate(b.names)}
    ia = np.array([index_a[n] for n in names])
    ib = np.array([index_b[n] for n in names])
    lo, hi = max(a.t[0], b.t[0]), min(a.t[-1], b.t[-1])
    if hi < lo:
        raise ApfsimError(f"the runs' time ranges do not overlap "
                          f"([{a.t[0]:g}, {a.t[-1]:g}] and [{b.t[0]:g}, {b.t[-1]:g}])")
    ra = np.flatnonzero((a.t >= lo) & (a.t <= hi))
    rb = np.flatnonzero((b.t >= lo) & (b.t <= hi))
    same = len(ra) == len(rb) and np.array_equal(a.t[ra], b.t[rb])
    which = None if same else ("B" if len(ra) <= len(rb) else "A")
    base, other = (a, b) if which != "A" else (b, a)
    rbase = ra if which != "A" else rb
    M = len(names)
    cap = max_rows if max_rows and max_rows > 0 else None
    if M > MAX_LINES:
        cap = min(cap or ROW_BUDGET, max(100, ROW_BUDGET // M))
    keep = scene.subsample_rows(len(rbase), cap)
    rbase = rbase[keep]
    t = base.t[rbase]
    if same:
        rother = rb[keep]
    T = len(t)
    diff = np.empty((T, M)) if M <= MAX_LINES else None
    dmax, dmean = np.empty(T), np.empty(T)
    argmax = np.zeros(T, dtype=np.int64)
    block = max(1, BLOCK_ELEMENTS // (8 * M))
    ibase, iother = (ia, ib) if which != "A" else (ib, ia)
    for s in range(0, T, block):
        e = min(T, s + block)
        qb_ = base.positions(rbase[s:e], ibase)
        qo = other.positions(rother[s:e], iother) if same else \
            _interpolated(other, iother, t[s:e])
        qA, qB = (qb_, qo) if which != "A" else (qo, qb_)
        d = qA - qB
        dd = model.distances(d) if d.shape[-1] == 3 else np.hypot(d[..., 0], d[..., 1])
        if diff is not None:
            diff[s:e] = dd
        masked = np.where(np.isnan(dd), -np.inf, dd)
        argmax[s:e] = masked.argmax(axis=1)
        m = masked.max(axis=1)
        dmax[s:e] = np.where(m == -np.inf, np.nan, m)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)    # a row of NaN only
            dmean[s:e] = np.nanmean(dd, axis=1)
    return dict(t=t, names=names, diff=diff, max=dmax, argmax=argmax, mean=dmean,
                interpolated=which)


def _scene_key(p):
    discs = ([p.workspace] if p.workspace is not None else []) + p.obstacles
    return tuple(tuple(float(c) for c in d.center) + (d.radius,) for d in discs)


def _label(run: Run) -> str:
    p = run.params
    name = run.path.name or str(run.path)
    if run.format == "hdf5":
        name += f"/{run.source.name}"
    return f"{name}: {p.coupling} coupling, {p.integrator}"


def plot(a: Run, b: Run, max_points: int | None = 2000,
         max_paths: int | None = scene.MAX_PATHS, grid: int = 200, figsize=(15.0, 6.5),
         title: str | None = None):
    """Make the figure; returns (fig, info) with the drawn paths and the difference (two
    3-D runs: the paths on 3-D axes, _paths_space)."""
    pa = a.params
    if a.dimension != b.dimension:
        raise ApfsimError(f"{a.source} is a {a.dimension}-D run and {b.source} a "
                          f"{b.dimension}-D run (simulation.dimension): nothing to compare")
    rows_a, robots_a, paths_a = trajectory_arrays(a, max_points, max_paths)
    rows_b, robots_b, paths_b = trajectory_arrays(b, max_points, max_paths)
    diff = position_difference(a, b)
    if a.dimension == 3:
        fig, ax, ax2, ca, index_a = _paths_space(a, b, paths_a, robots_a, paths_b, robots_b,
                                                 figsize)
    else:
        fig, ax, ax2, ca, index_a = _paths_plane(a, b, paths_a, robots_a, paths_b, robots_b,
                                                 grid, figsize)
    _difference_panel(ax2, diff, ca, index_a)
    names = diff["names"]
    if title is None:
        title = f"{pa.case} vs {b.params.case}: A = {a.source}, B = {b.source}"
        if set(a.names) != set(b.names):
            title += f" ({len(names)} robots in common)"
    fig.suptitle(title)
    return fig, dict(rows_a=rows_a, robots_a=robots_a, paths_a=paths_a, rows_b=rows_b,
                     robots_b=robots_b, paths_b=paths_b, **diff)


def _legend(a: Run, b: Run, ca):
    from matplotlib.lines import Line2D
    return scene.legend_handles(a.params.names, ca, [
        Line2D([], [], color="black", lw=1.5, label=f"A  {_label(a)}"),
        Line2D([], [], color="black", lw=1.5, ls=(0, (4, 2)), label=f"B  {_label(b)}"),
        Line2D([], [], ls="none", marker="o", mfc="0.6", mec="black", label="end A"),
        Line2D([], [], ls="none", marker="s", mfc="0.6", mec="black", label="end B"),
    ])


def _paths_space(a: Run, b: Run, paths_a, robots_a, paths_b, robots_b, figsize):
    """The left panel of two 3-D runs: 3-D axes, both runs' paths, A's balls (B's too when
    they differ), A's start and end, B's end."""
    import matplotlib.pyplot as plt
    pa = a.params
    start_a, end_a = a.positions([0, a.n_rows - 1])
    end_b = b.position(b.n_rows - 1)
    box = model.plot_box(pa, np.concatenate([paths_a.reshape(-1, 3), paths_b.reshape(-1, 3),
                                             start_a, end_a, end_b]))
    fig = plt.figure(figsize=figsize, layout="constrained")
    gs = fig.add_gridspec(1, 2, width_ratios=[1.0, 1.15])
    ax = fig.add_subplot(gs[0, 0], projection="3d")
    ax2 = fig.add_subplot(gs[0, 1])
    scene3d.draw_balls(ax, pa)
    if _scene_key(b.params) != _scene_key(pa):
        scene3d.draw_balls(ax, b.params)
    ca = robot_colors(pa.n_robots)
    index_a = {n: i for i, n in enumerate(a.names)}
    cb = [ca[index_a[n]] if n in index_a else "0.3" for n in b.names]
    style = scene.path_style(max(len(robots_a), len(robots_b)))
    scene3d.draw_paths(ax, paths_a, [ca[i] for i in robots_a], gid="paths_a", **style)
    scene3d.draw_paths(ax, paths_b, [cb[i] for i in robots_b], linestyle=(0, (4, 2)),
                       gid="paths_b", linewidth=style["linewidth"] * 1.4,
                       alpha=style["alpha"] * 0.8)
    scene3d.draw_markers(ax, pa, start_a, end_a, ca)
    scene3d.scatter(ax, end_b, "end_b", s=scene.marker_size(b.n_robots, 30.0), marker="s",
                    c=cb, edgecolors="black", linewidths=0.5 if b.n_robots <= 1000 else 0.0)
    scene3d.frame_box(ax, box, "paths in 3-D")
    ax.legend(handles=_legend(a, b, ca), fontsize=8, loc="upper left", framealpha=0.9)
    return fig, ax, ax2, ca, index_a


def _paths_plane(a: Run, b: Run, paths_a, robots_a, paths_b, robots_b, grid, figsize):
    """The left panel of two plane runs: both runs' paths over A's potential."""
    import matplotlib.pyplot as plt
    pa = a.params
    start_a, end_a = a.positions([0, a.n_rows - 1])
    end_b = b.position(b.n_rows - 1)
    extent = model.plot_extent(pa, np.concatenate([paths_a.reshape(-1, 2),
                                                   paths_b.reshape(-1, 2),
                                                   start_a, end_a, end_b]))
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=figsize, layout="constrained",
                                  width_ratios=[1.0, 1.15])

    scene.draw_potential(ax, pa, extent, grid, 20, colorbar=None)
    scene.draw_obstacles(ax, pa)
    if _scene_key(b.params) != _scene_key(pa):
        scene.draw_obstacles(ax, b.params)
    ca = robot_colors(pa.n_robots)
    index_a = {n: i for i, n in enumerate(a.names)}
    cb = [ca[index_a[n]] if n in index_a else "0.3" for n in b.names]
    style = scene.path_style(max(len(robots_a), len(robots_b)))
    scene.draw_paths(ax, paths_a, [ca[i] for i in robots_a], gid="paths_a", **style)
    scene.draw_paths(ax, paths_b, [cb[i] for i in robots_b], linestyle=(0, (4, 2)),
                     gid="paths_b", linewidth=style["linewidth"] * 1.4,
                     alpha=style["alpha"] * 0.8)
    scene.draw_markers(ax, pa, start_a, end_a, ca)
    ax.scatter(end_b[:, 0], end_b[:, 1], s=scene.marker_size(b.n_robots, 30.0), marker="s",
               c=cb, edgecolors="black", linewidths=0.5 if b.n_robots <= 1000 else 0.0,
               zorder=6, gid="end_b")
    scene.frame_scene(ax, extent, "paths")
    ax.legend(handles=_legend(a, b, ca), fontsize=8, loc="upper left", framealpha=0.9)
    return fig, ax, ax2, ca, index_a


def _difference_panel(ax2, diff, ca, index_a):
    """The right panel: |q_A - q_B| of each robot (or max and mean) versus time."""
    t, dd, names = diff["t"], diff["diff"], diff["names"]
    logscale = wants_log(dd if dd is not None else diff["max"], "auto", 1.5)
    if dd is not None:
        for k, n in enumerate(names):
            ax2.plot(t, dd[:, k], color=ca[index_a[n]], lw=1.4,
                     ls=LINESTYLES[k % len(LINESTYLES)], label=f"robot {n}",
                     gid=f"difference:{k}")
    else:
        ax2.plot(t, diff["max"], color=OKABE_ITO[1], lw=1.4,
                 label=f"max over {len(names)} robots", gid="difference:max")
        ax2.plot(t, diff["mean"], color=OKABE_ITO[0], lw=1.4, label="mean",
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


def add_arguments(ap):
    add_common_arguments(ap, "compare.png in the current directory", dpi=150,
                         runs=(("run_a", "RUN_A", "first apfsim run (output directory or trajectory.h5)"),
                               ("run_b", "RUN_B", "second apfsim run (output directory or trajectory.h5)")),
                         title_default="names the runs", max_points=2000, max_paths=scene.MAX_PATHS, grid=200)


def run(args):
    out = check_output(args.output or "compare.png")
    with open_run(args.run_a) as a, open_run(args.run_b) as b:
        setup_matplotlib()
        fig, info = plot(a, b, max_points=args.max_points, max_paths=args.max_paths,
                         grid=args.grid, title=args.title)
        fig.savefig(out, dpi=args.dpi)
    dmax = info["max"]
    if np.isfinite(dmax).any():
        k = int(np.nanargmax(dmax))
        print(f"max |q_A - q_B| = {dmax[k]:.6g} (robot {info['names'][info['argmax'][k]]}, "
              f"t = {info['t'][k]:.6g})")
    print(f"wrote {out}")
