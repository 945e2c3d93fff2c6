"""The outcomes of a sweep (apfsim --sweep), from its DIR/sweep.csv and DIR/sweep.json.

One varied number: the metrics (final distance, arrival time, formation error, obstacle
clearance) against its value, failed members marked by status. Two axes: a heat map of
the final distance (or --metric t_arrival) with collisions and the other failures in
colours of their own. start.offset varied (samples or an axis): the starting points (the
base formation's centroid moved by each offset) coloured by outcome over the obstacles
and the workspace, the basin of attraction of the controller (a 3-D base: the starting
centroids in R^3 on 3-D axes among the obstacle balls). Two other varied numbers:
the same map in their plane.

    python -m apfsim_plot sweep DIR [-o FILE.png|.pdf|.svg] [--metric final_distance|t_arrival]
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from .cli import ApfsimError, check_output, setup_matplotlib, warn, add_arguments as add_common_arguments

SUMMARY = "a sweep's outcomes: metrics against a value, a heat map, or a map of starting points"

STATUSES = ("completed", "collision", "left_workspace", "non_finite", "robot_collision", "unstable",
            "invalid", "failed")
# failures in colours of their own (Okabe & Ito); completed members take the metric's map
STATUS_COLORS = {"collision": "#D55E00", "left_workspace": "#E69F00", "non_finite": "#CC79A7",
                 "robot_collision": "#F0E442", "unstable": "#56B4E9", "invalid": "#000000", "failed": "#999999"}
OUTCOME_COLORS = {"arrived": "#009E73", "completed": "#0072B2", **STATUS_COLORS}
NUMBER_COLUMNS = ("steps", "t", "final_distance", "t_arrival", "max_formation_error",
                  "min_obstacle_clearance", "min_workspace_clearance", "min_robot_separation", "saturated_stages", "wall_s")
METRICS = ("final_distance", "t_arrival", "max_formation_error", "min_obstacle_clearance")


class Sweep:
    """A sweep's table and description: columns as arrays, varied keys in order."""

    def __init__(self, directory):
        self.dir = Path(directory)
        if self.dir.is_file():
            self.dir = self.dir.parent
        csv_path, json_path = self.dir / "sweep.csv", self.dir / "sweep.json"
        for p in (csv_path, json_path):
            if not p.is_file():
                raise ApfsimError(f"{p}: no such file (is {self.dir} the -o DIR of an apfsim --sweep?)")
        try:
            self.info = json.loads(json_path.read_text())
        except ValueError as exc:
            raise ApfsimError(f"{json_path}: not JSON: {exc}") from None
        with csv_path.open(newline="") as f:
            rows = list(csv.reader(f))
        if not rows or rows[0][:1] != ["member"]:
            raise ApfsimError(f"{csv_path}: not a sweep table (no member column)")
        header, body = rows[0], [r for r in rows[1:] if len(r) == len(rows[0])]
        if not body:
            raise ApfsimError(f"{csv_path}: no rows")
        if len(body) < len(rows) - 1:
            warn(f"{csv_path}: {len(rows) - 1 - len(body)} rows of the wrong length skipped")
        self.header = header
        col = {name: [r[i] for r in body] for i, name in enumerate(header)}
        self.status = np.array(col["status"])
        self.arrived = np.array([v == "true" for v in col["arrived"]])
        self.member = np.array([int(v) for v in col["member"]])
        self.numbers = {}
        for name in header:
            if name in ("member", "status", "reason", "arrived"):
                continue
            self.numbers[name] = np.array([float(v) if v != "" else math.nan for v in col[name]])
        self.varied = header[1:header.index("status")]
        resolved = self.info.get("resolved", {})
        self.axes = [a["key"] for a in resolved.get("axes", [])]
        self.random = [r["key"] for r in resolved.get("random", [])]
        self.axis_values = {a["key"]: a["values"] for a in resolved.get("axes", [])}
        self.samples = int(resolved.get("samples", 1))
        self.arrival_radius = resolved.get("arrival_radius")

    @property
    def n(self) -> int:
        return len(self.member)

    def failed(self) -> np.ndarray:
        return self.status != "completed"

    def outcome(self) -> np.ndarray:
        """Per member: 'arrived', 'completed' (not arrived) or the failure's status."""
        out = self.status.astype(object)
        out[(self.status == "completed") & self.arrived] = "arrived"
        return out


