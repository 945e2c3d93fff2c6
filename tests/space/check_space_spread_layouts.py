#!/usr/bin/env python3
"""Spread 3-D swarms of the random, polygon and file layouts and of nearest edges (issue
24, parallel; docs/architecture.md, "Spread in 3-D"), checked against numpy / scipy and
against the same swarm made whole, never against apfsim's own output alone.

    check_space_spread_layouts.py MODE --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
    MODE ball, box, polygon, file (radius edges, rest lengths "initial", start.offset):
        a random layout in a ball (150 robots) or a box (120), a polygon of 100 robots in
        the plane z = center z, a CSV file of 120 robots with z and vz columns (names,
        masses, velocities of its own): summary.json says "spread" on 2, 3 and 4 ranks
        and the ranks hold ghosts, not the whole swarm; the robots against the layout's
        definition (inside the ball / box and min_separation apart by cKDTree; the
        polygon's closed form; the file's rows moved by start.offset); edges.dat against
        scipy cKDTree's pairs closer than the radius in R^3, rest lengths their distances;
        Robot*.dat, robots.dat and edges.dat byte-identical on 1, 2, 3 and 4 ranks and to
        the same swarm made whole (the allgather exchange).
    MODE tiles:
        the same for a random ball of 1000 robots (radius-0.6 edges): 3^3 tiles by the
        layout's formula, so the ranks place tiles beside other ranks' tiles (ball's 150
        robots fill one tile).
    MODE nearest:
        a random ball of 160 robots, and the file's lattice with a robot far above it (its
        nearest are other ranks' robots, whose ranks get it by the symmetric closure, z
        and all), with formation.edges nearest, k = 4: edges.dat = the union of scipy
        cKDTree's 4 nearest of each robot in R^3, rest lengths their distances; files
        byte-identical on 1-4 ranks and to the whole swarm.
    MODE restart:
        the nearest ball and the file layout on 2 ranks with a checkpoint, restarted from
        files cut back past it on 3 ranks and on 1 rank (with CONFIG; the file's both
        times: a configuration given as text reads no file): spread, from the checkpoint's
        step, Robot*.dat byte-identical to the run without a restart.
Prints one line per check and "check_space_spread_layouts MODE: P passed, F failed"; exit 1
on a failure.
"""
import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from check_harness import ROOT, check, run, same_files, summary_line  # noqa: E402
from check_space_spread import check_spread_ranks  # noqa: E402  (1-4 ranks and the whole swarm)

OFFSET = (0.5, -0.25, 0.75)
RADIUS = 1.3  # the radius edges'
TILES_RADIUS = 0.6  # the 1000 robots' (mode tiles)
HEAD = """simulation = {{ dimension = 3; t_end = 0.1; steps = 100; output_every = 10; stability = "ignore";
               diagnostics = false; exchange = "neighbor"; output_dir = "out/spread3d_layouts"; }};
potential = {{ type = "quadratic"; target = [1.0, 1.0, 2.0]; }};
control = {{ law = "gradient"; gain = 2.0; damping = 1.0; }};
formation = {{ stiffness = 20.0; damping = 0.5; edges = {edges}; rest_length = "initial"; }};
start = {{ offset = [{o[0]}, {o[1]}, {o[2]}]; }};
"""
RADIUS_EDGES = f'{{ type = "radius"; radius = {RADIUS}; }}'
NEAREST_K = 4
NEAREST_EDGES = f'{{ type = "nearest"; k = {NEAREST_K}; }}'
LAYOUTS = {
    "ball": ('{ layout = "random"; count = 150; radius = 3.0; center = [0.5, -1.0, 2.0]; min_separation = 0.6; '
             'seed = 7; velocity = [0.0, 0.0, 0.25]; }'),
    "tiles": ('{ layout = "random"; count = 1000; radius = 3.0; center = [0.5, -1.0, 2.0]; min_separation = 0.3; '
              'seed = 5; }'),
    "box": ('{ layout = "random"; region = "box"; count = 120; radius = 2.0; center = [0.0, 0.0, 1.0]; '
            'min_separation = 0.5; seed = 11; }'),
    "polygon": '{ layout = "polygon"; count = 100; radius = 8.0; center = [1.0, 2.0, -0.5]; angle = 0.3; }',
    "file": '{ layout = "file"; path = "swarm.csv"; velocity = [0.0, 0.0, 0.5]; }',
}


