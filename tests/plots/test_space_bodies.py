"""Bodies and robot-robot contact in the 3-D figures (issues 23 and 24): trajectories and
animate draw each robot with a body as a sphere of its radius (one surface a robot, at the
last row / the frame's row), the entries into contact as red crosses, summary.json's
deepest overlap as a diamond at its pair's midpoint; beyond scene3d.MAX_BODY_SPHERES
robots, points. Every figure's numbers come from the data files and run.cfg read here
(numpy, libconf), not from apfsim_plot's reader. formation's clearances are the bodies'
(|q - c| - rho - r); every command runs on the 3-D runs with bodies (exit 0); a negative
body radius in run.cfg is refused with a message.

Runs made here with $APFSIM (one process): tests/plots/contact3d.cfg (6 robots, 5 with
bodies, contact "count": 9 entries into contact), the same in HDF5 and with contact "stop"
(exit 1 at the first contact, its files up to there)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, assert_image, copy_run, read_cfg, run_command

from apfsim_plot import animate, formation, scene3d, trajectories
from apfsim_plot.reader import open_run

CONFIG = ROOT / "tests" / "plots" / "contact3d.cfg"
COMMANDS = ("trajectories", "formation", "animate", "separation", "energy", "potential", "compare")


def _run(apfsim, out, *sets, expect=0):
    args = [str(apfsim), "-q", "--overwrite", "-o", str(out)]
    for s in sets:
        args += ["--set", s]
    done = subprocess.run(args + [str(CONFIG)], capture_output=True, text=True, timeout=300)
    assert done.returncode == expect, done.stderr
    return out


@pytest.fixture(scope="module")
def runs(apfsim_tool, tmp_path_factory) -> dict:
    base = tmp_path_factory.mktemp("space_bodies")
    return dict(count=_run(apfsim_tool, base / "count"),
                h5=_run(apfsim_tool, base / "h5", 'simulation.output_format="hdf5"'),
                stop=_run(apfsim_tool, base / "stop", 'simulation.contact="stop"', expect=1))


def files(run_dir: Path):
    """t (T,), positions (T, N, 3), radii (N,) and names from Robot<name>.dat and run.cfg."""
    cfg = read_cfg(run_dir / "run.cfg")
    names = [r["name"] for r in cfg["robots"]]
    radii = np.array([float(r.get("body_radius", 0.0)) for r in cfg["robots"]])
    data = [np.loadtxt(run_dir / f"Robot{n}.dat", comments="#", ndmin=2) for n in names]
    return data[0][:, 0], np.stack([d[:, [1, 3, 5]] for d in data], axis=1), radii, cfg


def brute_contacts(q: np.ndarray, radii: np.ndarray):
    """Entries into contact over the rows (pair, row, midpoint) by loops over pairs: a
    point (r = 0) inside a body is in contact too (docs/model.md)."""
    entries, before = [], set()
    for k in range(len(q)):
        now = set()
        for i in range(q.shape[1]):
            for j in range(i + 1, q.shape[1]):
                if np.sqrt(np.sum((q[k, i] - q[k, j]) ** 2)) < radii[i] + radii[j]:
                    now.add((i, j))
        entries += [((i, j), k, 0.5 * (q[k, i] + q[k, j])) for (i, j) in sorted(now - before)]
        before = now
    return entries


def spheres(ax) -> dict:
    return {int(c.get_gid().split(":")[1]): c for c in ax.collections
            if (c.get_gid() or "").startswith("body:")}


def assert_sphere(coll, centre, radius):
    """Every vertex of the surface at distance radius from centre, the mesh spanning the
    sphere (pole to pole in z)."""
    v = np.asarray(coll._faces, dtype=float).reshape(-1, 3)   # the polygons' vertices (P, V, 3)
    assert len(v) > 20
    d = np.sqrt(np.sum((v - centre) ** 2, axis=1))
    assert np.max(np.abs(d - radius)) < 1e-12, (np.max(np.abs(d - radius)), centre, radius)
    assert abs(v[:, 2].max() - v[:, 2].min() - 2.0 * radius) < 1e-12


def by_gid(ax, gid):
    found = [c for c in ax.collections if c.get_gid() == gid]
    assert len(found) <= 1
    return found[0] if found else None


def scatter_points(coll) -> np.ndarray:
    return np.stack([np.asarray(a, dtype=float) for a in coll._offsets3d], axis=1)


@pytest.mark.parametrize("kind", ["count", "h5"])
def test_trajectories_spheres_at_the_end(runs, kind):
    t, q, radii, _ = files(runs["count"])
    with open_run(runs[kind]) as run:
        fig, info = trajectories.plot(run)
    ax = fig.axes[0]
    drawn = spheres(ax)
    assert sorted(drawn) == list(np.flatnonzero(radii > 0)) == [0, 1, 2, 3, 4]   # not "p"
    for i, coll in drawn.items():
        assert_sphere(coll, q[-1, i], radii[i])
    assert by_gid(ax, "bodies") is None                       # spheres, not points
    assert "5 bodies as spheres, 9 contacts" in ax.get_title()
    labels = [tx.get_text() for tx in fig.legends[0].get_texts()]
    assert "body, sphere to scale (r = 0.25 .. 0.35)" in labels
    assert "robot-robot contact (9)" in labels


def test_trajectories_contacts_and_summary_pair(runs):
    t, q, radii, _ = files(runs["count"])
    summary = json.loads((runs["count"] / "summary.json").read_text())["robot_contact"]
    entries = brute_contacts(q, radii)
    assert len(entries) == summary["contacts"] == 9          # output_every = 1: every step
    with open_run(runs["count"]) as run:
        fig, info = trajectories.plot(run)
    ax = fig.axes[0]
    marks = scatter_points(by_gid(ax, "contacts"))
    assert np.allclose(marks, [e[2] for e in entries], rtol=0, atol=1e-12)
    # the deepest overlap of summary.json: its pair's midpoint at its t, a segment between
    m = summary["min_separation"]
    i, j = m["robot_indices"]
    row = int(np.flatnonzero(np.isclose(t, m["t"], rtol=0, atol=1e-9))[0])
    diamond = scatter_points(by_gid(ax, "summary_contact"))
    assert diamond.shape == (1, 3)
    assert np.max(np.abs(diamond[0] - 0.5 * (q[row, i] + q[row, j]))) < 1e-12
    seg = np.asarray(by_gid(ax, "summary_pair")._segments3d, dtype=float)
    assert np.max(np.abs(seg - np.stack([q[row, i], q[row, j]])[None])) < 1e-12
    assert info["summary_contact"]["pair"] == (i, j) and info["summary_contact"]["row"] == row
    assert np.sqrt(np.sum((q[row, i] - q[row, j]) ** 2)) - radii[i] - radii[j] == \
        pytest.approx(m["min"], abs=1e-9)
    labels = [tx.get_text() for tx in fig.legends[0].get_texts()]
    assert any(s.startswith(f"deepest: {m['robots'][0]}-{m['robots'][1]}") for s in labels)


def test_animation_moves_spheres_and_marks_contacts(runs):
    t, q, radii, _ = files(runs["count"])
    with open_run(runs["count"]) as run:
        fig, info = animate.animate(run, max_frames=40)
        ax = fig.axes[0]
        seen = 0
        for k in range(len(info["rows"])):
            info["update"](k)
            r = int(info["rows"][k])
            drawn = spheres(ax)
            assert sorted(drawn) == [0, 1, 2, 3, 4]
            for i, coll in drawn.items():
                assert_sphere(coll, q[r, i], radii[i])
            now = [(i, j) for i in range(6) for j in range(i + 1, 6)
                   if np.sqrt(np.sum((q[r, i] - q[r, j]) ** 2)) < radii[i] + radii[j]]
            marks = scatter_points(info["touching"])
            assert np.allclose(marks.reshape(-1, 3), [0.5 * (q[r, i] + q[r, j]) for i, j in now]
                               or np.zeros((0, 3)), rtol=0, atol=1e-12)
            seen += len(now)
    assert seen > 0                                            # some frame shows a contact
    assert "5 bodies as spheres" in ax.get_title()


def test_points_beyond_the_sphere_count(runs, monkeypatch):
    monkeypatch.setattr(scene3d, "MAX_BODY_SPHERES", 3)
    t, q, radii, _ = files(runs["count"])
    with open_run(runs["count"]) as run:
        fig, info = trajectories.plot(run)
    ax = fig.axes[0]
    assert spheres(ax) == {}
    pts = scatter_points(by_gid(ax, "bodies"))
    assert np.max(np.abs(pts - q[-1, :5])) < 1e-12
    assert "5 bodies as points" in ax.get_title()


def test_formation_clearance_is_the_bodies(runs):
    t, q, radii, cfg = files(runs["count"])
    ob = cfg["potential"]["obstacles"][0]
    ws = cfg["potential"]["workspace"]
    ref_o = np.min(np.sqrt(np.sum((q - np.array(ob["center"])) ** 2, axis=2)) - ob["radius"] - radii,
                   axis=1)
    ref_w = np.min(ws["radius"] - np.sqrt(np.sum((q - np.array(ws["center"])) ** 2, axis=2)) - radii,
                   axis=1)
    with open_run(runs["count"]) as run:
        s = formation.formation_series(run)
    assert np.array_equal(s["t"], t)
    assert np.max(np.abs(s["clearance_obstacles"] - ref_o)) < 1e-12
    assert np.max(np.abs(s["clearance_workspace"] - ref_w)) < 1e-12
    # diagnostics.dat's columns (apfsim's own, at every output row) agree to its digits
    diag = np.loadtxt(runs["count"] / "diagnostics.dat", comments="#", ndmin=2)
    assert np.allclose(diag[:, 5], ref_o, rtol=0, atol=1e-8)
    assert np.allclose(diag[:, 6], ref_w, rtol=0, atol=1e-8)


@pytest.mark.parametrize("which", ["count", "h5", "stop"])
@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_on_3d_bodies(runs, which, command, tmp_path):
    out = tmp_path / ("out.gif" if command == "animate" else "out.png")
    args = [runs[which], runs["count"]] if command == "compare" else [runs[which]]
    extra = ["--max-frames", "4"] if command == "animate" else []
    done = run_command(command, *args, "-o", out, *extra)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    assert_image(out)


def test_negative_body_radius_refused(runs, tmp_path):
    bad = copy_run(runs["count"], tmp_path / "bad")
    cfg = (bad / "run.cfg").read_text()
    assert cfg.count("body_radius = 0.35") == 1
    (bad / "run.cfg").write_text(cfg.replace("body_radius = 0.35", "body_radius = -0.35"))
    for command in ("trajectories", "animate"):
        out = tmp_path / ("out.gif" if command == "animate" else "out.png")
        done = run_command(command, bad, "-o", out)
        assert done.returncode == 1, (done.stdout, done.stderr)
        line = done.stderr.strip()
        assert "Traceback" not in line and len(line.splitlines()) == 1
        assert "robots[3].body_radius must be a finite number >= 0" in line and "-0.35" in line
        assert not out.exists()