def choose_mode(sw: Sweep) -> str:
    keys = sw.axes + sw.random
    if "start.offset" in keys:
        return "start"
    scalar = [c for c in sw.varied if not c.endswith("]")]
    if len(sw.axes) == 2 and all(c in scalar for c in sw.axes):
        return "heatmap"
    if len(sw.varied) == 1:
        return "line"
    if len(sw.varied) == 2:
        return "plane"
    raise ApfsimError(f"{sw.dir}: {len(sw.varied)} varied numbers ({', '.join(sw.varied)}): "
                      "this command draws one number, two axes, two numbers or start.offset")


def _status_legend(ax, statuses, colors, loc="best", dot=None):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    handles = [Patch(facecolor=colors[s], edgecolor="none", label=s.replace("_", " "))
               for s in statuses]
    if dot:
        handles.append(Line2D([], [], ls="none", marker=".", color="white", mec="black", mew=0.3,
                              ms=8, label=dot))
    if handles:
        ax.legend(handles=handles, fontsize=8, loc=loc, framealpha=0.9)


def plot_line(sw: Sweep, fig):
    key = sw.varied[0]
    x = sw.numbers[key]
    failed = sw.failed()
    panels = fig.subplots(len(METRICS), 1, sharex=True)
    drawn_failures = 0
    for ax, metric in zip(panels, METRICS):
        y = sw.numbers[metric]
        ok = ~failed
        order = np.argsort(x[ok], kind="stable")
        ax.plot(x[ok][order], y[ok][order], "o-" if sw.samples == 1 else "o", ms=3.5, lw=1.0,
                color="#0072B2", label="completed", gid=f"{metric}:completed")
        ax.set_ylabel(metric.replace("_", " "), fontsize=9)
        # failures: at their own value where the row has one, else along the bottom
        finite = y[np.isfinite(y)]
        floor = float(np.min(finite)) if len(finite) else 0.0
        for status in STATUS_COLORS:
            sel = sw.status == status
            if not sel.any():
                continue
            ys = np.where(np.isfinite(y[sel]), y[sel], floor)
            ax.scatter(x[sel], ys, marker="x", s=30, color=STATUS_COLORS[status], zorder=3,
                       label=status.replace("_", " "), gid=f"{metric}:{status}")
            drawn_failures += int(sel.sum()) if metric == METRICS[0] else 0
        if metric == "final_distance" and sw.arrival_radius:
            ax.axhline(sw.arrival_radius, color="0.5", lw=0.8, ls=":", label="arrival radius")
    panels[0].legend(fontsize=8)
    panels[-1].set_xlabel(key)
    if key in sw.axis_values and _is_log(sw.axis_values[key]):
        panels[-1].set_xscale("log")
    return dict(mode="line", xlabel=key, failures=drawn_failures, axes=list(panels))


def _is_log(values) -> bool:
    v = np.asarray(values, dtype=float)
    if len(v) < 3 or np.any(v <= 0):
        return False
    r = v[1:] / v[:-1]
    return bool(np.allclose(r, r[0], rtol=1e-9) and not np.isclose(r[0], 1.0))