def write_csv(out, outlier=False):
    """120 robots on a jittered 6 x 5 x 4 lattice (generic: no two pairs at one distance),
    names of their own, velocities and masses; the rows in a shuffled order (outlier: and
    a robot "far" 6 above the lattice, the last row)."""
    rng = np.random.default_rng(24)
    cells = np.array([(i, j, k) for k in range(4) for j in range(5) for i in range(6)], dtype=float)
    q = cells * 1.1 + rng.uniform(-0.2, 0.2, cells.shape)
    v = rng.uniform(-0.1, 0.1, cells.shape)
    m = rng.uniform(0.5, 2.0, len(q))
    order = rng.permutation(len(q))
    names = [f"bot_{i:03d}" for i in order]
    lines = ["name,x,y,z,vx,vy,vz,mass"]
    for row, i in enumerate(order):
        lines.append(",".join([names[row]] + [repr(float(x)) for x in (*q[i], *v[i], m[i])]))
    if outlier:
        lines.append("far,3.0,2.5,10.0,0.0,0.0,0.0,1.0")
    (Path(out) / "swarm.csv").write_text("\n".join(lines) + "\n")
    return names, q[order], v[order], m[order]


def write_cfg(out, layout, edges=RADIUS_EDGES):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = out / f"{layout}.cfg"
    head = HEAD.format(edges=edges, o=OFFSET)
    if layout == "tiles":  # 1000 robots: fewer steps, a shorter radius
        head = head.replace("steps = 100", "steps = 20").replace(f"radius = {RADIUS}", f"radius = {TILES_RADIUS}")
    cfg.write_text(head + f"robots = {LAYOUTS[layout]};\n")
    return cfg


def robots_table(out):
    """robots.dat: names, positions, velocities, masses"""
    table = [line.split() for line in (Path(out) / "robots.dat").read_text().splitlines()[1:]]
    numbers = np.array([[float(x) for x in line[1:]] for line in table])
    return [line[0] for line in table], numbers[:, 0:3], numbers[:, 3:6], numbers[:, 6]


def edges_table(out):
    table = [line.split() for line in (Path(out) / "edges.dat").read_text().splitlines()[1:]]
    return [(line[0], line[1]) for line in table], np.array([float(line[2]) for line in table])


def check_edges(what, names, q, pairs, out):
    """edges.dat against reference pairs (index pairs i < j, sorted), rest lengths their distances"""
    edges, rests = edges_table(out)
    check(f"{what}: edges.dat = {len(pairs)} pairs of the reference", edges == [(names[i], names[j]) for i, j in pairs],
          f"{len(edges)} vs {len(pairs)}")
    check(f"{what}: rest lengths \"initial\" = the pairs' distances in R^3 (1e-15)",
          len(rests) == len(pairs) and np.allclose(rests, [np.linalg.norm(q[i] - q[j]) for i, j in pairs],
                                                   rtol=0, atol=1e-15))


def mode_layout(args, layout):
    from scipy.spatial import cKDTree
    out = Path(args.out)
    cfg = write_cfg(out, layout)
    expected = write_csv(out) if layout == "file" else None
    run(args, 1, cfg, out / "np1")
    summary = json.loads((out / "np1" / "summary.json").read_text())
    check("1 rank: spread (summary.json)", summary["setup"]["swarm"] == "spread")
    names, q, v, m = robots_table(out / "np1")
    n = len(names)
    edge_radius = TILES_RADIUS if layout == "tiles" else RADIUS
    if layout in ("ball", "box", "tiles"):
        count, radius, centre, separation = {"ball": (150, 3.0, (0.5, -1.0, 2.0), 0.6),
                                             "tiles": (1000, 3.0, (0.5, -1.0, 2.0), 0.3),
                                             "box": (120, 2.0, (0.0, 0.0, 1.0), 0.5)}[layout]
        if layout == "tiles":  # the tiles per side (layout.h): m = floor(2 R / max(d, cbrt(64 V / N)))
            m = int(np.floor(2 * radius / max(separation, np.cbrt(64 * 4 / 3 * np.pi * radius ** 3 / count))))
            check(f"tiles: {m}^3 tiles (at least 3 a side: neighbours on other ranks)", m >= 3)
        centre = np.array(centre) + OFFSET
        region = "box" if layout == "box" else "ball"
        if region == "ball":
            inside = np.linalg.norm(q - centre, axis=1) <= radius
        else:
            inside = np.abs(q - centre).max(axis=1) <= radius
        check(f"random {region}: {count} robots r<k>, inside the {region} (moved by start.offset)",
              n == count and names == [f"r{k}" for k in range(n)] and inside.all())
        closest = cKDTree(q).query(q, k=2)[0][:, 1].min()
        check(f"random {region}: min_separation {separation} kept (cKDTree: closest pair {closest:.4f})",
              closest >= separation)
        if layout == "box":
            check("random box: some robots outside the inscribed ball (a box, not a ball)",
                  (np.linalg.norm(q - centre, axis=1) > radius).any())
        velocity = (0.0, 0.0, 0.25) if layout == "ball" else (0.0, 0.0, 0.0)
        check("robots.dat: the layout's velocity", np.array_equal(v, np.tile(velocity, (n, 1))))
    elif layout == "polygon":
        k = np.arange(100)
        a = 0.3 + 2 * np.pi * k / 100
        ref = np.stack([1.0 + 8.0 * np.cos(a), 2.0 + 8.0 * np.sin(a), np.full(100, -0.5)], axis=1) + OFFSET
        check("polygon: center + radius (cos, sin)(angle + 2 pi k / n) in the plane z = center z, + start.offset",
              n == 100 and names == [f"r{i}" for i in k] and np.allclose(q, ref, rtol=0, atol=1e-13) and
              np.all(q[:, 2] == -0.5 + OFFSET[2]))
    else:
        file_names, fq, fv, fm = expected
        check("file: the rows' names, z, vz and masses in file order, moved by start.offset",
              names == file_names and np.array_equal(q, fq + OFFSET) and np.array_equal(v, fv) and
              np.array_equal(m, fm))
    pairs = sorted(cKDTree(q).query_pairs(edge_radius))
    check_edges(f"{layout}: radius {edge_radius} (scipy cKDTree's pairs in R^3)", names, q, pairs, out / "np1")
    check(f"{layout}: edges between robots of different z (not the plane's pairs alone)"
          if layout != "polygon" else "polygon: each robot bonded to its ring neighbours (2 n edges at most)",
          any(q[i, 2] != q[j, 2] for i, j in pairs) if layout != "polygon" else 0 < len(pairs) <= 2 * n)
    check_spread_ranks(args, cfg, out, n)


