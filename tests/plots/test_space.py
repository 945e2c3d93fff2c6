"""apfsim_plot on 3-D runs (issue 24, item 1: simulation.dimension = 3, docs/model.md
"3-D"): the reader's positions in R^3 against the data files read here and the grid
layout's formula; trajectories, animate and compare on 3-D axes (the obstacle and
workspace spheres, the target, equal aspect, the paths' z); formation and separation with
|.| in R^3; the potential on a plane (--slice) against phi computed here from its
formula, the balls cut as discs; the energy command refused with a message.

Runs made here with $APFSIM (one process each): configs/3d/case2_tetrahedron.cfg (text and
HDF5, and kappa 2 for compare) and a 3 x 4 x 3 grid with robots.layers (text and HDF5)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import CONFIGS, assert_image, read_cfg, run_command

from apfsim_plot import animate, compare, formation, model, potential, separation, trajectories
from apfsim_plot.reader import open_run

TETRA = CONFIGS / "3d" / "case2_tetrahedron.cfg"
GRID = dict(rows=3, cols=4, layers=3, spacing=1.0, origin=(-1.0, 0.5, 0.25))
GRID_CFG = """simulation: {{ dimension = 3; t_end = 1.0; steps = 500; output_every = 10;
              stability = "ignore"; diagnostics = false; }};
potential: {{ type = "quadratic"; target = [1.0, 1.0, 2.0]; }};
control: {{ law = "gradient"; gain = 2.0; damping = 1.0; }};
formation: {{ stiffness = 20.0; damping = 0.5; edges = {{ type = "radius"; radius = 1.5; }};
             rest_length = "initial"; }};
robots = {{ layout = "grid"; rows = {rows}; cols = {cols}; layers = {layers}; spacing = {spacing};
           origin = [{origin[0]}, {origin[1]}, {origin[2]}]; velocity = [0.0, 0.0, 0.5]; }};
"""


def _run(apfsim, config, out, *sets):
    args = [str(apfsim), "-q", "--overwrite", "-o", str(out), "--set", "simulation.output_every=100"]
    for s in sets:
        args += ["--set", s]
    done = subprocess.run(args + [str(config)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return out


@pytest.fixture(scope="module")
def runs(apfsim_tool, tmp_path_factory) -> dict:
    base = tmp_path_factory.mktemp("space")
    grid_cfg = base / "grid3d.cfg"
    grid_cfg.write_text(GRID_CFG.format(**GRID))
    return dict(
        tet=_run(apfsim_tool, TETRA, base / "tet"),
        tet_h5=_run(apfsim_tool, TETRA, base / "tet_h5", 'simulation.output_format="hdf5"'),
        tet_k2=_run(apfsim_tool, TETRA, base / "tet_k2", "potential.kappa=2.0"),
        grid=_run(apfsim_tool, grid_cfg, base / "grid", "simulation.output_every=10"),
        grid_h5=_run(apfsim_tool, grid_cfg, base / "grid_h5", "simulation.output_every=10",
                     'simulation.output_format="hdf5"'),
    )


def files_q(run_dir: Path, names) -> tuple[np.ndarray, np.ndarray]:
    """t and positions (T, N, 3) from Robot<name>.dat (columns t x vx y vy z vz), here."""
    data = []
    for n in names:
        path = run_dir / f"Robot{n}.dat"
        header = [ln for ln in path.read_text().splitlines() if ln.startswith("#")]
        assert "# columns: t x vx y vy z vz" in header
        data.append(np.loadtxt(path, comments="#", ndmin=2))
    return data[0][:, 0], np.stack([d[:, [1, 3, 5]] for d in data], axis=1)


def tetra_names():
    return ["A", "B", "C", "D"]


def grid_start() -> tuple[list[str], np.ndarray]:
    """The layout's robots (docs/model.md: robot k = (layer rows + row) cols + col at
    origin + (col, row, layer) spacing, named r<k>)."""
    names, pos = [], []
    for layer in range(GRID["layers"]):
        for row in range(GRID["rows"]):
            for col in range(GRID["cols"]):
                k = (layer * GRID["rows"] + row) * GRID["cols"] + col
                names.append(f"r{k}")
                pos.append(np.array(GRID["origin"]) + GRID["spacing"] * np.array([col, row, layer]))
    return names, np.array(pos)


def by_gid(ax, gid):
    found = [a for a in ax.get_children() if a.get_gid() == gid]
    assert len(found) == 1, f"{gid}: {len(found)} artists"
    return found[0]


def gids(ax):
    return {a.get_gid() for a in ax.get_children() if a.get_gid()}


def points3d(artist) -> np.ndarray:
    """The vertices (K, 3) of a 3-D artist: a surface's polygons (Poly3DCollection: its
    faces, matplotlib >= 3.10, or its homogeneous vertices before), a wireframe's or a
    path's lines (Line3DCollection)."""
    if hasattr(artist, "_faces"):
        pts = np.asarray(artist._faces, dtype=float).reshape(-1, 3)
    elif hasattr(artist, "_vec"):
        pts = np.asarray(artist._vec[:3], dtype=float).T
    else:
        pts = np.concatenate([np.asarray(s, dtype=float) for s in artist._segments3d])
    return pts[np.all(np.isfinite(pts), axis=1)]


