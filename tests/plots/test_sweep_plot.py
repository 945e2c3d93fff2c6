"""apfsim_plot sweep (issue 16): the figure of a 1-axis, a 2-axis and a start.offset sweep.

The sweeps are written here in the documented layout (docs/output.md, "sweep.csv" and
"sweep.json"), with outcomes chosen so that every kind of figure has failures to draw; the
run.cfg is case 2 resolved by apfsim --check (its obstacle and workspace are the scene).
What is drawn is checked through the info the plot returns and the artists' gids."""

from __future__ import annotations

import csv
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from apfsim_plot import sweep as sweep_plot
from apfsim_plot.__main__ import main

ROOT = Path(__file__).resolve().parents[2]
TAIL = ["status", "reason", "steps", "t", "final_distance", "arrived", "t_arrival",
        "max_formation_error", "min_obstacle_clearance", "min_workspace_clearance", "min_robot_separation",
        "saturated_stages",
        "wall_s"]


def _run_cfg(directory: Path, config="configs/case2_navigation.cfg"):
    apfsim = os.environ.get("APFSIM")
    if not apfsim:
        if os.environ.get("APFSIM_PLOTS_STRICT") == "1":
            pytest.fail("APFSIM is not set")
        pytest.skip("APFSIM is not set")
    done = subprocess.run([apfsim, "--check", str(ROOT / config)],
                          capture_output=True, text=True, check=True)
    (directory / "run.cfg").write_text(done.stdout)


def _columns(key):
    """a varied key's columns: a number's one, a pair's two, a 3-D vector's three"""
    width = {"pair": 2, "triple": 3}.get(key.get("kind"), 1)
    return [key["key"]] if width == 1 else [f"{key['key']}[{c}]" for c in range(width)]