def plot_heatmap(sw: Sweep, fig, metric: str):
    import matplotlib
    from matplotlib.colors import ListedColormap
    ky, kx = sw.axes  # the first axis down the rows, the second across
    vy = np.asarray(sw.axis_values[ky], dtype=float)
    vx = np.asarray(sw.axis_values[kx], dtype=float)
    iy = np.array([int(np.argmin(np.abs(vy - v))) for v in sw.numbers[ky]])
    ix = np.array([int(np.argmin(np.abs(vx - v))) for v in sw.numbers[kx]])
    value = np.full((len(vy), len(vx)), np.nan)
    cell_status = np.full((len(vy), len(vx)), "", dtype=object)
    m = sw.numbers[metric]
    for r in range(len(vy)):
        for c in range(len(vx)):
            sel = (iy == r) & (ix == c)
            if not sel.any():
                continue
            statuses, counts = np.unique(sw.status[sel], return_counts=True)
            top = statuses[np.argmax(counts)]
            cell_status[r, c] = top
            good = sel & (sw.status == "completed") & np.isfinite(m)
            if top == "completed" and good.any():
                value[r, c] = float(np.median(m[good]))
    ax = fig.subplots()
    cmap = matplotlib.colormaps["viridis"].with_extremes(bad=(1, 1, 1, 0))
    from matplotlib.colors import LogNorm
    finite = value[np.isfinite(value)]
    # a log scale when the values span more than a decade (arrival is at the small end)
    norm = (LogNorm(vmin=float(finite.min()), vmax=float(finite.max()))
            if len(finite) and finite.min() > 0 and finite.max() > 10 * finite.min() else None)
    mesh = ax.pcolormesh(np.arange(len(vx) + 1) - 0.5, np.arange(len(vy) + 1) - 0.5,
                         np.ma.masked_invalid(value), cmap=cmap, norm=norm, shading="flat", gid="metric")
    cb = fig.colorbar(mesh, ax=ax, pad=0.02)
    cb.set_label(metric.replace("_", " ") + (" (completed members" +
                 (", median over samples)" if sw.samples > 1 else ")")))
    present = [s for s in STATUS_COLORS if (cell_status == s).any()]
    codes = np.full(value.shape, np.nan)
    for k, s in enumerate(present):
        codes[cell_status == s] = k
    if present:
        ax.pcolormesh(np.arange(len(vx) + 1) - 0.5, np.arange(len(vy) + 1) - 0.5,
                      np.ma.masked_invalid(codes),
                      cmap=ListedColormap([STATUS_COLORS[s] for s in present]),
                      vmin=-0.5, vmax=len(present) - 0.5, shading="flat", gid="failures")
    # completed but not arrived (within arrival_radius at t_end): a dot on the cell
    dots = 0
    for r in range(len(vy)):
        for c in range(len(vx)):
            sel = (iy == r) & (ix == c) & (sw.status == "completed")
            if sel.any() and not sw.arrived[sel].any():
                ax.plot(c, r, ".", color="white", mec="black", mew=0.3, ms=5, gid="not_arrived")
                dots += 1
    no_arrival = ["completed, not arrived"] if dots else []
    ax.set_xticks(range(len(vx)), [f"{v:.3g}" for v in vx], rotation=45 if len(vx) > 8 else 0)
    ax.set_yticks(range(len(vy)), [f"{v:.3g}" for v in vy])
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    _status_legend(ax, present, STATUS_COLORS, loc="upper right",
                   dot=f"completed, not within {sw.arrival_radius:g} at t_end" if dots else None)
    return dict(mode="heatmap", xlabel=kx, ylabel=ky, failures=int(sum((cell_status == s).sum()
                for s in present)), failure_statuses=present, notes=no_arrival, axes=[ax])


def _base_centroid(sw: Sweep, apfsim=None, dimension: int = 2):
    """The base formation's centroid and the scene's Params, from DIR/run.cfg."""
    from .params import load_params
    cfg = sw.dir / "run.cfg"
    try:
        params = load_params(cfg, apfsim=apfsim)
    except ApfsimError as exc:
        warn(f"{cfg}: {exc}: drawing the offsets without the scene")
        return np.zeros(dimension), None
    return params.positions.mean(axis=0), params


def plot_start_3d(sw: Sweep, fig, centre, params):
    """start.offset of a 3-D base (three columns): the starting centroids in R^3 on
    matplotlib's 3-D axes, coloured by outcome among the obstacle balls and the workspace
    sphere (scene3d), the target a star."""
    from . import scene3d
    ax = fig.add_subplot(projection="3d")
    points = centre + np.column_stack([sw.numbers[f"start.offset[{c}]"] for c in range(3)])
    if params is not None:
        scene3d.draw_balls(ax, params)
        scene3d.draw_target(ax, params)
    outcome = sw.outcome()
    present = [s for s in OUTCOME_COLORS if (outcome == s).any()]
    size = max(4.0, min(30.0, 6000.0 / max(sw.n, 1)))
    colors = dict(OUTCOME_COLORS, invalid="0.72")
    for s in present:
        sel = outcome == s
        scene3d.scatter(ax, points[sel], f"outcome:{s}", s=size, color=colors[s], edgecolors="none",
                        label=f"{s.replace('_', ' ')} ({int(sel.sum())})")
    if params is not None and params.workspace is not None:
        c, r = params.workspace.center, 1.05 * params.workspace.radius
        box = (c[0] - r, c[0] + r, c[1] - r, c[1] + r, c[2] - r, c[2] + r)
    else:
        lo, hi = points.min(axis=0), points.max(axis=0)
        half = 0.575 * float(np.max(hi - lo)) or 1.0
        mid = (lo + hi) / 2
        box = (mid[0] - half, mid[0] + half, mid[1] - half, mid[1] + half, mid[2] - half, mid[2] + half)
    scene3d.frame_box(ax, box)
    ax.legend(fontsize=8, loc="upper left", framealpha=0.9, markerscale=1.5)
    return dict(mode="start", xlabel="x of the starting centroid", ylabel="y of the starting centroid",
                zlabel="z of the starting centroid", failures=int(sw.failed().sum()), outcomes=present,
                axes=[ax], scene=params is not None)


