"""Formation quality versus time: each edge's length error |r_ij| - d_ij, each robot's
distance to the target, and the smallest clearance to the obstacles and to the workspace
boundary.

Log scales are used where the values span decades (--log auto, the default): the edge
error is then drawn as its magnitude. Large formations are summarized (max, RMS and
min over edges; min, mean and max over robots) instead of one line each, computed a
block of output rows at a time, on fewer output times for huge formations.

    python -m apfsim_plot formation RUN [-o FILE.png|.pdf|.svg] [--log auto|on|off]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import model, scene
from .cli import OKABE_ITO, check_output, robot_colors, setup_matplotlib, add_arguments as add_common_arguments
from .reader import Run, open_run

SUMMARY = "edge length errors, distances to the target and clearances versus time"

MAX_LINES = 12       # more edges / robots than this are summarized
# Line styles as well as colours, so that coinciding lines (a symmetric formation's
# edges) stay distinguishable, also in greyscale.
LINESTYLES = ("-", (0, (5, 2)), (0, (1, 1.5)), (0, (5, 1.5, 1, 1.5)))
EDGE_BUDGET = 30_000_000   # edge evaluations for a summarized formation (times x edges)
ROW_BUDGET = 50_000_000    # robot states read for a summarized formation (times x robots)


def edge_error_stats(q: np.ndarray, edges: np.ndarray, rest: np.ndarray,
                     budget: int = 250_000) -> dict:
    """max |e|, RMS e and min e over edges at each time, for q (T, N, 2),
    computed a block of times at a time so that huge formations fit in memory."""
    T, E = len(q), len(edges)
    out = {k: np.empty(T) for k in ("max", "rms", "min")}
    block = max(1, budget // max(E, 1))
    i, j = np.ascontiguousarray(edges[:, 0]), np.ascontiguousarray(edges[:, 1])
    for a in range(0, T, block):
        e = model.edge_lengths_ij(q[a:a + block], i, j)
        e -= rest
        # without NaN (most blocks), max, sum / count and min: the same numbers as nanmax,
        # nanmean (its sum, then its division) and nanmin, without their copies
        nan = bool(np.isnan(e).any())
        ae = np.abs(e)
        out["max"][a:a + block] = np.nanmax(ae, axis=1) if nan else ae.max(axis=1)
        # e * e (in |e|'s array, used) laid out times-first, as the fancy indexing of the
        # lengths laid it out before: the sums over edges in the same order, bit for bit
        ee = np.asfortranarray(np.multiply(e, e, out=ae))
        out["rms"][a:a + block] = np.sqrt(np.nanmean(ee, axis=1) if nan else
                                          np.sum(ee, axis=1) / ee.shape[1])
        out["min"][a:a + block] = np.nanmin(e, axis=1) if nan else e.min(axis=1)
    return out


def formation_series(run: Run, max_points: int | None = None) -> dict:
    """What the figure plots, by name: rows (T,) and t (T,) the output rows used;
    edge_error (T, E) for up to MAX_LINES edges, else None and edge_stats the max / rms /
    min over edges; distance (T, N) for up to MAX_LINES robots, else None and
    distance_stats the max / mean / min over robots; clearance_obstacles (T,) and
    clearance_workspace (T,), each None without obstacles / a workspace (robots with bodies:
    their surfaces', |q - c| - rho - r and rho_0 - |q - c_0| - r). Huge runs use
    at most EDGE_BUDGET / E and ROW_BUDGET / N output times."""
    p = run.params
    E, N = p.n_edges, p.n_robots
    cap = None
    if E > MAX_LINES:
        cap = max(100, EDGE_BUDGET // E)
    if N > MAX_LINES:
        cap = min(cap or ROW_BUDGET, max(100, ROW_BUDGET // N))
    if cap is not None:
        max_points = cap if not max_points or max_points <= 0 else min(max_points, cap)
    rows = scene.subsample_rows(run.n_rows, max_points)
    T = len(rows)
    err = np.empty((T, E)) if E <= MAX_LINES else None
    est = {k: np.empty(T) for k in ("max", "rms", "min")} if E > MAX_LINES else None
    dist = np.empty((T, N)) if N <= MAX_LINES else None
    dst = {k: np.empty(T) for k in ("max", "mean", "min")} if N > MAX_LINES else None
    co = np.empty(T) if p.obstacles else None
    cw = np.empty(T) if p.workspace is not None else None
    for a, q in run.iter_rows(rows):
        b = a + len(q)
        if err is not None:
            err[a:b] = model.edge_lengths(q, p.edges) - p.rest_lengths
        else:
            st = edge_error_stats(q, p.edges, p.rest_lengths)
            for k in est:
                est[k][a:b] = st[k]
        d = q - p.target
        dd = model.distances(d) if run.dimension == 3 else np.hypot(d[..., 0], d[..., 1])
        if dist is not None:
            dist[a:b] = dd
        else:
            dst["max"][a:b] = np.nanmax(dd, axis=1)
            dst["mean"][a:b] = np.nanmean(dd, axis=1)
            dst["min"][a:b] = np.nanmin(dd, axis=1)
        obs, ws = model.clearance(p, q)
        if p.has_bodies:      # a body's clearance: its surface's (diagnostics.dat's, docs/model.md)
            obs = obs - p.body_radii[:, None]
            ws = ws - p.body_radii if ws is not None else None
        if co is not None:
            co[a:b] = obs.min(axis=(1, 2))
        if cw is not None:
            cw[a:b] = ws.min(axis=1)
    return dict(rows=rows, t=run.t[rows], edge_error=err, edge_stats=est, distance=dist,
                distance_stats=dst, clearance_obstacles=co, clearance_workspace=cw)


def wants_log(values: np.ndarray, mode: str, decades: float = 2.0) -> bool:
    """Log scale when asked, or (auto) when the positive values span > `decades`."""
    if mode == "off":
        return False
    v = np.abs(values[np.isfinite(values)])
    v = v[v > 0]
    if mode == "on":
        return v.size > 0
    if v.size < 2:
        return False
    return bool(np.log10(v.max() / v.min()) > decades)


def plot(run: Run, log: str = "auto", max_points: int | None = 5000,
         figsize=(9.0, 9.5), title: str | None = None):
    """Make the figure; returns (fig, series) with series = formation_series(...)."""
    import matplotlib.pyplot as plt

    p = run.params
    s = formation_series(run, max_points)
    t = s["t"]
    has_clearance = s["clearance_obstacles"] is not None or s["clearance_workspace"] is not None
    n_panels = 3 if has_clearance else 2
    fig, axes = plt.subplots(n_panels, 1, figsize=(figsize[0], figsize[1] * n_panels / 3),
                             sharex=True, layout="constrained")

    # Edge length errors.
    ax = axes[0]
    err, st = s["edge_error"], s["edge_stats"]
    E = p.n_edges
    logscale = E > 0 and wants_log(err if err is not None else
                                   np.concatenate([st["max"], st["rms"]]), log, 2.0)
    names = p.names
    if E == 0:
        ax.text(0.5, 0.5, "no formation edges", ha="center", va="center",
                transform=ax.transAxes)
    elif err is not None:
        cols = robot_colors(E)
        for k, (i, j) in enumerate(p.edges):
            y = np.abs(err[:, k]) if logscale else err[:, k]
            ax.plot(t, y, color=cols[k], lw=1.3, ls=LINESTYLES[k % len(LINESTYLES)],
                    label=f"edge {names[i]}-{names[j]}", gid=f"edge_error:{k}")
    else:
        ax.plot(t, st["max"], color=OKABE_ITO[1], lw=1.4,
                label=f"max over {E} edges", gid="edge_error:max")
        ax.plot(t, st["rms"], color=OKABE_ITO[0], lw=1.4, label="RMS", gid="edge_error:rms")
        if not logscale:
            ax.plot(t, st["min"], color=OKABE_ITO[3], lw=1.0, ls="--",
                    label="min (signed)", gid="edge_error:min")
    if logscale:
        ax.set_yscale("log")
        ax.set_ylabel("|edge length error|\n| |r_ij| - d_ij |")
    else:
        ax.axhline(0.0, color="0.5", lw=0.6)
        ax.set_ylabel("edge length error\n|r_ij| - d_ij")
    ax.set_title("formation error")
    if E:
        ax.legend(fontsize=8, loc="best", ncol=2 if E > 6 else 1)
    ax.grid(True, which="both", alpha=0.3)

    # Distance to the target.
    ax = axes[1]
    dist, dst = s["distance"], s["distance_stats"]
    N = p.n_robots
    dlog = wants_log(dist if dist is not None else np.concatenate(list(dst.values())),
                     log, decades=1.5)
    if dist is not None:
        cols = robot_colors(N)
        for i in range(N):
            ax.plot(t, dist[:, i], color=cols[i], lw=1.3, ls=LINESTYLES[i % len(LINESTYLES)],
                    label=f"robot {names[i]}", gid=f"distance:{i}")
    else:
        ax.plot(t, dst["max"], color=OKABE_ITO[1], lw=1.4,
                label=f"max over {N} robots", gid="distance:max")
        ax.plot(t, dst["mean"], color=OKABE_ITO[0], lw=1.4, label="mean", gid="distance:mean")
        ax.plot(t, dst["min"], color=OKABE_ITO[2], lw=1.4, label="min", gid="distance:min")
    if dlog:
        ax.set_yscale("log")
    ax.set_ylabel("distance to target\n|q_i - q_T|")
    ax.set_title("approach to the target")
    ax.legend(fontsize=8, loc="best", ncol=2 if N > 6 else 1)
    ax.grid(True, which="both", alpha=0.3)

    # Smallest clearance.
    if has_clearance:
        ax = axes[2]
        co, cw = s["clearance_obstacles"], s["clearance_workspace"]
        both = np.concatenate([c for c in (co, cw) if c is not None])
        clog = log != "off" and np.all(both[np.isfinite(both)] > 0) and \
            wants_log(both, log, decades=1.5)
        if co is not None:
            ax.plot(t, co, color=OKABE_ITO[0], lw=1.4,
                    label=f"to obstacles (min over robots, {len(p.obstacles)} obstacle"
                          f"{'s' if len(p.obstacles) != 1 else ''})",
                    gid="clearance:obstacles")
        if cw is not None:
            ax.plot(t, cw, color=OKABE_ITO[1], lw=1.4, ls="--",
                    label="to workspace boundary (min over robots)",
                    gid="clearance:workspace")
        if clog:
            ax.set_yscale("log")
        else:
            ax.axhline(0.0, color="black", lw=0.8)
        ax.set_ylabel("smallest clearance")
        ax.set_title("clearance (distance to the nearest boundary" + (", of the bodies' surfaces)" if p.has_bodies else ")"))
        ax.legend(fontsize=8, loc="best")
        ax.grid(True, which="both", alpha=0.3)

    axes[-1].set_xlabel("t")
    fig.suptitle(title or scene.run_title(run, "formation"))
    return fig, s


def add_arguments(ap):
    add_common_arguments(ap, "formation.png in the run's directory", dpi=150)
    ap.add_argument("--log", choices=("auto", "on", "off"), default="auto",
                    help="log y scales: where values span decades (auto, default), "
                         "always, or never")
    ap.add_argument("--max-points", type=int, default=5000, metavar="N",
                    help="plot at most N output times, evenly subsampled; 0 plots every row "
                         "(default: 5000)")


def run(args):
    out = check_output(args.output) if args.output else None
    with open_run(args.run) as r:
        out = out or check_output(Path(r.path) / "formation.png")
        setup_matplotlib()
        fig, _ = plot(r, log=args.log, max_points=args.max_points, title=args.title)
        fig.savefig(out, dpi=args.dpi)
    print(f"wrote {out}")
