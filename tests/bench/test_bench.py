"""The benchmark scripts' logic, against independent computations (no timings)."""
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial import cKDTree

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import bench_lammps  # noqa: E402
import bench_scale  # noqa: E402
import bench_scaling  # noqa: E402

TODAY = """apfsim configs/case2_navigation.cfg: 3 robots on 3 ranks, rk4, stage coupling, h = 0.0005
  steps            16000 to t = 8 in 0.624 s (25652 steps/s, 39 us per robot-step)
  final centroid   (2.985458231, 1.786963308), distance to target 0.862607
  exchanges        64001 state gathers per rank
  time per rank    min / avg / max: total 0.624 / 0.624 / 0.624 s, steps 0.598 / 0.599 / 0.602 s, checks 0.001 / 0.001 / 0.001 s, output 0.020 / 0.022 / 0.023 s
"""

EXPECTED = """apfsim g.cfg: 1000000 robots on 2 ranks, rk4, stage coupling, h = 0.01
  setup            4.25 s (parse, generate, graph, partition, allocate)
  steps            25 to t = 0.25 in 3.300 s (7.6 steps/s, 0.26 us per robot-step, 30.3 M robot-stages/s)
  exchange         neighbor: ghosts per rank min / avg / max 1,002 / 1002.5 / 1,003 (2005 in all), 1 neighbour ranks
  bytes sent       per rank per step min / avg / max 128256 / 128320.0 / 128384
  timers                  calls        min        avg        max   (seconds per rank)
    total                     1     3.3000     3.3000     3.3000
    exchange                100     0.1000     0.2000     0.3000
  output           none (simulation.output_format), out/run.cfg
"""


def test_summary_today():
    r = bench_scale.parse_summary(TODAY)
    assert (r["robots"], r["ranks"], r["steps"], r["loop_s"]) == (3, 3, 16000, 0.624)
    assert r["ghosts"] is None and r["bytes_per_step"] is None and r["setup_s"] is None
    assert r["timers"]["steps"] == {"calls": None, "min": 0.598, "avg": 0.599, "max": 0.602}


def test_summary_expected():
    r = bench_scale.parse_summary(EXPECTED)
    assert (r["robots"], r["ranks"], r["steps"], r["t_end"], r["loop_s"]) == (1000000, 2, 25, 0.25, 3.3)
    assert r["ghosts"] == [1002, 1002.5, 1003]
    assert r["bytes_per_step"] == [128256, 128320, 128384]
    assert r["neighbors"] == [1, 1, 1]
    assert r["exchange"] == "neighbor" and r["setup_s"] == 4.25
    assert r["timers"]["exchange"] == {"calls": 100, "min": 0.1, "avg": 0.2, "max": 0.3}
    r = bench_scale.parse_summary(EXPECTED.replace(
        "neighbor: ghosts per rank min / avg / max 1,002 / 1002.5 / 1,003 (2005 in all), 1 neighbour ranks",
        "allgather: every rank holds all 1000000 robots"))
    assert r["exchange"] == "allgather" and r["ghosts"] is None and r["bytes_per_step"][0] == 128256


def test_summary_missing():
    with pytest.raises(ValueError):
        bench_scale.parse_summary("apfsim: error: something\n")


