"""The energy budget of a run, from its diagnostics.dat (docs/output.md).

Top: the energy E(t), the energy dissipated so far and (normalized law) the input's work,
with E + dissipated - work, which the exact solution keeps at E(t_start). Bottom: the
budget residual |E - E(t_start) + dissipated - work| on a log scale. The control law (what
E holds, whether there is an input's work) is run.cfg's, beside diagnostics.dat.

    python -m apfsim_plot energy RUN [-o FILE.png|.pdf|.svg]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .cli import check_output, setup_matplotlib, add_arguments as add_common_arguments
from .params import case_name
from .reader import DIAGNOSTICS_NAME, Diagnostics, read_diagnostics

SUMMARY = "the energy budget: energy, dissipated energy, input work, residual"


def plot(d: Diagnostics, figsize=(8.0, 6.5), title: str | None = None):
    """Make the figure. Returns (fig, info); info has what was drawn: 'balance' (E +
    dissipated - work), 'residual' (|budget_residual|), 'residual_rows' (the rows with a
    residual > 0, drawn on the log scale), 'normalized'."""
    import matplotlib.pyplot as plt

    t = d["t"]
    normalized = d.law == "normalized"
    work = d["input_work"] if normalized else np.zeros_like(t)
    balance = d["E"] + d["dissipated"] - work
    fig, (top, bottom) = plt.subplots(2, 1, figsize=figsize, sharex=True, layout="constrained",
                                      gridspec_kw={"height_ratios": [2, 1]})
    top.plot(t, d["E"], label="E (kinetic + springs" + ("" if normalized else " + k_f phi") + ")",
             gid="E")
    top.plot(t, d["dissipated"], "--", label="dissipated: integral of c|v|^2 + (k_d/2) Cd^2",
             gid="dissipated")
    if normalized:
        top.plot(t, d["input_work"], ":", label="input work: integral of u . v", gid="input_work")
        top.plot(t, balance, "k-", lw=0.8, label="E + dissipated - work (= E(t_start) exactly)",
                 gid="balance")
    else:
        top.plot(t, balance, "k-", lw=0.8, label="E + dissipated (= E(t_start) exactly)",
                 gid="balance")
    top.set_ylabel("energy")
    top.legend(fontsize=8)
    if title is None:
        title = (f"energy budget: {case_name(d.config, str(d.path.parent.resolve()))} "
                 f"({d.law} law)")
    top.set_title(title)
    residual = np.abs(d["budget_residual"])
    rows = np.flatnonzero(residual > 0)
    if len(rows):
        bottom.semilogy(t[rows], residual[rows], lw=0.8, gid="residual")
    bottom.set_ylabel("|budget residual|")
    bottom.set_xlabel("t")
    info = dict(balance=balance, residual=residual, residual_rows=rows, normalized=normalized)
    return fig, info


def add_arguments(ap):
    add_common_arguments(ap, "energy.png in the run's directory", dpi=120,
                         runs=(("run", "RUN", f"apfsim output directory (its {DIAGNOSTICS_NAME} and run.cfg) "
                                               f"or its {DIAGNOSTICS_NAME}"),))


def run(args):
    out = check_output(args.output) if args.output else None
    d = read_diagnostics(args.run)
    out = out or check_output(Path(d.path).parent / "energy.png")
    setup_matplotlib()
    import matplotlib.pyplot as plt
    fig, info = plot(d, title=args.title)
    try:
        fig.savefig(out, dpi=args.dpi)
    finally:
        plt.close(fig)
    t = d["t"]
    worst = float(np.max(info["residual"]))
    print(f"wrote {out}: {d.n_rows} rows, t = {t[0]:g} .. {t[-1]:g}, {d.law} law; "
          f"max |budget residual| {worst:.3g}")
