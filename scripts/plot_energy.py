#!/usr/bin/env python3
"""The energy budget of an apfsim run, from OUTDIR/diagnostics.dat (docs/output.md):
top, the energy E(t), the energy dissipated so far and (normalized law) the input's work,
with E + dissipated - work, which the exact solution keeps at E(t_start); bottom, the
budget residual |E - E(t_start) + dissipated - work| on a log scale.

    plot_energy.py OUTDIR [-o FILE.png|.pdf|.svg]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

COLUMNS = ("t", "E", "dissipation", "dissipated", "max_edge_error", "min_obstacle_clearance",
           "min_workspace_clearance", "centroid_distance", "input_power", "input_work", "budget_residual")


def read_diagnostics(outdir: Path) -> dict:
    """The columns of OUTDIR/diagnostics.dat by name (checked against its header)."""
    path = Path(outdir) / "diagnostics.dat"
    if not path.is_file():
        raise SystemExit(f"plot_energy.py: {path}: no such file (a run of apfsim writes it)")
    header = [line for line in path.read_text().splitlines() if line.startswith("# columns:")]
    names = header[0].split(":", 1)[1].split() if header else []
    if tuple(names[:len(COLUMNS)]) != COLUMNS:
        raise SystemExit(f"plot_energy.py: {path}: unexpected columns {names}")
    data = np.loadtxt(path, comments="#", ndmin=2)
    if data.shape[0] == 0:
        raise SystemExit(f"plot_energy.py: {path}: no rows")
    return {name: data[:, k] for k, name in enumerate(names)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("outdir", type=Path)
    parser.add_argument("-o", "--output", type=Path, help="image file (default OUTDIR/energy.png)")
    args = parser.parse_args(argv)
    d = read_diagnostics(args.outdir)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = d["t"]
    normalized = np.any(d["input_work"] != 0)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True,
                                      gridspec_kw={"height_ratios": [2, 1]})
    top.plot(t, d["E"], label="E (kinetic + springs" + ("" if normalized else " + k_f phi") + ")")
    top.plot(t, d["dissipated"], "--", label="dissipated: integral of c|v|^2 + (k_d/2) Cd^2")
    balance = d["E"] + d["dissipated"] - d["input_work"]
    if normalized:
        top.plot(t, d["input_work"], ":", label="input work: integral of u . v")
        top.plot(t, balance, "k-", lw=0.8, label="E + dissipated - work (= E(t_start) exactly)")
    else:
        top.plot(t, balance, "k-", lw=0.8, label="E + dissipated (= E(t_start) exactly)")
    top.set_ylabel("energy")
    top.legend(fontsize=8)
    top.set_title(f"energy budget: {args.outdir}")
    residual = np.abs(d["budget_residual"])
    positive = residual > 0
    if np.any(positive):
        bottom.semilogy(t[positive], residual[positive], lw=0.8)
    bottom.set_ylabel("|budget residual|")
    bottom.set_xlabel("t")
    fig.tight_layout()
    output = args.output or args.outdir / "energy.png"
    fig.savefig(output, dpi=120)
    print(output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
