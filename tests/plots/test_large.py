"""Large runs (1000+ robots) stay fast: paths are one collection, formations outlined."""

from __future__ import annotations

import time

import numpy as np
import pytest

from conftest import CONFIGS, assert_image, run_script, write_run_dir

N_ROBOTS = 1200
N_ROWS = 401


@pytest.fixture(scope="module")
def big_run(tmp_path_factory):
    """A synthetic 1200-robot run in apfsim's format, in case 2's workspace."""
    rng = np.random.default_rng(4)
    names = [f"R{i:04d}" for i in range(N_ROBOTS)]
    p0 = np.column_stack([rng.uniform(-3.5, -1.5, N_ROBOTS), rng.uniform(-4.0, -2.6, N_ROBOTS)])
    t = np.linspace(0.0, 8.0, N_ROWS)
    s = (t / 8.0)[:, None]
    q = np.empty((N_ROWS, N_ROBOTS, 2))
    q[..., 0] = p0[:, 0] + 5.0 * s + 0.1 * np.sin(3 * t[:, None] + np.arange(N_ROBOTS))
    q[..., 1] = p0[:, 1] + 5.5 * s ** 2
    head = (CONFIGS / "case2_navigation.cfg").read_text().split("robots =")[0]
    head = head.replace("rest_length = 1.0", 'rest_length = "initial"')
    robots = ",\n".join(f'  {{ name = "{n}"; position = [{x!r}, {y!r}]; }}'
                        for n, (x, y) in zip(names, p0.tolist()))
    cfg = head + f"robots = (\n{robots} );\n"
    return write_run_dir(tmp_path_factory.mktemp("big") / "run", cfg, names, t, q,
                         config="big.cfg")


def test_read_big_run(big_run):
    import apfsim_io as aio
    t0 = time.perf_counter()
    run = aio.read_run(big_run)
    assert time.perf_counter() - t0 < 60
    assert run.q.shape == (N_ROWS, N_ROBOTS, 2)
    assert run.params.n_edges == N_ROBOTS * (N_ROBOTS - 1) // 2


def test_trajectories_of_a_big_run(big_run, tmp_path):
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    import apfsim_io as aio
    import plot_trajectories
    run = aio.read_run(big_run)
    fig, info = plot_trajectories.plot(run, grid=60)
    try:
        assert info["polygon"] == "hull"        # 719400 edges per snapshot: outlines
        paths = [c for ax in fig.axes for c in ax.collections if c.get_gid() == "paths"]
        assert len(paths) == 1 and isinstance(paths[0], LineCollection)
        assert len(paths[0].get_segments()) == N_ROBOTS
    finally:
        plt.close(fig)
    out = tmp_path / "big.png"
    t0 = time.perf_counter()
    done = run_script("plot_trajectories", big_run, "-o", out)
    elapsed = time.perf_counter() - t0
    assert done.returncode == 0, done.stderr
    assert_image(out)
    assert elapsed < 120, f"plot_trajectories took {elapsed:.1f} s for {N_ROBOTS} robots"


def test_formation_of_a_big_run(big_run, tmp_path):
    out = tmp_path / "big_formation.png"
    t0 = time.perf_counter()
    done = run_script("plot_formation", big_run, "-o", out)
    elapsed = time.perf_counter() - t0
    assert done.returncode == 0, done.stderr
    assert_image(out)
    assert elapsed < 120, f"plot_formation took {elapsed:.1f} s for {N_ROBOTS} robots"