def sphere_radii(artist, centre) -> np.ndarray:
    """Distances of a sphere artist's vertices from centre."""
    pts = points3d(artist)
    assert len(pts) >= 100
    return np.linalg.norm(pts - np.asarray(centre), axis=1)


# ---------------------------------------------------------------------------------------
# The reader
# ---------------------------------------------------------------------------------------

def test_reader_text_and_hdf5_positions_in_r3(runs):
    t, q = files_q(runs["tet"], tetra_names())
    cfg = read_cfg(runs["tet"] / "run.cfg")
    want0 = np.array([r["position"] for r in cfg["robots"]], dtype=float)
    assert want0.shape == (4, 3) and np.ptp(q[..., 2]) > 1.0      # the run moves in z
    for key in ("tet", "tet_h5"):
        with open_run(runs[key]) as run:
            assert run.dimension == 3 and run.format == ("hdf5" if key == "tet_h5" else "text")
            assert run.q.shape == (len(t), 4, 3) and run.v.shape == (len(t), 4, 3)
            np.testing.assert_array_equal(run.t, t)
            np.testing.assert_array_equal(run.q, q)
            np.testing.assert_array_equal(run.q[0], want0)
            np.testing.assert_array_equal(run.params.positions, want0)
            np.testing.assert_array_equal(run.params.target, [2.5, 2.5, 1.0])
            assert [tuple(o.center) for o in run.params.obstacles] == [(0.0, 0.0, 0.0)]
            assert run.params.workspace.radius == 5.2
            # rest lengths "initial": |.| in R^3 (a regular tetrahedron of edge 1)
            np.testing.assert_allclose(run.params.rest_lengths, 1.0, rtol=1e-12)
            # blocks of rows read lazily, and any robots, give the same numbers
            got = np.concatenate([b for _, b in run.iter_rows(budget=60)])
            np.testing.assert_array_equal(got, q)
            np.testing.assert_array_equal(run.positions([3, 1], [2, 0]), q[[3, 1]][:, [2, 0]])


def test_reader_grid_layers(runs):
    names, start = grid_start()
    for key in ("grid", "grid_h5"):
        with open_run(runs[key]) as run:
            assert run.dimension == 3 and run.names == names
            np.testing.assert_allclose(run.position(0), start, rtol=0, atol=1e-15)
            np.testing.assert_allclose(run.velocities([0])[0], np.tile([0.0, 0.0, 0.5], (36, 1)))
            # the radius edges in R^3, from the start: every pair closer than 1.5
            d = np.linalg.norm(start[:, None] - start[None], axis=2)
            want = {(i, j) for i in range(36) for j in range(i + 1, 36) if d[i, j] < 1.5}
            assert {tuple(sorted(e)) for e in run.params.edges.tolist()} == want
    _, q = files_q(runs["grid"], names)
    with open_run(runs["grid_h5"]) as run:
        np.testing.assert_array_equal(run.q, q)


def test_reader_refuses_mixed_dimensions(runs, run_dir, tmp_path):
    """A 3-D run's data file beside a 2-D run.cfg is refused, naming the file."""
    import shutil
    mixed = tmp_path / "mixed"
    shutil.copytree(run_dir, mixed)
    names = [p.name for p in mixed.glob("Robot*.dat")]
    robot_line = next(ln for ln in (mixed / names[0]).read_text().splitlines()
                      if ln.startswith("# robot:"))
    text = (runs["tet"] / "RobotA.dat").read_text().replace("# robot: A (index 0 of 4)", robot_line)
    (mixed / names[0]).write_text(text)
    done = run_command("trajectories", mixed, "-o", tmp_path / "x.png")
    assert done.returncode == 1
    assert names[0] in done.stderr and "3-D" in done.stderr and "dimension = 2" in done.stderr


