#!/usr/bin/env python3
"""Spread 3-D swarms (issue 24, parallel; docs/architecture.md, "A swarm spread over the
ranks"), checked against numpy / scipy and against the same swarm made whole, never
against apfsim's own output alone.

    check_space_spread.py ranks --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        a 5 x 4 x 4 grid (80 robots: spread, from 65) with radius-1.5 edges in R^3, rest
        lengths "initial", k_d, a z velocity and start.offset: summary.json says "spread"
        and the ranks hold ghosts, not the whole swarm; robots.dat against the layout's
        formula, edges.dat against scipy's cKDTree pairs in R^3; Robot*.dat, robots.dat
        and edges.dat byte-identical on 1, 2, 3 and 4 ranks and to the same swarm made
        whole (the allgather exchange: every rank holds every robot); HDF5 output on 2
        and 4 ranks: /state equal bit for bit to the text files, /robots and /formation
        the same on both; a start inside an obstacle ball refused by the spread setup with
        the whole swarm's message, exit 1.
    check_space_spread.py restart ...
        the spread grid on 2 ranks with a checkpoint (48 bytes a robot), restarted on 3
        and on 1 rank from files cut back past it: Robot*.dat byte-identical to the whole
        run.
    check_space_spread.py hilbert ... --hilbert-keys EXE
        the 3-D Hilbert key (partition_hilbert_key_3d, printed by EXE) against this
        file's implementation of Skilling's curve ("Programming the Hilbert curve", AIP
        Conf. Proc. 707, 2004) on random points (integer cells and real positions), each
        key decoded back to its cell by the curve's inverse; the reference itself checked
        as a Hilbert curve on a 16^3 cube (every cell once, unit steps).
    check_space_spread.py bench ...
        scripts/bench_lammps.py --dimension 3's lattice: its positions = robots.dat of
        configs/3d/lattice_100k.cfg at 5 x 4 x 4 (spread), its bonds = scipy cKDTree's pairs closer
        than 1.1 = apfsim's edges.dat, and its LAMMPS data file lists them.
Prints one line per check and "check_space_spread MODE: P passed, F failed"; exit 1 on a
failure.
"""
import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from check_harness import ROOT, check, rows, run, same_files, summary_line  # noqa: E402

ROWS, COLS, LAYERS = 4, 5, 4
ORIGIN, OFFSET = (-2.0, -1.5, 0.25), (0.5, 0.0, -0.25)
GRID_CFG = f"""simulation = {{ dimension = 3; t_end = 0.2; steps = 200; output_every = 10; stability = "ignore";
               diagnostics = false; exchange = "neighbor"; output_dir = "out/spread3d"; }};
potential = {{ type = "quadratic"; target = [1.0, 1.0, 2.0]; }};
control = {{ law = "gradient"; gain = 2.0; damping = 1.0; }};
formation = {{ stiffness = 20.0; damping = 0.5; edges = {{ type = "radius"; radius = 1.5; }};
               rest_length = "initial"; }};
robots = {{ layout = "grid"; rows = {ROWS}; cols = {COLS}; layers = {LAYERS}; spacing = 1.0;
           origin = [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]; velocity = [0.0, 0.0, 0.5]; }};
start = {{ offset = [{OFFSET[0]}, {OFFSET[1]}, {OFFSET[2]}]; }};
"""
TABLES = ("robots.dat", "edges.dat")


def grid_cfg(out):
    cfg = Path(out) / "grid.cfg"
    cfg.parent.mkdir(parents=True, exist_ok=True)
    cfg.write_text(GRID_CFG)
    return cfg


def same_tables(a, b):
    return all((Path(a) / t).read_bytes() == (Path(b) / t).read_bytes() for t in TABLES)