def mode_nearest(args):
    from scipy.spatial import cKDTree
    LAYOUTS["nearest"] = LAYOUTS["ball"].replace("count = 150", "count = 160")
    for what, layout in (("random ball", "nearest"), ("file with an outlier", "file")):
        out = Path(args.out) / layout
        cfg = write_cfg(out, layout, NEAREST_EDGES)
        if layout == "file":  # "far"'s nearest are others' robots, which it is no candidate of
            write_csv(out, outlier=True)
        run(args, 1, cfg, out / "np1")
        summary = json.loads((out / "np1" / "summary.json").read_text())
        check(f"{what}: 1 rank: spread (summary.json)", summary["setup"]["swarm"] == "spread")
        names, q, _, _ = robots_table(out / "np1")
        _, near = cKDTree(q).query(q, k=NEAREST_K + 1)  # itself first: generic points, no ties
        pairs = sorted({(min(i, j), max(i, j)) for i in range(len(q)) for j in near[i, 1:]})
        check_edges(f"{what}: nearest k = {NEAREST_K} (the union of scipy cKDTree's {NEAREST_K} nearest in R^3)",
                    names, q, pairs, out / "np1")
        check_spread_ranks(args, cfg, out, len(q))


def restart(args, out, cfg, step, config_always=False):
    """a checkpoint at step (the only one: step > steps / 2), restarts on 3 and 1 ranks; a
    file layout's with CONFIG both times (a configuration given as text reads no file)"""
    run(args, 2, cfg, out / "whole", f"simulation.checkpoint_every={step}", "simulation.output_every=1")
    names = sorted(p.name for p in (out / "whole").glob("Robot*.dat"))
    for ranks, with_config in ((3, config_always), (1, True)):
        copy = out / f"restart{ranks}"
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(out / "whole", copy)
        for name in names:  # cut back past the checkpoint: the restart writes the rows again
            path = copy / name
            lines = path.read_text().splitlines(keepends=True)
            header = sum(1 for line in lines if line.startswith("#"))
            path.write_text("".join(lines[:header + step + 20]))
        command = [args.mpiexec, args.np_flag, str(ranks), args.apfsim, "-q", "--restart", str(copy / "checkpoint.bin")]
        if with_config:
            command += ["-o", str(copy), "--set", "simulation.output_every=1", str(cfg)]
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
        check(f"{cfg.name}: restart on {ranks} rank(s){' with CONFIG' if with_config else ''}: exit 0",
              done.returncode == 0, done.stderr[-1500:])
        summary = json.loads((copy / "summary.json").read_text())
        check(f"{cfg.name}: restart on {ranks} rank(s): spread, from step {step}, Robot*.dat byte-identical to the "
              "run without a restart", summary["setup"]["swarm"] == "spread" and summary["start_step"] == step and
              same_files(out / "whole", copy))


def mode_restart(args):
    out = Path(args.out)
    LAYOUTS["nearest"] = LAYOUTS["ball"]
    restart(args, out / "nearest", write_cfg(out / "nearest", "nearest", NEAREST_EDGES), 60)
    (out / "file").mkdir(parents=True, exist_ok=True)
    write_csv(out / "file")
    restart(args, out / "file", write_cfg(out / "file", "file"), 60, config_always=True)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mode", choices=["ball", "tiles", "box", "polygon", "file", "nearest", "restart"])
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", required=True)
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    if args.mode == "nearest":
        mode_nearest(args)
    elif args.mode == "restart":
        mode_restart(args)
    else:
        mode_layout(args, args.mode)
    return summary_line("check_space_spread_layouts", args.mode)


if __name__ == "__main__":
    sys.exit(main())