# ---------------------------------------------------------------------------------------
# trajectories, animate, compare: 3-D axes
# ---------------------------------------------------------------------------------------

def test_trajectories_3d(runs, tmp_path):
    _, q = files_q(runs["tet"], tetra_names())
    with open_run(runs["tet"]) as run:
        fig, info = trajectories.plot(run)
    ax = fig.axes[0]
    assert ax.name == "3d" and len(fig.axes) == 1
    assert {"paths", "start", "end", "target", "formation", "obstacle:0", "workspace"} <= gids(ax)
    paths = by_gid(ax, "paths")
    assert len(paths._segments3d) == 4
    for i in range(4):                                 # each path, z too, at the rows drawn
        np.testing.assert_array_equal(np.asarray(paths._segments3d[i]), q[info["rows"], i])
    np.testing.assert_array_equal(np.column_stack(by_gid(ax, "start")._offsets3d), q[0])
    np.testing.assert_array_equal(np.column_stack(by_gid(ax, "end")._offsets3d), q[-1])
    np.testing.assert_array_equal(np.column_stack(by_gid(ax, "target")._offsets3d), [[2.5, 2.5, 1.0]])
    # the formation: 6 edges at each snapshot row, at the files' positions
    seg = np.asarray(by_gid(ax, "formation")._segments3d)
    assert seg.shape == (6 * len(info["snapshot_rows"]), 2, 3)
    np.testing.assert_array_equal(seg[:6, 0], q[info["snapshot_rows"][0]][[0, 0, 0, 1, 1, 2]])
    # the spheres: the obstacle (radius 1.5 at 0) and the workspace (5.2 at 0)
    np.testing.assert_allclose(sphere_radii(by_gid(ax, "obstacle:0"), [0, 0, 0]), 1.5, rtol=1e-12)
    np.testing.assert_allclose(sphere_radii(by_gid(ax, "workspace"), [0, 0, 0]), 5.2, rtol=1e-12)
    # equal aspect: a cube, drawn as a cube
    spans = [np.diff(lim)[0] for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    np.testing.assert_allclose(spans, spans[0], rtol=1e-12)
    box = np.asarray(ax.get_box_aspect())
    np.testing.assert_allclose(box / box[0], 1.0, rtol=1e-12)
    done = run_command("trajectories", runs["tet_h5"], "-o", tmp_path / "t.png")
    assert done.returncode == 0, done.stderr
    assert_image(tmp_path / "t.png")


def test_trajectories_3d_grid_no_obstacles(runs):
    names, _ = grid_start()
    _, q = files_q(runs["grid"], names)
    with open_run(runs["grid"]) as run:
        fig, info = trajectories.plot(run, polygon="hull")
    ax = fig.axes[0]
    assert ax.name == "3d"
    assert not any(g.startswith("obstacle") or g == "workspace" for g in gids(ax))
    assert len(by_gid(ax, "paths")._segments3d) == 36
    np.testing.assert_array_equal(np.column_stack(by_gid(ax, "end")._offsets3d), q[-1])
    # the outline: the convex hulls' edges at the snapshots (scipy's Qhull, computed here)
    from scipy.spatial import ConvexHull

    def hull_edges(p):
        return {tuple(sorted(e)) for t in ConvexHull(p).simplices
                for e in ((t[0], t[1]), (t[1], t[2]), (t[0], t[2]))}
    seg = np.asarray(by_gid(ax, "formation")._segments3d)
    assert len(seg) == sum(len(hull_edges(q[r])) for r in info["snapshot_rows"]) > 0
    last = hull_edges(q[info["snapshot_rows"][-1]])
    want = {tuple(map(tuple, q[info["snapshot_rows"][-1]][list(e)])) for e in last}
    assert {tuple(map(tuple, s_)) for s_ in seg[-len(last):]} == want


def test_animate_3d(runs, tmp_path):
    _, q = files_q(runs["tet"], tetra_names())
    with open_run(runs["tet"]) as run:
        fig, info = animate.animate(run, fps=5, speed=4)
        ax = info["artists"][0].axes
        assert ax.name == "3d" and info["redraw"]
        assert {"obstacle:0", "workspace", "target", "robots", "trails", "formation"} <= gids(ax)
        for k in (0, len(info["rows"]) // 2, len(info["rows"]) - 1):
            trails, formation_lc, dots, label = info["update"](k)
            r = info["rows"][k]
            np.testing.assert_array_equal(np.column_stack(dots._offsets3d), q[r])
            assert np.asarray(formation_lc._segments3d).shape == (6, 2, 3)
            np.testing.assert_array_equal(np.asarray(trails._segments3d[3])[-1], q[r, 3])
            assert label.get_text().split("=")[1].strip() == f"{run.t[r]:.3f}"
        frames = list(animate.render_frames(fig, info))
        assert len(frames) == len(info["rows"]) and not np.array_equal(frames[0], frames[-1])
    done = run_command("animate", runs["tet_h5"], "-o", tmp_path / "a.gif", "--fps", "5",
                       "--speed", "4")
    assert done.returncode == 0, done.stderr
    from PIL import Image
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == len(info["rows"])
    assert f"({len(info['rows'])} frames)" in done.stdout


def test_compare_3d(runs, run_dir, tmp_path):
    _, qa = files_q(runs["tet"], tetra_names())
    _, qb = files_q(runs["tet_k2"], tetra_names())
    with open_run(runs["tet"]) as a, open_run(runs["tet_k2"]) as b:
        fig, info = compare.plot(a, b)
    ax3 = [ax for ax in fig.axes if ax.name == "3d"]
    assert len(ax3) == 1 and len(fig.axes) == 2
    ax = ax3[0]
    assert {"paths_a", "paths_b", "end_b", "obstacle:0", "workspace", "target"} <= gids(ax)
    np.testing.assert_array_equal(np.asarray(by_gid(ax, "paths_b")._segments3d[2]),
                                  qb[info["rows_b"], 2])
    want = np.linalg.norm(qa - qb, axis=2)                      # |q_A - q_B| in R^3
    np.testing.assert_allclose(info["diff"], want, rtol=1e-13, atol=1e-15)
    assert want.max() > 0.1 and not np.allclose(want, np.linalg.norm((qa - qb)[..., :2], axis=2))
    lines = [ln for ln in fig.axes[1].get_lines() if (ln.get_gid() or "").startswith("difference:")]
    assert len(lines) == 4
    done = run_command("compare", runs["tet"], run_dir, "-o", tmp_path / "c.png")
    assert done.returncode == 1 and "3-D run" in done.stderr and "2-D run" in done.stderr


# ---------------------------------------------------------------------------------------
# formation, separation: |.| in R^3
# ---------------------------------------------------------------------------------------

def test_formation_3d(runs, tmp_path):
    _, q = files_q(runs["tet"], tetra_names())
    with open_run(runs["tet"]) as run:
        s = formation.formation_series(run, max_points=0)
        fig, _ = formation.plot(run)
    edges = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    want_err = np.stack([np.linalg.norm(q[:, i] - q[:, j], axis=1) - 1.0 for i, j in edges], axis=1)
    np.testing.assert_allclose(s["edge_error"], want_err, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(s["distance"], np.linalg.norm(q - [2.5, 2.5, 1.0], axis=2), rtol=1e-13)
    r = np.linalg.norm(q, axis=2)
    np.testing.assert_allclose(s["clearance_obstacles"], (r - 1.5).min(axis=1), rtol=1e-13)
    np.testing.assert_allclose(s["clearance_workspace"], (5.2 - r).min(axis=1), rtol=1e-13)
    lines = [ln.get_gid() for ax in fig.axes for ln in ax.get_lines() if ln.get_gid()]
    assert sum(g.startswith("edge_error:") for g in lines) == 6
    assert sum(g.startswith("distance:") for g in lines) == 4
    assert {"clearance:obstacles", "clearance:workspace"} <= set(lines)
    done = run_command("formation", runs["tet_h5"], "-o", tmp_path / "f.png")
    assert done.returncode == 0, done.stderr
    assert_image(tmp_path / "f.png")


def test_separation_3d(runs):
    names, _ = grid_start()
    _, q = files_q(runs["grid"], names)
    d = np.linalg.norm(q[:, :, None] - q[:, None], axis=3)
    d[:, np.arange(36), np.arange(36)] = np.inf
    with open_run(runs["grid"]) as run:
        s = separation.separation_series(run)                  # 36 robots: the k-d tree path
    np.testing.assert_allclose(s["min"], d.min(axis=(1, 2)), rtol=1e-13)
    with open_run(runs["tet"]) as run:
        s = separation.separation_series(run)                  # 4 robots: every pair
    _, qt = files_q(runs["tet"], tetra_names())
    dt = np.linalg.norm(qt[:, :, None] - qt[:, None], axis=3)
    dt[:, np.arange(4), np.arange(4)] = np.inf
    np.testing.assert_allclose(s["min"], dt.min(axis=(1, 2)), rtol=1e-13)


# ---------------------------------------------------------------------------------------
# potential: a plane of R^3
# ---------------------------------------------------------------------------------------

def phi_here(x, y, z, kappa=1.6):
    """case2_tetrahedron's navigation function, from its formula (no logarithms)."""
    gamma = (x - 2.5) ** 2 + (y - 2.5) ** 2 + (z - 1.0) ** 2
    b0 = 5.2 ** 2 - (x * x + y * y + z * z)
    b1 = x * x + y * y + z * z - 1.5 ** 2
    with np.errstate(invalid="ignore"):
        val = gamma / (gamma ** kappa + b0 * b1) ** (1.0 / kappa)
    return np.where((b0 > 0) & (b1 > 0), val, np.nan)


@pytest.mark.parametrize("plane, axis, value", [(None, 2, 1.0), ("z=-0.75", 2, -0.75),
                                                 ("x=0.5", 0, 0.5), ("y=-1", 1, -1.0)])
def test_potential_slice(runs, plane, axis, value):
    with open_run(runs["tet"]) as run:
        fig, info = potential.plot(run.params, run, grid=61, surface_grid=21, plane=plane)
    assert info["axis"] == axis and info["value"] == value
    u, v = info["axes"]
    xyz = [None, None, None]
    xyz[u], xyz[v], xyz[axis] = info["X"], info["Y"], np.full_like(info["X"], value)
    want = phi_here(*xyz)
    assert np.array_equal(np.isnan(info["Z"]), np.isnan(want))
    np.testing.assert_allclose(info["Z"][np.isfinite(want)], want[np.isfinite(want)], rtol=1e-12)
    ax3, ax2 = fig.axes[0], fig.axes[1]
    assert ax3.name == "3d" and ax2.name != "3d"
    assert {"slice", "obstacle:0", "workspace", "target"} <= gids(ax3)
    plane_pts = points3d(by_gid(ax3, "slice"))
    assert len(plane_pts) >= 4 * 20 * 20
    np.testing.assert_allclose(plane_pts[:, axis], value, rtol=0, atol=1e-12)   # the plane
    # the balls cut as discs: radius sqrt(rho^2 - d^2), here d = value (centres at 0)
    cut = {p.get_gid(): p for p in ax2.patches}
    assert set(cut) == {"cut:workspace", "cut:obstacle:0"}
    np.testing.assert_allclose(cut["cut:obstacle:0"].get_radius(), np.sqrt(1.5 ** 2 - value ** 2))
    np.testing.assert_allclose(cut["cut:workspace"].get_radius(), np.sqrt(5.2 ** 2 - value ** 2))
    names = "xyz"
    assert f"{names[axis]} = {value:g}" in fig._suptitle.get_text()


def test_potential_slice_misses_obstacle_and_cli(runs, run_dir, apfsim_tool, tmp_path):
    with open_run(runs["tet"]) as run:
        _, info = potential.plot(run.params, run, grid=21, surface_grid=11, plane="z=2")
    assert [d[0] for d in info["discs"]] == ["workspace"]          # the plane misses the ball
    done = run_command("potential", TETRA, "--slice", "x=0.5", "-o", tmp_path / "p.png",
                       "--apfsim", apfsim_tool)
    assert done.returncode == 0, done.stderr
    assert_image(tmp_path / "p.png")
    for bad, msg in (("w=1", "AXIS=VALUE"), ("z=abc", "not a number"), ("z=9", "outside")):
        done = run_command("potential", runs["tet"], "--slice", bad, "-o", tmp_path / "q.png")
        assert done.returncode == 1 and msg in done.stderr and "Traceback" not in done.stderr
    done = run_command("potential", run_dir, "--slice", "z=0", "-o", tmp_path / "r.png")
    assert done.returncode == 1 and "2-D run" in done.stderr


def test_energy_without_diagnostics_in_3d(runs, tmp_path):
    # the 3-D energy budget's figure: tests/space/check_space_analysis.py; a run without it
    done = run_command("energy", runs["tet"], "-o", tmp_path / "e.png")
    assert done.returncode == 1 and "simulation.diagnostics = false" in done.stderr
    assert not (tmp_path / "e.png").exists()
