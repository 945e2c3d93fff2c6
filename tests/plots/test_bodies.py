"""Bodies and robot-robot contact in the figures (issue 23, item 7): the separation
command's series against a brute force over every pair, computed here from the
Robot*.dat files; its figure; bodies drawn to scale in trajectories and animate, and
nothing new for points.

Runs made here with $APFSIM (one process): configs/safety/two_triangles.cfg with
contact "count" and without its filter (6 robots: the all-pairs path), and tests/contact/grid_contract.cfg
(144 robots of radius 0.3 contracting: the k-d tree path)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import CONFIGS, ROOT, assert_image, read_dat, robot_names, run_command

from apfsim_plot import animate, separation, trajectories
from apfsim_plot.reader import open_run


def _run(apfsim, config, out, *sets):
    args = [str(apfsim), "-q", "--overwrite", "-o", str(out)]
    for s in sets:
        args += ["--set", s]
    done = subprocess.run(args + [str(config)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="module")
def triangles(apfsim_tool, tmp_path_factory) -> Path:
    return _run(apfsim_tool, CONFIGS / "safety" / "two_triangles.cfg",
                tmp_path_factory.mktemp("bodies") / "triangles", 'simulation.contact="count"',
                "simulation.output_every=1", "simulation.t_end=3.0", "simulation.steps=600",
                'control.safety.type="none"', 'control.max_acceleration="none"')  # without its filter: contacts


@pytest.fixture(scope="module")
def grid(apfsim_tool, tmp_path_factory) -> Path:
    return _run(apfsim_tool, ROOT / "tests" / "contact" / "grid_contract.cfg",
                tmp_path_factory.mktemp("bodies") / "grid", "simulation.output_every=10")


def brute_force(run_dir: Path, radius: float):
    """t and min over i < j of |q_i - q_j| - 2 radius at every row, by loops over pairs."""
    table = run_dir / "robots.dat"            # a layout's robots (name x y vx vy mass)
    names = ([ln.split()[0] for ln in table.read_text().splitlines() if ln and ln[0] != "#"]
             if table.is_file() else robot_names(run_dir))
    data = [read_dat(run_dir / f"Robot{n}.dat") for n in names]
    t = data[0][:, 0]
    q = np.stack([d[:, [1, 3]] for d in data], axis=1)       # columns t x vx y vy
    best = np.full(len(t), np.inf)
    for i in range(q.shape[1]):
        for j in range(i + 1, q.shape[1]):
            s = np.linalg.norm(q[:, i] - q[:, j], axis=1) - 2.0 * radius
            best = np.minimum(best, s)
    return t, best


@pytest.mark.parametrize("path", ["pairs", "tree"])
def test_separation_equals_brute_force(triangles, path, monkeypatch):
    if path == "tree":
        monkeypatch.setattr(separation, "BRUTE_FORCE_ROBOTS", 0)
    t, ref = brute_force(triangles, 0.15)
    with open_run(triangles) as run:
        assert np.all(run.params.body_radii == 0.15)
        series = separation.separation_series(run)
    assert np.array_equal(series["t"], t)
    assert np.allclose(series["min"], ref, rtol=0, atol=1e-12)
    assert ref.min() < 0 < ref.max()                          # the triangles meet


def test_separation_tree_on_a_grid(grid):
    t, ref = brute_force(grid, 0.3)
    with open_run(grid) as run:
        assert run.n_robots == 144 > separation.BRUTE_FORCE_ROBOTS
        series = separation.separation_series(run)
    assert np.allclose(series["min"], ref, rtol=0, atol=1e-12)
    i, j = series["pair"][-1]
    assert i < j


def test_separation_command(triangles, tmp_path):
    out = tmp_path / "separation.png"
    done = run_command("separation", triangles, "-o", out)
    assert done.returncode == 0, done.stderr
    assert "smallest separation -" in done.stdout
    assert_image(out)
    with open_run(triangles) as run:
        fig, info = separation.plot(run)
    gids = {a.get_gid() for a in fig.axes[0].get_children()}
    assert {"separation", "zero", "summary", "overlap"} <= gids
    # summary.json's smallest separation (every step) is the series' at output_every = 1
    assert info["summary"]["contacts"] > 0
    assert info["summary"]["min_separation"]["min"] == pytest.approx(info["min"].min(), abs=1e-12)


def test_separation_help_names_h():
    done = run_command("separation", "--help")
    assert done.returncode == 0 and "smallest barrier value h" in " ".join(done.stdout.split())
    listed = subprocess.run([sys.executable, "-m", "apfsim_plot", "--help"], capture_output=True,
                            text=True, timeout=120)
    assert listed.returncode == 0 and "separation" in listed.stdout


def _collection(ax, gid):
    found = [c for c in ax.collections if c.get_gid() == gid]
    return found[0] if found else None


def test_trajectories_draw_bodies_and_contacts(triangles):
    with open_run(triangles) as run:
        fig, info = trajectories.plot(run, grid=40)
        end = run.position(run.n_rows - 1)
    ax = fig.axes[0]
    bodies = _collection(ax, "bodies")
    assert bodies is not None
    assert np.allclose(bodies.get_offsets(), end)             # at the end, every robot
    assert np.allclose(bodies._widths, 0.15)                  # half-widths: the radius, data units
    contacts = _collection(ax, "contacts")
    assert contacts is not None and len(info["contacts"]) == len(contacts.get_offsets()) > 0


def test_animation_moves_bodies(triangles):
    with open_run(triangles) as run:
        fig, info = animate.animate(run, max_frames=10, grid=20)
        ax = fig.axes[0]
        bodies = _collection(ax, "bodies")
        k = len(info["rows"]) // 2
        info["update"](k)
        assert np.allclose(bodies.get_offsets(), run.position(int(info["rows"][k])))


def test_points_have_no_bodies(run_dir):
    with open_run(run_dir) as run:
        assert not run.params.has_bodies
        fig, info = trajectories.plot(run, grid=40)
    assert _collection(fig.axes[0], "bodies") is None
    assert _collection(fig.axes[0], "contacts") is None
    assert len(info["contacts"]) == 0
