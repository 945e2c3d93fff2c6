"""The smallest robot-robot separation over time: min over pairs i < j of
s_ij = |q_i - q_j| - r_i - r_j (docs/model.md, "Bodies and contact"), from the run's
positions and each robot's body_radius (run.cfg), with the zero line (below it, bodies
overlap: a contact) and the smallest separation of summary.json's robot_contact marked.
With the safety filter on (control.safety), a second panel draws the smallest barrier value
h over time from the run's safety.dat (docs/output.md: the smallest h over the stages since
the row before), with the zero line (h >= 0 is the filter's certificate).

Few robots: every pair at every row (numpy). Many: a k-d tree per row (scipy's cKDTree):
the nearest-neighbour distances bound the smallest separation, and only the pairs within
that bound plus 2 r_max are examined.

    python -m apfsim_plot separation RUN [-o FILE.png|.pdf|.svg] [--max-points N]
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import model, scene
from .cli import ApfsimError, check_output, setup_matplotlib, add_arguments as add_common_arguments
from .reader import Run, open_run

SUMMARY = "the smallest robot-robot separation |q_i - q_j| - r_i - r_j over time"
BRUTE_FORCE_ROBOTS = 64        # up to this many robots: every pair, vectorized over rows


def _all_pairs(q: np.ndarray, radii: np.ndarray):
    """Smallest separation and its pair at each row of q (k, N, 2), every pair."""
    i, j = np.triu_indices(q.shape[1], k=1)
    d = q[:, i, :] - q[:, j, :]
    s = (model.distances(d) if d.shape[-1] == 3 else np.hypot(d[..., 0], d[..., 1])) \
        - (radii[i] + radii[j])
    k = np.nanargmin(s, axis=1)
    return s[np.arange(len(s)), k], i[k], j[k]


def _tree_row(q: np.ndarray, radii: np.ndarray):
    """Smallest separation and its pair at one row q (N, 2): the nearest neighbour of
    each robot bounds it (s_min <= d_nn - r_a - r_b), and any pair below the bound is
    closer than bound + 2 r_max: those pairs are examined exactly."""
    from scipy.spatial import cKDTree
    tree = cKDTree(q)
    dist, nn = tree.query(q, k=2)
    a = np.arange(len(q))
    bound = float(np.min(dist[:, 1] - radii - radii[nn[:, 1]]))
    pairs = tree.query_pairs(max(bound + 2.0 * float(radii.max()), 0.0) * (1 + 1e-12) + 1e-300,
                             output_type="ndarray")
    if len(pairs) == 0:             # coincident robots only, or a bound of 0
        k = int(np.argmin(dist[:, 1] - radii - radii[nn[:, 1]]))
        i, j = sorted((int(a[k]), int(nn[k, 1])))
        return bound, i, j
    i, j = pairs[:, 0], pairs[:, 1]
    s = (model.distances(q[i] - q[j]) if q.shape[-1] == 3 else np.hypot(*(q[i] - q[j]).T)) \
        - radii[i] - radii[j]
    k = int(np.argmin(s))
    return float(s[k]), int(min(i[k], j[k])), int(max(i[k], j[k]))


def separation_series(run: Run, max_points: int | None = None, radii=None) -> dict:
    """The smallest separation at each row drawn (max_points of them, evenly; all rows
    when None): 'rows', 't', 'min' (T,), 'pair' (T, 2) robot indices."""
    n = run.n_robots
    if n < 2:
        raise ApfsimError(f"{run.path}: one robot: no robot-robot separation")
    radii = np.asarray(run.params.body_radii if radii is None else radii, dtype=float)
    if radii.shape != (n,):
        radii = np.zeros(n)
    rows = scene.subsample_rows(run.n_rows, max_points)
    smallest = np.empty(len(rows))
    pair = np.empty((len(rows), 2), dtype=np.int64)
    for a, q in run.iter_rows(rows):
        if n <= BRUTE_FORCE_ROBOTS:
            s, i, j = _all_pairs(q, radii)
            smallest[a:a + len(q)], pair[a:a + len(q), 0], pair[a:a + len(q), 1] = s, i, j
        else:
            for k in range(len(q)):
                smallest[a + k], pair[a + k, 0], pair[a + k, 1] = _tree_row(q[k], radii)
    return dict(rows=rows, t=run.t[rows], min=smallest, pair=pair)


def read_summary_contact(run: Run):
    """summary.json's robot_contact (docs/output.md) beside the run, or None (no file,
    contact off, or an HDF5 file elsewhere)."""
    path = Path(run.path) / "summary.json"
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text()).get("robot_contact")
    except (OSError, ValueError):
        return None


def read_safety(run: Run):
    """The run's safety.dat (t, min_h, filtered, saturated, infeasible) as a dict of arrays,
    or None (no file: the filter off, or an HDF5 file elsewhere)."""
    path = Path(run.path) / "safety.dat"
    if not path.is_file():
        return None
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.size == 0:
        return None
    return dict(t=data[:, 0], min_h=data[:, 1], filtered=data[:, 2], saturated=data[:, 3],
                infeasible=data[:, 4])


def plot(run: Run, max_points: int | None = 5000, figsize=(8.0, 4.8), title: str | None = None):
    """Make the figure. Returns (fig, info): the series (separation_series), 'summary'
    (summary.json's robot_contact or None) and 'safety' (read_safety: the h panel's, or None)."""
    import matplotlib.pyplot as plt
    series = separation_series(run, max_points)
    contact = read_summary_contact(run)
    safety = read_safety(run)
    if safety is None:
        fig, ax = plt.subplots(figsize=figsize, layout="constrained")
    else:
        fig, (ax, ax_h) = plt.subplots(2, 1, sharex=True, figsize=(figsize[0], figsize[1] * 1.6),
                                       layout="constrained")
    t, s = series["t"], series["min"]
    ax.plot(t, s, lw=1.2, color="#0072B2", label="min over pairs of |q_i - q_j| - r_i - r_j",
            gid="separation")
    ax.axhline(0.0, color="black", lw=0.9, ls="--", label="contact (bodies touch)", gid="zero")
    below = s < 0
    if below.any():
        ax.fill_between(t, s, 0.0, where=below, color="#D55E00", alpha=0.3,
                        label="overlap", gid="overlap")
    if contact and contact.get("min_separation"):
        m = contact["min_separation"]
        ax.plot([m["t"]], [m["min"]], ls="none", marker="o", ms=8, mfc="none", mec="#D00000",
                mew=1.6, gid="summary",
                label=f"summary.json: {m['min']:.4g} ({m['robots'][0]}, {m['robots'][1]}), "
                      f"{contact['contacts']} contacts")
    ax.set_xlabel("t")
    ax.set_ylabel("smallest separation")
    ax.legend(fontsize=8)
    if safety is not None:
        finite = np.isfinite(safety["min_h"])  # the first row: no stage yet
        ax_h.plot(safety["t"][finite], safety["min_h"][finite], lw=1.2, color="#009E73", gid="min_h",
                  label="smallest h over the stages since the row before (safety.dat)")
        ax_h.axhline(0.0, color="black", lw=0.9, ls="--", label="h = 0 (the certificate's edge)", gid="h_zero")
        infeasible = np.diff(safety["infeasible"], prepend=0.0) > 0
        if infeasible.any():
            ax_h.plot(safety["t"][infeasible & finite], safety["min_h"][infeasible & finite], ls="none",
                      marker="x", color="#D55E00", ms=5, gid="infeasible",
                      label=f"infeasible stages ({int(safety['infeasible'][-1])} robot-stages in all)")
        ax_h.set_xlabel("t")
        ax_h.set_ylabel("smallest h")
        ax_h.legend(fontsize=8)
    if title is None:
        title = scene.run_title(run, "robot-robot separation")
        if not run.params.has_bodies:
            title += "\npoints (every body_radius 0): centre distances"
    ax.set_title(title)
    return fig, dict(series, summary=contact, safety=safety)


def add_arguments(ap):
    add_common_arguments(ap, "separation.png in the run's directory", dpi=120, max_points=5000)


def run(args):
    out = check_output(args.output) if args.output else None
    with open_run(args.run) as r:
        out = out or check_output(Path(r.path) / "separation.png")
        setup_matplotlib()
        import matplotlib.pyplot as plt
        fig, info = plot(r, max_points=args.max_points, title=args.title)
        try:
            fig.savefig(out, dpi=args.dpi)
        finally:
            plt.close(fig)
    k = int(np.argmin(info["min"]))
    names = r.names
    print(f"wrote {out}: smallest separation {info['min'][k]:.6g} at t = {info['t'][k]:g} "
          f"(robots {names[info['pair'][k, 0]]} and {names[info['pair'][k, 1]]})")