def check_spread_ranks(args, cfg, out, n):
    """cfg's n robots on 2, 3 and 4 ranks (spread, with ghosts) and made whole (allgather):
    Robot*.dat, robots.dat and edges.dat byte-identical to those of 1 rank in out / "np1"
    (check_space_spread_layouts.py's layouts too)"""
    for ranks in (2, 3, 4):
        run(args, ranks, cfg, out / f"np{ranks}")
        summary = json.loads((out / f"np{ranks}" / "summary.json").read_text())
        ghosts = summary["exchange"]["ghosts_total"]
        check(f"{ranks} ranks: spread (summary.json), {ghosts} ghosts in all, fewer than the others' robots",
              summary["setup"]["swarm"] == "spread" and 0 < ghosts < (ranks - 1) * n, json.dumps(summary.get("exchange")))
        check(f"{ranks} ranks: Robot*.dat, robots.dat, edges.dat byte-identical to 1 rank",
              same_files(out / "np1", out / f"np{ranks}") and same_tables(out / "np1", out / f"np{ranks}"))
    run(args, 3, cfg, out / "whole", 'simulation.exchange="allgather"')
    summary = json.loads((out / "whole" / "summary.json").read_text())
    check("allgather: the same swarm made whole (summary.json), files byte-identical to the spread one",
          summary["setup"]["swarm"] == "whole" and same_files(out / "np1", out / "whole") and
          same_tables(out / "np1", out / "whole"))


