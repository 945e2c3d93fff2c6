"""The safety filter over two varied numbers (e.g. configs/safety/sweep_gamma_alpha.sweep:
control.safety.gamma x control.max_acceleration), from a sweep's DIR/sweep.csv: two heat
maps side by side, the smallest robot-robot separation of each member (min_robot_separation,
a diverging scale about 0: below it bodies overlapped) and its infeasible stages
(safety_infeasible_stages), each cell written with its value; a cell whose member had an
infeasible stage is hatched on both maps (where the filter's guarantee does not hold).

    python -m apfsim_plot safety_map DIR [-o FILE.png|.pdf|.svg]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .cli import ApfsimError, check_output, setup_matplotlib, add_arguments as add_common_arguments
from .sweep import Sweep

SUMMARY = "a sweep of the safety filter: min_robot_separation and infeasible stages over two axes"
COLUMNS = ("min_robot_separation", "safety_infeasible_stages")


def grid(sw: Sweep):
    """The two axes' values and, per cell (rows: the second axis), each column's value
    (the first sample of the cell's members): (vx, vy, {column: (ny, nx)})."""
    if len(sw.axes) != 2:
        raise ApfsimError(f"{sw.dir}: {len(sw.axes)} axes: the safety map needs two (e.g. "
                          "configs/safety/sweep_gamma_alpha.sweep)")
    for c in COLUMNS:
        if c not in sw.numbers:
            raise ApfsimError(f"{sw.dir}/sweep.csv: no {c} column (a sweep of an older apfsim?)")
    kx, ky = sw.axes
    vx, vy = np.asarray(sw.axis_values[kx], float), np.asarray(sw.axis_values[ky], float)
    ix = np.array([int(np.argmin(np.abs(vx - x))) for x in sw.numbers[kx]])
    iy = np.array([int(np.argmin(np.abs(vy - y))) for y in sw.numbers[ky]])
    cells = {c: np.full((len(vy), len(vx)), np.nan) for c in COLUMNS}
    for k in np.argsort(sw.member, kind="stable")[::-1]:  # the first member of a cell last: it stays
        for c in COLUMNS:
            cells[c][iy[k], ix[k]] = sw.numbers[c][k]
    return vx, vy, cells


def plot(sw: Sweep, figsize=(11.0, 4.6), title: str | None = None):
    """Make the figure. Returns (fig, info): 'vx', 'vy', 'cells' (grid), 'guarantee' (every
    cell without an infeasible stage has min_robot_separation >= 0)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import TwoSlopeNorm
    vx, vy, cells = grid(sw)
    kx, ky = sw.axes
    fig, axes = plt.subplots(1, 2, figsize=figsize, layout="constrained")
    separation, infeasible = cells["min_robot_separation"], cells["safety_infeasible_stages"]
    finite = separation[np.isfinite(separation)]
    low = min(float(finite.min()), -1e-12) if len(finite) else -1.0
    high = max(float(finite.max()), 1e-12) if len(finite) else 1.0
    panels = [(separation, "RdBu", TwoSlopeNorm(vmin=low, vcenter=0.0, vmax=high),
               "min robot separation (< 0: bodies overlapped)", "separation"),
              (infeasible, "Oranges", None, "infeasible robot-stages", "infeasible")]
    edges_x, edges_y = np.arange(len(vx) + 1) - 0.5, np.arange(len(vy) + 1) - 0.5
    for ax, (value, cmap, norm, label, gid) in zip(axes, panels):
        mesh = ax.pcolormesh(edges_x, edges_y, np.ma.masked_invalid(value), cmap=cmap, norm=norm,
                             shading="flat", gid=gid)
        fig.colorbar(mesh, ax=ax, pad=0.02).set_label(label)
        from matplotlib.patches import Rectangle
        for r, c in zip(*np.nonzero(infeasible > 0)):
            ax.add_patch(Rectangle((c - 0.5, r - 0.5), 1.0, 1.0, fill=False, hatch="//", edgecolor="black",
                                   lw=0.0, gid=f"{gid}:hatched"))
        for r in range(len(vy)):
            for c in range(len(vx)):
                v = value[r, c]
                if np.isfinite(v):
                    ax.text(c, r, f"{v:.3g}" if gid == "separation" else f"{int(v)}", ha="center",
                            va="center", fontsize=7, gid=f"{gid}:text")
        ax.set_xticks(range(len(vx)), [f"{v:.3g}" for v in vx])
        ax.set_yticks(range(len(vy)), [f"{v:.3g}" for v in vy])
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
    ok = np.isfinite(separation) & (infeasible == 0)
    guarantee = bool(np.all(separation[ok] >= 0))
    fig.suptitle(title or f"{sw.dir.name}: the safety filter over {kx} x {ky}\n"
                 f"hatched: a member with infeasible stages; without any, min separation >= 0: "
                 f"{'yes' if guarantee else 'NO'}", fontsize=10)
    return fig, dict(vx=vx, vy=vy, cells=cells, guarantee=guarantee)


def add_arguments(ap):
    add_common_arguments(ap, "DIR/safety_map.png", dpi=120, runs=(("run", "DIR", "a sweep's -o DIR"),),
                         title_default="names the axes and the guarantee")


def run(args):
    out = check_output(args.output) if args.output else None
    sw = Sweep(args.run)
    out = out or check_output(Path(sw.dir) / "safety_map.png")
    setup_matplotlib()
    import matplotlib.pyplot as plt
    fig, info = plot(sw, title=args.title)
    try:
        fig.savefig(out, dpi=args.dpi)
    finally:
        plt.close(fig)
    infeasible = info["cells"]["safety_infeasible_stages"]
    print(f"wrote {out}: {int(np.sum(infeasible > 0))} of {infeasible.size} members with infeasible stages; "
          f"every other has min_robot_separation >= 0: {'yes' if info['guarantee'] else 'no'}")
