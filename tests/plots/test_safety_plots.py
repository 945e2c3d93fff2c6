"""The safety filter's figures (issue 23, item 7): the smallest-h panel of the separation
command against numpy's h_ij at the run's rows, and the safety_map heat map of a gamma x
alpha sweep against its sweep.csv.

Runs made here with $APFSIM (one process): configs/safety/antipodal_swap_filter.cfg for
3 s, and configs/safety/sweep_gamma_alpha.sweep's two axes cut to 2 x 2 values over it."""

from __future__ import annotations

import csv
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import CONFIGS, assert_image, read_dat

from apfsim_plot import safety_map, separation
from apfsim_plot.__main__ import main
from apfsim_plot.reader import open_run

ALPHA, RADIUS = 4.0, 0.3     # antipodal_swap_filter.cfg's limit and bodies (D_s = 0.6)
SHORT = ["simulation.t_end=3.0", "simulation.steps=600", "simulation.output_every=10"]


def _apfsim(apfsim, *args):
    done = subprocess.run([str(apfsim), "-q", "--overwrite", *args], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done


@pytest.fixture(scope="module")
def swap(apfsim_tool, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("safety") / "swap"
    sets = [a for s in SHORT for a in ("--set", s)]
    _apfsim(apfsim_tool, "-o", str(out), *sets, str(CONFIGS / "safety" / "antipodal_swap_filter.cfg"))
    return out


def numpy_h(q, v, rng=2.0):
    """The smallest h_ij = sqrt(2 A (|dp| - D_s)) + dp . dv / |dp| over pairs within range."""
    best = math.inf
    for i in range(len(q)):
        for j in range(len(q)):
            dp, dv = q[i] - q[j], v[i] - v[j]
            d = float(np.hypot(*dp))
            if i != j and d < rng:
                gap = d - 2 * RADIUS
                root = math.copysign(math.sqrt(2 * 2 * ALPHA * abs(gap)), gap)
                best = min(best, root + float(dp @ dv) / d)
    return best


def test_separation_h_panel(swap, tmp_path):
    names = [f"R{k}" for k in range(8)]
    data = [read_dat(swap / f"Robot{n}.dat") for n in names]          # t x vx y vy
    q = np.stack([d[:, [1, 3]] for d in data], axis=1)
    v = np.stack([d[:, [2, 4]] for d in data], axis=1)
    table = np.loadtxt(swap / "safety.dat", comments="#", ndmin=2)
    assert table.shape[0] == q.shape[0], "one safety.dat row per output row"
    with open_run(swap) as r:
        fig, info = separation.plot(r)
    gids = {a.get_gid() for ax in fig.axes for a in ax.get_children()}
    assert "min_h" in gids and "h_zero" in gids
    np.testing.assert_array_equal(info["safety"]["min_h"], table[:, 1])
    assert math.isinf(table[0, 1]), "no stage before the first row"
    # row k's smallest h is over the stages since row k - 1, whose state starts the next step:
    # at most numpy's h there (to rounding), and >= 0 (no infeasible stage: the certificate)
    for k in range(1, len(table)):
        h_prev = numpy_h(q[k - 1], v[k - 1])
        if math.isfinite(h_prev):
            assert table[k, 1] <= h_prev + 1e-9 * (1 + abs(h_prev)), (k, table[k, 1], h_prev)
            # and near the rows' own h: h moves little over a row's 10 steps (0.05 s)
            h_next = numpy_h(q[k], v[k])
            assert table[k, 1] >= min(h_prev, h_next) - 0.05, (k, table[k, 1], h_prev, h_next)
    assert np.all(table[1:, 1] >= 0) and table[-1, 4] == 0
    out = tmp_path / "separation.png"
    assert main(["separation", str(swap), "-o", str(out)]) == 0
    assert_image(out)


@pytest.fixture(scope="module")
def small_sweep(apfsim_tool, tmp_path_factory) -> Path:
    directory = tmp_path_factory.mktemp("safety")
    sweep_file = directory / "small.sweep"
    sweep_file.write_text(
        'sweep = { axes = ( { key = "control.safety.gamma"; values = [1.0, 10.0]; },\n'
        '                   { key = "control.max_acceleration"; values = [2.0, 16.0]; } );\n'
        '          combine = "product"; };\n')
    out = directory / "sweep"
    sets = [a for s in ("simulation.t_end=6.0", "simulation.steps=1200") for a in ("--set", s)]
    _apfsim(apfsim_tool, "--sweep", str(sweep_file), "-o", str(out), *sets,
            str(CONFIGS / "safety" / "antipodal_swap_filter.cfg"))
    return out


def test_safety_map(small_sweep, tmp_path):
    with (small_sweep / "sweep.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    fig, info = safety_map.plot(safety_map.Sweep(small_sweep))
    gamma, alpha = [1.0, 10.0], [2.0, 16.0]
    number = lambda text: float(text) if text != "" else math.nan  # noqa: E731  (empty: none)
    for row in rows:
        c, r = gamma.index(float(row["control.safety.gamma"])), alpha.index(float(row["control.max_acceleration"]))
        for column in ("min_robot_separation", "safety_infeasible_stages"):
            drawn, table = info["cells"][column][r, c], number(row[column])
            assert drawn == table or (math.isnan(drawn) and math.isnan(table)), (column, drawn, table)
    feasible = [number(x["min_robot_separation"]) for x in rows if float(x["safety_infeasible_stages"]) == 0]
    feasible = [s for s in feasible if not math.isnan(s)]
    assert info["guarantee"] == all(s >= 0 for s in feasible) and len(feasible) > 0
    infeasible = sum(float(x["safety_infeasible_stages"]) > 0 for x in rows)
    hatched = [a for ax in fig.axes for a in ax.patches if (a.get_gid() or "").endswith(":hatched")]
    assert len(hatched) == 2 * infeasible
    out = tmp_path / "map.png"
    assert main(["safety_map", str(small_sweep), "-o", str(out)]) == 0
    assert_image(out)
