"""Large text runs (1000+ robots) plot: paths are one collection, formations outlined,
edge errors summarized (over the rows and the edges the budget allows, checked against
the files read independently). Nothing here is timed: ctest's TIMEOUT is the guard."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import (CONFIGS, assert_image, read_cfg, read_dat, resolved_config, run_command,
                      write_run_dir)

N_ROBOTS = 1200
N_ROWS = 201           # above the 100 rows a formation series of 719400 edges keeps


@pytest.fixture(scope="module")
def big_run(tmp_path_factory, apfsim_tool):
    """A synthetic 1200-robot run in apfsim's text format, in case 2's workspace."""
    rng = np.random.default_rng(4)
    names = [f"R{i:04d}" for i in range(N_ROBOTS)]
    p0 = np.column_stack([rng.uniform(-3.2, -1.5, N_ROBOTS), rng.uniform(-3.8, -2.6, N_ROBOTS)])
    t = np.linspace(0.0, 8.0, N_ROWS)
    s = (t / 8.0)[:, None]
    q = np.empty((N_ROWS, N_ROBOTS, 2))
    q[..., 0] = p0[:, 0] + 5.0 * s + 0.1 * np.sin(3 * t[:, None] + np.arange(N_ROBOTS))
    q[..., 1] = p0[:, 1] + 5.5 * s ** 2
    head = (CONFIGS / "case2_navigation.cfg").read_text().split("robots =")[0]
    head = head.replace("rest_length = 1.0", 'rest_length = "initial"')
    robots = ",\n".join(f'  {{ name = "{n}"; position = [{x!r}, {y!r}]; }}'
                        for n, (x, y) in zip(names, p0.tolist()))
    base = tmp_path_factory.mktemp("big")
    cfg = resolved_config(apfsim_tool, head + f"robots = (\n{robots} );\n", base, "big.cfg")
    return write_run_dir(base / "run", cfg, names, t, q, config="big.cfg")


@pytest.fixture(scope="module")
def opened(big_run):
    """big_run read once for the tests that look at the reader's arrays (the commands,
    run_command, read it themselves)."""
    from apfsim_plot.reader import open_run
    with open_run(big_run) as run:
        yield run


def test_read_big_run(opened):
    run = opened
    assert run.q.shape == (N_ROWS, N_ROBOTS, 2)
    assert run.params.n_edges == N_ROBOTS * (N_ROBOTS - 1) // 2


def test_trajectories_of_a_big_run(big_run, opened, tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    from apfsim_plot import trajectories
    run = opened
    fig, info = trajectories.plot(run, grid=60, max_paths=0)
    try:
        assert info["polygon"] == "hull"        # 719400 edges per snapshot: outlines
        paths = [c for ax in fig.axes for c in ax.collections if c.get_gid() == "paths"]
        assert len(paths) == 1 and isinstance(paths[0], LineCollection)
        assert len(paths[0].get_segments()) == N_ROBOTS
    finally:
        plt.close(fig)
    # Fewer paths drawn than robots: every k-th robot's, all robots' ends.
    fig, info = trajectories.plot(run, grid=60, max_paths=500)
    try:
        assert np.array_equal(info["robots"], np.arange(0, N_ROBOTS, 3))
        segs = [c for ax in fig.axes for c in ax.collections if c.get_gid() == "paths"][0]
        for seg, i in zip(segs.get_segments(), info["robots"]):
            assert np.array_equal(seg, run.q[info["rows"], i])
        end = [c for ax in fig.axes for c in ax.collections if c.get_gid() == "end"][0]
        assert np.array_equal(end.get_offsets(), run.q[-1])
    finally:
        plt.close(fig)
    out = tmp_path / "big.png"
    done = run_command("trajectories", big_run, "-o", out)
    assert done.returncode == 0, done.stderr
    assert_image(out)


def test_formation_of_a_big_run(big_run, tmp_path):
    out = tmp_path / "big_formation.png"
    done = run_command("formation", big_run, "-o", out)
    assert done.returncode == 0, done.stderr
    assert_image(out)


def test_formation_series_of_a_big_run(big_run, opened):
    """719400 edges: the edge errors are summarized (max, RMS, min over edges) over at
    most EDGE_BUDGET / E output times, the first and the last kept; the last row's
    figures against pdist of the files' positions and run.cfg's start ("initial" rest
    lengths)."""
    from scipy.spatial.distance import pdist

    from apfsim_plot import formation
    n_edges = N_ROBOTS * (N_ROBOTS - 1) // 2
    cap = max(100, formation.EDGE_BUDGET // n_edges)
    s = formation.formation_series(opened)
    assert s["edge_error"] is None and s["distance"] is None
    rows = s["rows"]
    assert rows[0] == 0 and rows[-1] == N_ROWS - 1 and len(rows) == min(cap, N_ROWS)
    assert np.all(np.diff(rows) > 0)
    cfg = read_cfg(big_run / "run.cfg")
    names = [r["name"] for r in cfg["robots"]]
    start = np.array([r["position"] for r in cfg["robots"]], dtype=float)
    last = np.array([read_dat(big_run / f"Robot{name}.dat")[-1, [1, 3]] for name in names])
    e = pdist(last) - pdist(start)
    assert len(e) == n_edges
    assert s["t"][-1] == read_dat(big_run / f"Robot{names[0]}.dat")[-1, 0]
    stats = s["edge_stats"]
    for got, want in ((stats["max"][-1], np.abs(e).max()),
                      (stats["rms"][-1], np.sqrt(np.mean(e * e))), (stats["min"][-1], e.min())):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    assert np.all(np.isfinite(stats["max"]))