def mode_ranks(args):
    from scipy.spatial import cKDTree
    import h5py
    out = Path(args.out)
    cfg = grid_cfg(out)
    n = ROWS * COLS * LAYERS
    run(args, 1, cfg, out / "np1")
    k = np.arange(n)
    q0 = np.stack([ORIGIN[0] + k % COLS, ORIGIN[1] + (k // COLS) % ROWS, ORIGIN[2] + k // (ROWS * COLS)], axis=1) + OFFSET
    table = (out / "np1" / "robots.dat").read_text().splitlines()[1:]
    got_q0 = np.array([[float(x) for x in line.split()[1:4]] for line in table])
    check("robots.dat: r<k> at origin + (col, row, layer) spacing + start.offset",
          [line.split()[0] for line in table] == [f"r{i}" for i in k] and np.array_equal(got_q0, q0))
    pairs = sorted(cKDTree(q0).query_pairs(1.5))
    edges = [tuple(line.split()[:2]) for line in (out / "np1" / "edges.dat").read_text().splitlines()[1:]]
    rests = np.array([float(line.split()[2]) for line in (out / "np1" / "edges.dat").read_text().splitlines()[1:]])
    check(f"edges.dat = scipy cKDTree's pairs closer than 1.5 in R^3 ({len(pairs)})",
          edges == [(f"r{i}", f"r{j}") for i, j in pairs], f"{len(edges)} vs {len(pairs)}")
    check("rest lengths \"initial\": the pairs' distances in R^3 (1e-15)",
          len(rests) == len(pairs) and np.allclose(rests, [np.linalg.norm(q0[i] - q0[j]) for i, j in pairs],
                                                   rtol=0, atol=1e-15))
    check_spread_ranks(args, cfg, out, n)
    # a start inside an obstacle ball: refused by the spread setup as by the whole swarm's check
    bad = out / "bad.cfg"
    bad.write_text(GRID_CFG.replace('potential = { type = "quadratic"; target = [1.0, 1.0, 2.0]; };',
                                    'potential = { type = "navigation"; target = [3.0, 3.0, 5.0]; workspace = '
                                    '{ center = [0.0, 0.0, 0.0]; radius = 20.0; }; obstacles = ( { center = '
                                    '[0.5, 0.5, 1.0]; radius = 0.25; } ); };'))
    spread_bad = run(args, 3, bad, out / "bad_spread", expect=1)
    whole_bad = run(args, 3, bad, out / "bad_whole", 'simulation.exchange="allgather"', expect=1)
    message = 'robots (generated robot 32): robot "r32" starts at (0.5, 0.5, 1), inside obstacle 1'
    check("a start in an obstacle ball: the spread setup's message is the whole swarm's (robot r32, its line)",
          f"bad.cfg:7: {message}" in spread_bad.stderr and f"bad.cfg:7: {message}" in whole_bad.stderr,
          spread_bad.stderr[-600:] + whole_bad.stderr[-600:])
    datasets = {}
    for ranks in (2, 4):
        run(args, ranks, cfg, out / f"h5_{ranks}", 'simulation.output_format="hdf5"')
        with h5py.File(out / f"h5_{ranks}" / "trajectory.h5", "r") as f:
            datasets[ranks] = {name: f[name][...] for name in ("time", "state", "robots/name", "robots/mass",
                                                               "formation/edges", "formation/rest_length")}
    state, time = datasets[2]["state"], datasets[2]["time"]
    text = all(np.array_equal(np.column_stack([time, state[:, i, :]]), rows(out / "np1" / f"Robotr{i}.dat"))
               for i in range(n))
    check(f"HDF5 on 2 ranks: /state {state.shape} equal bit for bit to the text files of 1 rank",
          state.shape == (len(time), n, 6) and text)
    edges = datasets[2]["formation/edges"]
    check("HDF5 /formation/edges: edges.dat's pairs", edges.tolist() == [list(p) for p in pairs])
    check("HDF5 on 4 ranks: /time, /state, /robots, /formation equal to 2 ranks'",
          all(np.array_equal(datasets[2][name], datasets[4][name]) for name in datasets[2]))


def mode_restart(args):
    out = Path(args.out)
    cfg = grid_cfg(out)
    run(args, 2, cfg, out / "whole", "simulation.checkpoint_every=120", "simulation.output_every=1")
    data = np.fromfile(out / "whole" / "checkpoint.bin", dtype="<f8")
    n = ROWS * COLS * LAYERS
    states = data[-6 * n:].reshape(n, 6)
    row = np.array([rows(out / "whole" / f"Robotr{i}.dat")[120, [1, 3, 5, 2, 4, 6]] for i in range(n)])
    check("checkpoint.bin: the 80 robots' states at step 120, 48 bytes a robot, in index order",
          np.array_equal(states, row))
    for ranks, with_config in ((3, False), (1, True)):
        copy = out / f"restart{ranks}"
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(out / "whole", copy)
        for i in range(n):  # cut back past the checkpoint: the restart writes the rows again
            path = copy / f"Robotr{i}.dat"
            lines = path.read_text().splitlines(keepends=True)
            header = sum(1 for line in lines if line.startswith("#"))
            path.write_text("".join(lines[:header + 150]))
        command = [args.mpiexec, args.np_flag, str(ranks), args.apfsim, "-q", "--restart", str(copy / "checkpoint.bin")]
        if with_config:
            command += ["-o", str(copy), "--set", "simulation.output_every=1", str(cfg)]
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
        check(f"restart on {ranks} rank(s){' with CONFIG' if with_config else ''}: exit 0", done.returncode == 0,
              done.stderr[-1500:])
        summary = json.loads((copy / "summary.json").read_text())
        check(f"restart on {ranks} rank(s): spread, from step 120, Robot*.dat byte-identical to the whole run",
              summary["setup"]["swarm"] == "spread" and summary["start_step"] == 120 and same_files(out / "whole", copy))


# ---- the Hilbert curve in 3-D, after Skilling (2004) ----------------------------------

def axes_to_key(cell, bits):
    """Skilling's AxestoTranspose, then the transpose's bits level by level (x, y, z)."""
    x = list(cell)
    n = len(x)
    q = 1 << (bits - 1)
    while q > 1:
        p = q - 1
        for i in range(n):
            if x[i] & q:
                x[0] ^= p
            else:
                t = (x[0] ^ x[i]) & p
                x[0] ^= t
                x[i] ^= t
        q >>= 1
    for i in range(1, n):
        x[i] ^= x[i - 1]
    t, q = 0, 1 << (bits - 1)
    while q > 1:
        if x[n - 1] & q:
            t ^= q - 1
        q >>= 1
    x = [v ^ t for v in x]
    key = 0
    for level in range(bits - 1, -1, -1):
        for i in range(n):
            key = (key << 1) | ((x[i] >> level) & 1)
    return key


def key_to_axes(key, bits, n=3):
    """The inverse: the transpose from the key's bits, then Skilling's TransposetoAxes."""
    x = [0] * n
    for level in range(bits):
        for i in range(n):
            x[i] |= ((key >> (level * n + n - 1 - i)) & 1) << level
    t = x[n - 1] >> 1
    for i in range(n - 1, 0, -1):
        x[i] ^= x[i - 1]
    x[0] ^= t
    q = 2
    while q != 1 << bits:
        p = q - 1
        for i in range(n - 1, -1, -1):
            if x[i] & q:
                x[0] ^= p
            else:
                t = (x[0] ^ x[i]) & p
                x[0] ^= t
                x[i] ^= t
        q <<= 1
    return tuple(x)


def c_keys(args, points):
    text = f"{len(points)}\n" + "".join(f"{float(p[0])!r} {float(p[1])!r} {float(p[2])!r}\n" for p in points)
    done = subprocess.run([args.hilbert_keys], input=text, capture_output=True, text=True, timeout=120)
    check(f"hilbert_keys on {len(points)} points: exit 0", done.returncode == 0, done.stderr[-500:])
    return [int(v) for v in done.stdout.split()]


def mode_hilbert(args):
    bits = 4
    walk = [key_to_axes(d, bits) for d in range(1 << (3 * bits))]
    steps = np.abs(np.diff(np.array(walk), axis=0)).sum(axis=1)
    check("reference: on a 16^3 cube the curve visits every cell once, by unit steps",
          len(set(walk)) == len(walk) and np.all(steps == 1))
    check("reference: its forward map inverts its inverse on the 16^3 cube",
          all(axes_to_key(c, bits) == d for d, c in enumerate(walk)))
    bits, top = 17, (1 << 17) - 1
    rng = np.random.default_rng(24)
    cells = [tuple(int(v) for v in rng.integers(0, top + 1, 3)) for _ in range(3000)]
    cells += [(0, 0, 0), (top, top, top)]  # the box [0, 2^17 - 1]^3: cell = coordinate (scale 1)
    keys = c_keys(args, [tuple(float(v) for v in c) for c in cells])
    check("apfsim's key of 3002 integer cells = Skilling's", keys == [axes_to_key(c, bits) for c in cells],
          f"first: {keys[:3]} vs {[axes_to_key(c, bits) for c in cells[:3]]}")
    check("each key decodes to its cell (the curve's inverse)", all(key_to_axes(k, bits) == c for k, c in zip(keys, cells)))
    points = rng.normal(size=(3000, 3)) * [3.0, 1.0, 20.0] + [100.0, -5.0, 0.0]
    low = points.min(axis=0)
    scale = top / float(np.max(points.max(axis=0) - low))
    expected = [axes_to_key(tuple(int(min(max((p[a] - low[a]) * scale, 0.0), top)) for a in range(3)), bits)
                for p in points]
    keys = c_keys(args, [tuple(p) for p in points])
    check("apfsim's key of 3000 random real positions (box, scale, cells as documented) = Skilling's",
          keys == expected)
    check("keys below 2^51 (exact in the sample sort's doubles)", max(keys) < 2 ** 51)


def mode_bench(args):
    from scipy.spatial import cKDTree
    sys.path.insert(0, str(ROOT / "scripts"))
    import bench_lammps
    out = Path(args.out)
    cols, rows_, layers = 5, 4, 4  # 80 robots: spread
    q = bench_lammps.lattice_positions(cols, rows_, layers)
    pairs = bench_lammps.lattice_edges(cols, rows_, layers)
    reference = sorted(cKDTree(q).query_pairs(1.1))
    check(f"bench lattice: 6 axis bonds = cKDTree's pairs closer than 1.1 ({len(reference)})",
          [tuple(p) for p in pairs.tolist()] == reference)
    run(args, 2, "configs/3d/lattice_100k.cfg", out / "apfsim", f"robots.cols={cols}", f"robots.rows={rows_}",
        f"robots.layers={layers}", 'simulation.output_format="text"')
    table = (out / "apfsim" / "robots.dat").read_text().splitlines()[1:]
    got = np.array([[float(x) for x in line.split()[1:4]] for line in table])
    check("bench lattice: apfsim's robots are its atoms moved by the configuration's origin",
          got.shape == q.shape and np.array_equal(got, q + [-22.5, -22.5, -23.5]))
    edges = [tuple(int(name[1:]) for name in line.split()[:2])
             for line in (out / "apfsim" / "edges.dat").read_text().splitlines()[1:]]
    check("bench lattice: apfsim's edges.dat = its bonds", edges == reference)
    data = out / "lattice.data"
    bench_lammps.write_data_3d(data, q, pairs, 1.0, 5.0)
    text = data.read_text()
    bonds = text.split("Bonds\n\n", 1)[1].split()
    listed = sorted(tuple(int(v) - 1 for v in bonds[k + 2:k + 4]) for k in range(0, len(bonds), 4))
    check("bench lattice: the LAMMPS data file's atoms and bonds", f"{len(q)} atoms\n{len(pairs)} bonds" in text
          and listed == reference)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mode", choices=["ranks", "restart", "hilbert", "bench"])
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", required=True)
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--hilbert-keys", required=True)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    {"ranks": mode_ranks, "restart": mode_restart, "hilbert": mode_hilbert, "bench": mode_bench}[args.mode](args)
    return summary_line("check_space_spread", args.mode)


if __name__ == "__main__":
    sys.exit(main())