def _kdtree_pairs(points, radius):
    pairs = cKDTree(points).query_pairs(radius - 1e-12, output_type="ndarray")
    pairs = np.sort(pairs, axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


@pytest.mark.parametrize("rows,cols,spacing,radius", [(7, 5, 1.0, 1.5), (1, 9, 1.0, 1.5), (6, 6, 0.5, 1.2),
                                                       (4, 11, 1.0, 2.3)])
def test_radius_edges_match_kdtree(rows, cols, spacing, radius):
    points = bench_lammps.grid_positions(rows, cols, spacing)
    mine = bench_lammps.grid_edges(rows, cols, spacing, "radius", radius)
    assert np.array_equal(mine, _kdtree_pairs(points, radius))


@pytest.mark.parametrize("diagonal", ["ne", "nw"])
def test_delaunay_grid_is_a_triangulation(diagonal):
    rows, cols = 5, 8
    pairs = bench_lammps.grid_edges(rows, cols, 1.0, "delaunay", diagonal=diagonal)
    # a triangulation of a convex point set: E = 3 V - 3 - hull points
    hull = 2 * (rows + cols) - 4
    assert len(pairs) == 3 * rows * cols - 3 - hull
    assert bench_lammps.diagonal_of(pairs, cols)[diagonal] == (rows - 1) * (cols - 1)
    # every edge has length 1 or sqrt(2), each cell has exactly one diagonal
    p = bench_lammps.grid_positions(rows, cols, 1.0)
    length = np.hypot(*(p[pairs[:, 1]] - p[pairs[:, 0]]).T)
    assert np.all(np.isclose(length, 1.0) | np.isclose(length, math.sqrt(2)))


def test_edges_dat_roundtrip(tmp_path):
    pairs = bench_lammps.grid_edges(4, 6, 1.0, "delaunay", diagonal="nw")
    path = tmp_path / "edges.dat"
    with open(path, "w") as f:
        f.write("# name_i name_j rest_length\n")
        for i, j in pairs[::-1]:
            f.write(f"r{j} r{i} 1.0\n")
    assert np.array_equal(bench_lammps.read_edges_dat(str(path)), pairs)


def _brute_census(rows, cols, ranks, radius):
    owner, _ = bench_scaling.hilbert_owner(rows, cols, ranks)
    pts = bench_lammps.grid_positions(rows, cols, 1.0)
    n = len(pts)
    ghosts = [set() for _ in range(ranks)]
    links = [set() for _ in range(ranks)]
    for i in range(n):
        for j in range(n):
            if i != j and owner[i] != owner[j] and np.hypot(*(pts[i] - pts[j])) < radius:
                ghosts[owner[i]].add(j)
                links[owner[i]].add(owner[j])
    sent = [0] * ranks
    for r in range(ranks):
        for j in ghosts[r]:
            sent[owner[j]] += 1
    return [len(g) for g in ghosts], [len(s) for s in links], sent


@pytest.mark.parametrize("rows,cols,ranks", [(7, 9, 4), (8, 8, 3), (1, 12, 5), (5, 13, 7)])
def test_hilbert_census_brute_force(rows, cols, ranks):
    c = bench_scaling.census(rows, cols, ranks)
    ghosts, links, sent = _brute_census(rows, cols, ranks, 1.5)
    assert list(c["ghosts"]) == ghosts and list(c["neighbours"]) == links and list(c["sent"]) == sent
    assert list(c["bytes_per_step"]) == [4 * 32 * s for s in sent]
    assert sum(c["n_local"]) == rows * cols and max(c["n_local"]) - min(c["n_local"]) <= 1


@pytest.mark.parametrize("order", [1, 2, 4])
def test_hilbert_curve_is_continuous(order):
    side = 1 << order
    x, y = np.meshgrid(np.arange(side), np.arange(side))
    key = bench_scaling.hilbert_key(x.ravel(), y.ravel(), order)
    assert sorted(key) == list(range(side * side))
    o = np.argsort(key)
    assert np.all(np.abs(np.diff(x.ravel()[o])) + np.abs(np.diff(y.ravel()[o])) == 1)


def test_model_arithmetic():
    m = bench_scaling.model(1e8, 1024, 2e7, 1.5e-6, 12.5e9, 4.0, 8)
    n = 1e8 / 1024
    stage = n / 2e7 + 8 * 1.5e-6 + 4.0 * math.sqrt(n) * 32 / 12.5e9
    assert math.isclose(m["step_s"], 4 * stage + 10 * 1.5e-6)
    assert math.isclose(m["efficiency"], 4 * n / 2e7 / m["step_s"])


@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) not installed")
@pytest.mark.parametrize("edges", ["radius", "delaunay"])
def test_lammps_runs_the_data_file(tmp_path, edges):
    script, n_bonds, _ = bench_lammps.prepare(str(tmp_path), 6, 7, edges=edges, steps=20)
    r = bench_lammps.run(script, 1)
    assert (r["atoms"], r["steps"], r["procs"]) == (42, 20, 1)
    assert n_bonds == len(bench_lammps.grid_edges(6, 7, 1.0, edges))
    # LAMMPS read every bond of the file
    out = subprocess.run(["lmp", "-in", os.path.basename(script), "-log", "none", "-nocite"],
                         cwd=tmp_path, capture_output=True, text=True, env={**os.environ, **bench_lammps.MPI_ENV})
    assert f"{n_bonds} bonds" in out.stdout
