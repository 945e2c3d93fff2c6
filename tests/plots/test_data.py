"""The data the commands plot equals the data in the run's files, for either format.

The text files are read here independently of apfsim_plot (read_dat, libconf), and the
figures' own artists are inspected: the LineCollections, scatters and lines they draw.
Each test runs on the text run and on the same numbers in an HDF5 file (h5_dir).
"""

from __future__ import annotations

import libconf
import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from apfsim_plot import animate, compare, formation, trajectories  # noqa: E402
from apfsim_plot.reader import open_run  # noqa: E402
from conftest import read_dat, robot_names, write_run_dir  # noqa: E402


@pytest.fixture(scope="module")
def files(run_dir):
    """{name: rows} straight from the Robot<name>.dat files, in run.cfg's order."""
    return {n: read_dat(run_dir / f"Robot{n}.dat") for n in robot_names(run_dir)}


@pytest.fixture(scope="module", params=["text", "hdf5"])
def run(request, run_dir, h5_dir):
    r = open_run(run_dir if request.param == "text" else h5_dir)
    assert r.format == request.param
    yield r
    r.close()


def artist(fig, gid):
    found = [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == gid]
    assert len(found) == 1, f"expected one artist {gid!r}, found {len(found)}"
    return found[0]


def lines(fig, prefix):
    return {ln.get_gid(): ln for ax in fig.axes for ln in ax.get_lines()
            if (ln.get_gid() or "").startswith(prefix)}


def test_read_run_equals_files(run, files):
    assert run.names == list(files)
    n = min(len(d) for d in files.values())
    for i, (name, d) in enumerate(files.items()):
        assert np.array_equal(run.t, d[:n, 0])
        assert np.array_equal(run.q[:, i, 0], d[:n, 1])
        assert np.array_equal(run.v[:, i, 0], d[:n, 2])
        assert np.array_equal(run.q[:, i, 1], d[:n, 3])
        assert np.array_equal(run.v[:, i, 1], d[:n, 4])


def test_params_from_run_cfg(run, run_dir):
    with open(run_dir / "run.cfg") as fh:
        cfg = libconf.load(fh)
    p = run.params
    assert p.potential == cfg["potential"]["type"]
    assert np.array_equal(p.target, cfg["potential"]["target"])
    assert [o.radius for o in p.obstacles] == [o["radius"] for o in cfg["potential"]["obstacles"]]
    n = len(cfg["robots"])
    if cfg["formation"]["edges"] == "complete":
        expect = [(i, j) for i in range(n) for j in range(i + 1, n)]
        assert [tuple(e) for e in p.edges] == expect


@pytest.mark.parametrize("max_points", [0, 500])
def test_trajectory_paths_equal_files(run, files, max_points):
    fig, info = trajectories.plot(run, max_points=max_points, grid=60)
    try:
        segs = artist(fig, "paths").get_segments()
        rows = info["rows"]
        assert rows[0] == 0 and rows[-1] == len(run.t) - 1
        if max_points == 0:
            assert len(rows) == len(run.t)
        else:
            assert len(rows) <= max_points
        assert len(segs) == len(files)
        for seg, d in zip(segs, files.values()):
            assert np.array_equal(seg[:, 0], d[rows, 1])
            assert np.array_equal(seg[:, 1], d[rows, 3])
        start = artist(fig, "start").get_offsets()
        end = artist(fig, "end").get_offsets()
        last = len(run.t) - 1
        for i, d in enumerate(files.values()):
            assert np.array_equal(start[i], d[0, [1, 3]])
            assert np.array_equal(end[i], d[last, [1, 3]])
    finally:
        plt.close(fig)


def test_formation_polygons_equal_files(run, files):
    every = float(run.t[-1] - run.t[0]) / 4
    fig, info = trajectories.plot(run, every=every, polygon="edges", grid=60)
    try:
        segs = np.asarray(artist(fig, "formation").get_segments())
        q = np.stack([d[:, [1, 3]] for d in files.values()], axis=1)
        edges = run.params.edges
        snaps = info["snapshot_rows"]
        assert snaps[0] == 0 and snaps[-1] == len(run.t) - 1 and len(snaps) >= 5
        # Each snapshot at (or just after) t0 + k * every.
        for k, r in enumerate(snaps[:-1]):
            assert run.t[r] >= run.t[0] + k * every - 1e-9 * every
        expect = np.concatenate([np.stack([q[r, edges[:, 0]], q[r, edges[:, 1]]], axis=1)
                                 for r in snaps])
        assert np.array_equal(segs, expect)
    finally:
        plt.close(fig)