def write_sweep(directory: Path, axes, random, rows, config="configs/case2_navigation.cfg"):
    """rows: (values..., status, final_distance, arrived) per member."""
    directory.mkdir(parents=True, exist_ok=True)
    _run_cfg(directory, config)
    varied = []
    for a in axes + random:
        varied += _columns(a)
    with (directory / "sweep.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["member"] + varied + TAIL)
        for k, row in enumerate(rows):
            values, (status, distance, arrived) = row[:len(varied)], row[len(varied):]
            done = status == "completed"
            w.writerow([k, *values, status, "completed" if done else f"robot A: {status}, at t = 1",
                        16000 if done else 900, 8 if done else 0.45, distance,
                        "true" if arrived else "false", 3.5 if arrived else "", 7.7e-4,
                        0.9, 0.6, "", 0, 0.03])
    counts = {s: sum(1 for r in rows if r[len(varied)] == s) for s in sweep_plot.STATUSES}
    info = {"config": "configs/case2_navigation.cfg", "members": len(rows),
            "members_done": len(rows), "counts": counts,
            "resolved": {"combine": "product", "samples": 1, "seed": 1, "keep": "none",
                         "arrival_radius": 0.05, "axes": axes, "random": random}}
    (directory / "sweep.json").write_text(json.dumps(info))
    return directory


def _png(path: Path):
    assert path.is_file() and path.stat().st_size > 5000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_one_axis(tmp_path):
    kappa = [1.0, 1.5, 2.0, 3.0, 4.0]
    axes = [{"key": "potential.kappa", "kind": "number", "spacing": "list", "values": kappa}]
    outcomes = [("collision", 2.0, False), ("completed", 0.9, False), ("completed", 0.04, True),
                ("completed", 0.03, True), ("left_workspace", 4.0, False)]
    d = write_sweep(tmp_path / "one", axes, [], [(k, *o) for k, o in zip(kappa, outcomes)])
    assert main(["sweep", str(d)]) == 0
    _png(d / "sweep.png")
    sw = sweep_plot.Sweep(d)
    fig, info = sweep_plot.plot(sw)
    assert info["mode"] == "line"
    assert info["axes"][-1].get_xlabel() == "potential.kappa"
    assert [a.get_ylabel() for a in info["axes"]][0] == "final distance"
    assert info["failures"] == 2
    gids = {c.get_gid() for a in info["axes"] for c in a.collections}
    assert {"final_distance:collision", "final_distance:left_workspace"} <= gids
    assert info["counts"] == {"completed": 3, "collision": 1, "left_workspace": 1}


def test_two_axes_heatmap(tmp_path):
    kappa, gain = [1.0, 2.0, 4.0], [2.0, 5.0]
    axes = [{"key": "potential.kappa", "kind": "number", "spacing": "log", "values": kappa},
            {"key": "control.gain", "kind": "number", "spacing": "list", "values": gain}]
    rows, statuses = [], iter(["collision", "completed", "completed", "non_finite", "completed",
                               "completed"])
    for k in kappa:
        for g in gain:
            s = next(statuses)
            rows.append((k, g, s, 0.02 * k * g, s == "completed" and k > 1))
    d = write_sweep(tmp_path / "two", axes, [], rows)
    out = tmp_path / "map.svg"
    assert main(["sweep", str(d), "-o", str(out), "--metric", "final_distance"]) == 0
    assert out.is_file() and b"<svg" in out.read_bytes()[:500]
    fig, info = sweep_plot.plot(sweep_plot.Sweep(d))
    ax = info["axes"][0]
    assert info["mode"] == "heatmap"
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("control.gain", "potential.kappa")
    assert info["failures"] == 2 and info["failure_statuses"] == ["collision", "non_finite"]
    meshes = {c.get_gid(): c for c in ax.collections}
    assert "failures" in meshes and "metric" in meshes
    # the metric's cells: the completed ones, with their own values
    metric = np.ma.masked_invalid(meshes["metric"].get_array()).compressed()
    assert sorted(np.round(metric, 6)) == sorted([0.1, 0.08, 0.16, 0.4])
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert legend[:2] == ["collision", "non finite"]


def test_start_offset_map(tmp_path):
    rng = np.random.default_rng(3)
    offsets = rng.uniform(-4.5, 4.5, size=(60, 2))
    random = [{"key": "start.offset", "kind": "pair", "lower": [-4.5, -4.5], "upper": [4.5, 4.5]}]
    rows = []
    for k, (dx, dy) in enumerate(offsets):
        status = ("invalid", "collision", "completed", "left_workspace")[k % 4]
        rows.append((dx, dy, status, 0.01, status == "completed" and k % 8 == 2))
    d = write_sweep(tmp_path / "start", [], random, rows)
    assert main(["sweep", str(d)]) == 0
    _png(d / "sweep.png")
    fig, info = sweep_plot.plot(sweep_plot.Sweep(d))
    ax = info["axes"][0]
    assert info["mode"] == "start" and info["scene"]
    assert ax.get_xlabel() == "x of the starting centroid"
    assert set(info["outcomes"]) == {"arrived", "completed", "invalid", "collision", "left_workspace"}
    assert info["failures"] == 45
    # the points are the base centroid (case 2's triangle) moved by the offsets
    centroid = np.array([[-2.0, -4.0], [-2.0, -3.0], [-2.866025, -3.5]]).mean(axis=0)
    drawn = np.concatenate([c.get_offsets() for c in ax.collections
                            if str(c.get_gid()).startswith("outcome:")])
    assert np.allclose(np.sort(drawn[:, 0]), np.sort(centroid[0] + offsets[:, 0]))
    # the obstacle and the workspace are drawn
    assert len(ax.patches) == 2


def test_start_offset_map_3d(tmp_path):
    """a 3-D base (configs/3d/case2_tetrahedron.cfg): the starting centroids in R^3 on 3-D
    axes, among the obstacle ball and the workspace sphere, the target a star"""
    rng = np.random.default_rng(4)
    offsets = rng.uniform(-3.0, 3.0, size=(40, 3))
    random = [{"key": "start.offset", "kind": "triple", "lower": [-3.0] * 3, "upper": [3.0] * 3}]
    rows = []
    for k, offset in enumerate(offsets):
        status = ("invalid", "completed")[k % 2]
        rows.append((*offset, status, 0.01, status == "completed" and k % 4 == 1))
    d = write_sweep(tmp_path / "start3d", [], random, rows, config="configs/3d/case2_tetrahedron.cfg")
    assert main(["sweep", str(d)]) == 0
    _png(d / "sweep.png")
    fig, info = sweep_plot.plot(sweep_plot.Sweep(d))
    ax = info["axes"][0]
    assert info["mode"] == "start" and info["scene"] and ax.name == "3d"
    assert set(info["outcomes"]) == {"arrived", "completed", "invalid"} and info["failures"] == 20
    corners = np.array([[-2.5, -4.0, -1.0], [-1.5, -4.0, -1.0], [-2.0, -3.1339745962155614, -1.0],
                        [-2.0, -3.7113248654051871, -0.18350341907227397]])
    points = corners.mean(axis=0) + offsets
    drawn = np.concatenate([np.column_stack(c._offsets3d) for c in ax.collections
                            if str(c.get_gid()).startswith("outcome:")])
    for axis in range(3):
        assert np.allclose(np.sort(drawn[:, axis]), np.sort(points[:, axis]))
    gids = {str(a.get_gid()) for a in ax.collections}
    assert {"obstacle:0", "workspace", "target"} <= gids


def test_not_a_sweep(tmp_path, capsys):
    assert main(["sweep", str(tmp_path)]) == 1
    assert "sweep.csv: no such file" in capsys.readouterr().err