def plot_points(sw: Sweep, fig, mode: str, apfsim=None):
    if mode == "start" and "start.offset[2]" in sw.numbers:
        centre, params = _base_centroid(sw, apfsim, dimension=3)
        return plot_start_3d(sw, fig, centre, params)
    ax = fig.subplots()
    params = None
    if mode == "start":
        centre, params = _base_centroid(sw, apfsim)
        x = centre[0] + sw.numbers["start.offset[0]"]
        y = centre[1] + sw.numbers["start.offset[1]"]
        xlabel, ylabel = "x of the starting centroid", "y of the starting centroid"
        if params is not None:
            from .scene import draw_obstacles
            draw_obstacles(ax, params)
            ax.plot(*params.target, marker="*", ms=11, color="gold", mec="black", zorder=5,
                    ls="none", label="target", gid="target")
    else:
        xlabel, ylabel = sw.varied
        x, y = sw.numbers[xlabel], sw.numbers[ylabel]
    outcome = sw.outcome()
    present = [s for s in OUTCOME_COLORS if (outcome == s).any()]
    size = max(4.0, min(30.0, 6000.0 / max(sw.n, 1)))
    colors = dict(OUTCOME_COLORS, invalid="0.72") if mode == "start" else OUTCOME_COLORS
    for s in present:
        sel = outcome == s
        ax.scatter(x[sel], y[sel], s=size, color=colors[s], edgecolors="none",
                   zorder=4 if s in ("arrived", "completed") else 3, gid=f"outcome:{s}",
                   label=f"{s.replace('_', ' ')} ({int(sel.sum())})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if mode == "start":
        ax.set_aspect("equal")
        if params is not None and params.workspace is not None:
            w = params.workspace
            ax.set_xlim(w.center[0] - 1.05 * w.radius, w.center[0] + 1.05 * w.radius)
            ax.set_ylim(w.center[1] - 1.05 * w.radius, w.center[1] + 1.05 * w.radius)
    ax.legend(fontsize=8, loc="upper left", framealpha=0.9, markerscale=1.5)
    failures = int(sw.failed().sum())
    return dict(mode=mode, xlabel=xlabel, ylabel=ylabel, failures=failures, outcomes=present,
                axes=[ax], scene=params is not None)


def plot(sw: Sweep, metric: str = "final_distance", title: str | None = None, apfsim=None,
         figsize=None):
    """The figure for the sweep. Returns (fig, info): info['mode'] ('line', 'heatmap',
    'start', 'plane'), the axis labels, 'failures' (failed members or cells drawn)."""
    import matplotlib.pyplot as plt
    mode = choose_mode(sw)
    if figsize is None:
        figsize = (7.5, 9.0) if mode == "line" else (8.0, 6.8)
    fig = plt.figure(figsize=figsize, layout="constrained")
    if mode == "line":
        info = plot_line(sw, fig)
    elif mode == "heatmap":
        info = plot_heatmap(sw, fig, metric)
    else:
        info = plot_points(sw, fig, mode, apfsim)
    counts = {s: int((sw.status == s).sum()) for s in STATUSES if (sw.status == s).any()}
    arrived = int(((sw.status == "completed") & sw.arrived).sum())
    if title is None:
        config = Path(str(sw.info.get("config", "?"))).name
        title = (f"sweep of {config}: {sw.n} members, {arrived} arrived; "
                 + ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in counts.items()))
    fig.suptitle(title, fontsize=10)
    info.update(counts=counts, arrived=arrived)
    return fig, info


def add_arguments(ap):
    add_common_arguments(ap, "DIR/sweep.png", dpi=120, title_default="counts of outcomes",
                         runs=(("dir", "DIR", "the sweep's output directory (sweep.csv, sweep.json, run.cfg)"),))
    ap.add_argument("--metric", choices=("final_distance", "t_arrival"), default="final_distance",
                    help="the heat map's colour (default: final_distance)")
    ap.add_argument("--apfsim", default=None, help="the apfsim program that resolves DIR/run.cfg")


def run(args):
    out = check_output(args.output) if args.output else None
    sw = Sweep(args.dir)
    out = out or check_output(sw.dir / "sweep.png")
    setup_matplotlib()
    import matplotlib.pyplot as plt
    fig, info = plot(sw, metric=args.metric, title=args.title, apfsim=args.apfsim)
    try:
        fig.savefig(out, dpi=args.dpi)
    finally:
        plt.close(fig)
    print(f"wrote {out}: {info['mode']} of {sw.n} members, {info['arrived']} arrived, "
          + ", ".join(f"{v} {k}" for k, v in info["counts"].items()))