def test_formation_series_equal_files(run, run_dir, files):
    with open(run_dir / "run.cfg") as fh:
        cfg = libconf.load(fh)
    fig, s = formation.plot(run, max_points=0)
    try:
        q = np.stack([d[:, [1, 3]] for d in files.values()], axis=1)
        t = next(iter(files.values()))[:, 0]
        edges = run.params.edges
        rest = cfg["formation"]["rest_length"]
        r = q[:, edges[:, 0]] - q[:, edges[:, 1]]
        length = np.hypot(r[..., 0], r[..., 1])
        d = rest if not isinstance(rest, str) else length[0]
        err = length - d
        drawn = lines(fig, "edge_error:")
        assert len(drawn) == len(edges)
        for k in range(len(edges)):
            ln = drawn[f"edge_error:{k}"]
            y = np.asarray(ln.get_ydata())
            want = np.abs(err[:, k]) if ln.axes.get_yscale() == "log" else err[:, k]
            assert np.array_equal(np.asarray(ln.get_xdata()), t)
            np.testing.assert_allclose(y, want, rtol=0, atol=1e-13)
        target = np.asarray(cfg["potential"]["target"], dtype=float)
        dist = np.hypot(q[..., 0] - target[0], q[..., 1] - target[1])
        for i in range(q.shape[1]):
            y = np.asarray(lines(fig, "distance:")[f"distance:{i}"].get_ydata())
            np.testing.assert_allclose(y, dist[:, i], rtol=1e-15, atol=1e-15)
        obs = cfg["potential"].get("obstacles", ())
        if obs:
            gap = np.min([np.hypot(q[..., 0] - o["center"][0], q[..., 1] - o["center"][1])
                          - o["radius"] for o in obs], axis=0).min(axis=1)
            y = np.asarray(lines(fig, "clearance:")["clearance:obstacles"].get_ydata())
            np.testing.assert_allclose(y, gap, rtol=0, atol=1e-13)
    finally:
        plt.close(fig)


def test_animation_frames_equal_files(run, files):
    fig, info = animate.animate(run, fps=10, speed=0.25, grid=40)
    try:
        rows = info["rows"]
        assert rows[0] == 0 and rows[-1] == len(run.t) - 1
        dt = 0.25 / 10
        for k in (0, len(rows) // 2, len(rows) - 1):
            trails, formation, dots, label = info["update"](k)
            r = rows[k]
            want = np.array([d[r, [1, 3]] for d in files.values()])
            assert np.array_equal(np.asarray(dots.get_offsets()), want)
            assert f"{run.t[r]:.3f}" in label.get_text()
            for seg, d in zip(trails.get_segments(), files.values()):
                assert np.array_equal(seg[-1], d[r, [1, 3]])
            if k < len(rows) - 1:   # frame k shows the last row at or before t0 + k dt
                assert run.t[r] <= run.t[0] + k * dt + 1e-12
                assert r + 1 >= len(run.t) or run.t[r + 1] > run.t[0] + k * dt - 1e-12
    finally:
        plt.close(fig)


def test_compare_same_run_is_zero(run, run_dir, files):
    fig, info = compare.plot(run, open_run(run_dir), max_points=0, grid=40)
    try:
        assert info["interpolated"] is None
        assert np.all(info["diff"] == 0)
        for gid in ("paths_a", "paths_b"):
            for seg, d in zip(artist(fig, gid).get_segments(), files.values()):
                assert np.array_equal(seg[:, 0], d[:, 1])
                assert np.array_equal(seg[:, 1], d[:, 3])
    finally:
        plt.close(fig)


def test_compare_interpolates_on_common_times(run, run_dir_b, tmp_path):
    b = open_run(run_dir_b)
    # A thinned copy of run B (every third row, last kept), so that the two runs have
    # different output times and one of them is interpolated onto the other's.
    keep = np.unique(np.append(np.arange(0, len(b.t), 3), len(b.t) - 1))
    cfg = (run_dir_b / "run.cfg").read_text()
    thin = open_run(write_run_dir(tmp_path / "thin", cfg, b.names, b.t[keep],
                                      b.q[keep], b.v[keep]))
    diff = compare.position_difference(run, thin)
    lo, hi = max(run.t[0], thin.t[0]), min(run.t[-1], thin.t[-1])
    ta = run.t[(run.t >= lo) & (run.t <= hi)]
    tb = thin.t[(thin.t >= lo) & (thin.t <= hi)]
    # The common times are those of the run with fewer rows in the overlap.
    which = "A" if len(tb) < len(ta) else "B"
    assert diff["interpolated"] == which
    t = tb if which == "A" else ta
    assert np.array_equal(diff["t"], t)
    for m, name in enumerate(diff["names"]):
        i, j = run.names.index(name), thin.names.index(name)
        if which == "A":
            qa = np.column_stack([np.interp(t, run.t, run.q[:, i, c]) for c in (0, 1)])
            qb = thin.q[np.isin(thin.t, t), j]
        else:
            qa = run.q[np.isin(run.t, t), i]
            qb = np.column_stack([np.interp(t, thin.t, thin.q[:, j, c]) for c in (0, 1)])
        np.testing.assert_allclose(diff["diff"][:, m], np.hypot(*(qa - qb).T), rtol=0,
                                   atol=1e-14)
