#!/usr/bin/env python3
"""3-D layouts and edge generators (issue 24 item 1; docs/model.md, "3-D"), checked against
numpy and scipy (cKDTree, scipy.spatial.Delaunay) written in this file, never from
apfsim's output.

    check_space_layouts.py edges --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        a random layout in a ball (generic points): formation.edges nearest (k = 4, 7)
        against cKDTree's k nearest made symmetric, delaunay against the edges of
        scipy.spatial.Delaunay's tetrahedra, radius against cKDTree's pairs; a flat 3-D
        grid (coplanar) and a polygon get the plane's Delaunay graph, a line the path, a
        2 x 2 x 2 cube (co-spherical) a triangulation of the cube; robots.dat, edges.dat
        and Robot*.dat the same on 1 and 3 ranks (allgather and the neighbor exchange).
    check_space_layouts.py layouts ...
        the random layout's robots inside the ball (region "ball") or the cube (region
        "box", some outside the inscribed ball), min_separation kept (cKDTree), the count,
        a seed's robots the same on 1 and 3 ranks and other with another seed; the polygon
        at center + radius (cos, sin)(angle + 2 pi k / n) in the plane z = center z; a
        file layout's z and vz read back (columns in any order, the layout's velocity z
        without vz); robots.target_offset: the goals' centroid of summary.json against
        target + the robots' mean - the layout's centre, and the run against the closed
        form of uncoupled damped oscillators towards those goals.
    check_space_layouts.py refusals ...
        every bad input with file, line, key and what was expected, exit 1 on every rank
        of 2: a 2-component center / velocity of a 3-D layout, a file row with too few
        columns, a 3-D file header without z, vx without vz, a z column in a 2-D file,
        region "box" in 2-D, a ball that cannot hold its robots, coincident robots for
        delaunay, k >= N.
Prints one line per check and "check_space_layouts MODE: P passed, F failed"; exit 1 on a failure.
"""
import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay, cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from check_harness import check, run, same_files, summary_line  # noqa: E402

BASE = """simulation: {{ dimension = 3; t_end = {t_end}; steps = {steps}; stability = "ignore"; diagnostics = false; }};
potential: {{ type = "quadratic"; target = [1.0, -0.5, 2.0]; }};
control: {{ law = "gradient"; gain = 2.0; damping = 1.5; }};
formation: {{ stiffness = {ks}; damping = 0.0; edges = {edges}; rest_length = "initial"; }};
robots = {robots};
"""

BALL = '{ layout = "random"; count = 300; radius = 2.0; center = [0.5, -1.0, 0.75]; min_separation = 0.08; seed = 11; }'


def write(out, name, robots, edges='"complete"', t_end=0.05, steps=5, ks=5.0, text=None):
    path = Path(out) / f"{name}.cfg"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text if text is not None else BASE.format(robots=robots, edges=edges, t_end=t_end, steps=steps, ks=ks))
    return path


def robots_table(out):
    """names, positions (N, 3), velocities (N, 3) and masses of robots.dat"""
    lines = (Path(out) / "robots.dat").read_text().splitlines()
    table = [line.split() for line in lines[1:]]
    names = [r[0] for r in table]
    values = np.array([[float(x) for x in r[1:]] for r in table])
    return lines[0], names, values[:, 0:3], values[:, 3:6], values[:, 6]


def edge_pairs(out, names):
    index = {n: i for i, n in enumerate(names)}
    pairs = []
    for line in (Path(out) / "edges.dat").read_text().splitlines()[1:]:
        a, b = line.split()[:2]
        pairs.append((index[a], index[b]))
    return pairs


def nearest_reference(q, k):
    """each point's k nearest (cKDTree), made symmetric, sorted (i < j)"""
    _, near = cKDTree(q).query(q, k + 1)
    return sorted({(min(i, int(j)), max(i, int(j))) for i in range(len(q)) for j in near[i, 1:]})


def delaunay_reference(q):
    """the edges of scipy.spatial.Delaunay's tetrahedra (i < j)"""
    edges = set()
    for s in Delaunay(q).simplices:
        for a in range(4):
            for b in range(a + 1, 4):
                edges.add((min(int(s[a]), int(s[b])), max(int(s[a]), int(s[b]))))
    return sorted(edges)


def same_outputs(a, b):
    return same_files(a, b) and all((Path(a) / f).read_bytes() == (Path(b) / f).read_bytes()
                                    for f in ("robots.dat", "edges.dat"))


# ---- modes ------------------------------------------------------------------------------

def mode_edges(args):
    out = Path(args.out)
    for k in (4, 7):
        cfg = write(out, f"nearest{k}", BALL, f'{{ type = "nearest"; k = {k}; }}')
        run(args, 0, cfg, out / f"nearest{k}")
        _, names, q, _, _ = robots_table(out / f"nearest{k}")
        got, want = edge_pairs(out / f"nearest{k}", names), nearest_reference(q, k)
        check(f"nearest k = {k} in R^3 = cKDTree's {k} nearest made symmetric ({len(want)} edges)", got == want,
              f"{len(got)} vs {len(want)}; first differences {sorted(set(got) ^ set(want))[:5]}")
        # the plane's distances would give other neighbours: the z matters
        plane = nearest_reference(q[:, :2], k)
        check(f"nearest k = {k}: not the x, y plane's neighbours", got != plane)
    cfg = write(out, "delaunay", BALL, '{ type = "delaunay"; }')
    run(args, 0, cfg, out / "delaunay")
    _, names, q, _, _ = robots_table(out / "delaunay")
    got, want = edge_pairs(out / "delaunay", names), delaunay_reference(q)
    check(f"delaunay in R^3 = the edges of scipy.spatial.Delaunay's tetrahedra ({len(want)} edges, "
          f"{len(Delaunay(q).simplices)} tetrahedra)", got == want,
          f"{len(got)} vs {len(want)}; first differences {sorted(set(got) ^ set(want))[:5]}")
    rests = np.array([float(line.split()[2]) for line in (out / "delaunay" / "edges.dat").read_text().splitlines()[1:]])
    lengths = np.array([np.linalg.norm(q[i] - q[j]) for i, j in got])
    check("delaunay rest lengths \"initial\" = the distances in R^3 (1e-15 relative)",
          np.max(np.abs(rests - lengths) / lengths) < 1e-15)
    cfg = write(out, "radius", BALL, '{ type = "radius"; radius = 0.6; }')
    run(args, 0, cfg, out / "radius")
    _, names, q, _, _ = robots_table(out / "radius")
    got, want = edge_pairs(out / "radius", names), sorted(cKDTree(q).query_pairs(0.6))
    check(f"radius 0.6 in R^3 on the ball = cKDTree's pairs ({len(want)})", got == want, f"{len(got)} vs {len(want)}")
    # degenerate inputs: coplanar points get the plane's graph, a line the path
    flat = '{ layout = "grid"; rows = 3; cols = 4; layers = 1; spacing = 1.0; origin = [0.0, 0.0, 1.25]; }'
    cfg = write(out, "flat", flat, '{ type = "delaunay"; }')
    run(args, 0, cfg, out / "flat")
    _, names, q, _, _ = robots_table(out / "flat")
    plane = write(out, "flat2d", None, text=BASE.format(robots=flat.replace("layers = 1; ", "").replace(", 1.25]", "]"),
                                                        edges='{ type = "delaunay"; }', t_end=0.05, steps=5, ks=5.0)
                  .replace("dimension = 3; ", "").replace(", 2.0]", "]"))
    run(args, 0, plane, out / "flat2d")
    check("delaunay of a flat 3-D grid (coplanar) = the 2-D run's Delaunay graph",
          edge_pairs(out / "flat", names) == edge_pairs(out / "flat2d", names) and len(edge_pairs(out / "flat", names)) ==
          17 + 6, f"{edge_pairs(out / 'flat', names)}")
    polygon = '{ layout = "polygon"; count = 7; radius = 1.0; center = [0.0, 0.0, -0.5]; angle = 0.3; }'
    cfg = write(out, "polygon_delaunay", polygon, '{ type = "delaunay"; }')
    run(args, 0, cfg, out / "polygon_delaunay")
    _, names, _, _, _ = robots_table(out / "polygon_delaunay")
    got = edge_pairs(out / "polygon_delaunay", names)
    fan = sorted({(min(i, (i + 1) % 7), max(i, (i + 1) % 7)) for i in range(7)} | {(0, j) for j in range(2, 6)})
    check("delaunay of a polygon in 3-D (co-circular, coplanar) = the plane's: its sides and a fan from r0", got == fan,
          str(got))
    line = '{ layout = "grid"; rows = 1; cols = 5; layers = 1; spacing = 0.5; }'
    cfg = write(out, "line", line, '{ type = "delaunay"; }')
    run(args, 0, cfg, out / "line")
    _, names, _, _, _ = robots_table(out / "line")
    check("delaunay of a line of robots = the path", edge_pairs(out / "line", names) == [(i, i + 1) for i in range(4)])
    cube = '{ layout = "grid"; rows = 2; cols = 2; layers = 2; spacing = 1.0; }'
    cfg = write(out, "cube", cube, '{ type = "delaunay"; }')
    run(args, 0, cfg, out / "cube")
    _, names, q, _, _ = robots_table(out / "cube")
    got = set(edge_pairs(out / "cube", names))
    sides = {(i, j) for i in range(8) for j in range(i + 1, 8) if abs(np.linalg.norm(q[i] - q[j]) - 1) < 1e-12}
    faces = [[i for i in range(8) if q[i][a] == v] for a in range(3) for v in (0, 1)]
    diagonals = [sum(1 for i in f for j in f if i < j and (i, j) in got and (i, j) not in sides) for f in faces]
    check(f"delaunay of a 2 x 2 x 2 cube (co-spherical): the 12 sides, one diagonal on each face "
          f"({len(got)} edges)", sides <= got and diagonals == [1] * 6, f"{sorted(got)}; face diagonals {diagonals}")
    # the same on 1 and 3 ranks
    for name, edges in (("nearest4", '{ type = "nearest"; k = 4; }'), ("delaunay", '{ type = "delaunay"; }')):
        cfg = write(out, f"{name}_ranks", BALL, edges, t_end=0.2, steps=20, ks=2.0)
        run(args, 0, cfg, out / f"{name}_np1")
        for n, exchange in ((3, "allgather"), (3, "neighbor")):
            run(args, n, cfg, out / f"{name}_np{n}_{exchange}", f'simulation.exchange="{exchange}"')
            check(f"{name}: robots.dat, edges.dat, Robot*.dat on {n} ranks ({exchange}) = 1 rank",
                  same_outputs(out / f"{name}_np1", out / f"{name}_np{n}_{exchange}"))


def mode_layouts(args):
    out = Path(args.out)
    centre, radius = np.array([0.5, -1.0, 0.75]), 2.0
    cfg = write(out, "ball", BALL)
    run(args, 0, cfg, out / "ball")
    header, names, q, v, _ = robots_table(out / "ball")
    distance = np.linalg.norm(q - centre, axis=1)
    nearest = cKDTree(q).query(q, 2)[0][:, 1]
    check("random ball: robots.dat's header has x y z", header.startswith("# name x y z vx vy vz mass"), header)
    check(f"random ball: 300 robots r0 .. r299 inside the ball (largest |q - c| {distance.max():.4f} <= 2), "
          f"filling it (> 1.9, z spread {np.ptp(q[:, 2]):.2f} > 3)",
          names == [f"r{k}" for k in range(300)] and distance.max() <= radius and distance.max() > 1.9 and
          np.ptp(q[:, 2]) > 3)
    check(f"random ball: min_separation 0.08 kept in R^3 (closest pair {nearest.min():.4f})", nearest.min() >= 0.08)
    # about uniform in the volume: the fraction within r = R / 2^(1/3) is one half
    inner = np.mean(distance < radius / 2 ** (1 / 3))
    check(f"random ball: uniform in the volume (fraction in the inner half-volume {inner:.3f}, 0.5 +- 0.1)",
          abs(inner - 0.5) < 0.1)
    run(args, 3, cfg, out / "ball_np3")
    check("random ball: the same robots on 3 ranks", same_outputs(out / "ball", out / "ball_np3"))
    run(args, 0, cfg, out / "ball_seed", "robots.seed=12")
    check("random ball: another seed, other robots",
          not np.array_equal(robots_table(out / "ball_seed")[2], q))
    box = BALL.replace("min_separation = 0.08;", 'min_separation = 0.08; region = "box";')
    cfg = write(out, "box", box)
    run(args, 0, cfg, out / "box")
    _, _, q, _, _ = robots_table(out / "box")
    edge = np.max(np.abs(q - centre))
    outside = np.sum(np.linalg.norm(q - centre, axis=1) > radius)
    nearest = cKDTree(q).query(q, 2)[0][:, 1]
    check(f"random box: inside the cube center +- 2 (largest |q - c|_inf {edge:.4f}), {outside} robots outside the "
          f"inscribed ball (about 48 %), closest pair {nearest.min():.4f} >= 0.08",
          edge <= radius and 0.35 < outside / 300 < 0.6 and nearest.min() >= 0.08)
    # polygon in the plane z = center z
    polygon = ('{ layout = "polygon"; count = 7; radius = 1.5; center = [0.25, -0.5, 1.75]; angle = 0.3; '
               'velocity = [0.1, 0.0, -0.2]; }')
    cfg = write(out, "polygon", polygon)
    run(args, 0, cfg, out / "polygon")
    _, _, q, v, _ = robots_table(out / "polygon")
    a = 0.3 + 2 * math.pi * np.arange(7) / 7
    want = np.stack([0.25 + 1.5 * np.cos(a), -0.5 + 1.5 * np.sin(a), np.full(7, 1.75)], axis=1)
    check("polygon: vertex k at center + radius (cos, sin)(angle + 2 pi k / n), z = center z (1e-15)",
          np.max(np.abs(q - want)) < 1e-15 and np.all(q[:, 2] == 1.75), str(q))
    check("polygon: every robot's velocity (0.1, 0, -0.2)", np.all(v == [0.1, 0.0, -0.2]))
    # a file with z, vz (columns in any order)
    csv = out / "swarm.csv"
    csv.write_text("vz,name,z,x,vx,y,mass,vy\n"
                   "0.5,a,-1.25,0.0,0.1,0.0,1.0,0.2\n"
                   "0.0,b,2.5,1.0,0.0,0.0,2.0,0.0\n"
                   "\n"
                   "-0.75,c,0.125,0.0,0.0,1.0,1.0,0.0\n")
    cfg = write(out, "file", '{ layout = "file"; path = "swarm.csv"; }')
    run(args, 0, cfg, out / "file")
    _, names, q, v, m = robots_table(out / "file")
    check("file: names, x, y, z, vx, vy, vz and masses read back (any column order, blank line skipped)",
          names == ["a", "b", "c"] and np.array_equal(q, [[0, 0, -1.25], [1, 0, 2.5], [0, 1, 0.125]]) and
          np.array_equal(v, [[0.1, 0.2, 0.5], [0, 0, 0], [0, 0, -0.75]]) and np.array_equal(m, [1, 2, 1]),
          f"{names} {q} {v} {m}")
    csv2 = out / "plain.csv"
    csv2.write_text("name,x,y,z\np,0.0,0.0,0.5\nq,1.0,0.5,-0.5\n")
    cfg = write(out, "file_plain", '{ layout = "file"; path = "plain.csv"; velocity = [0.0, 0.0, 0.25]; }')
    run(args, 0, cfg, out / "file_plain")
    _, names, q, v, _ = robots_table(out / "file_plain")
    check("file without velocity columns: z read, every vz the layout's velocity z",
          np.array_equal(q, [[0, 0, 0.5], [1, 0.5, -0.5]]) and np.array_equal(v, [[0, 0, 0.25], [0, 0, 0.25]]))
    # robots.target_offset: goal_i = target + (q_i(0) - centre)
    target = np.array([1.0, -0.5, 2.0])
    checks = (("ball", BALL, centre),
              ("polygon", polygon, np.array([0.25, -0.5, 1.75])),
              ("grid", '{ layout = "grid"; rows = 2; cols = 3; layers = 4; spacing = 0.5; origin = [-1.0, 0.0, 0.5]; }',
               np.array([-1.0 + 0.5, 0.0 + 0.25, 0.5 + 0.75])))
    for name, robots, centre_of in checks:
        offset = robots.replace("layout =", "target_offset = true; layout =")
        cfg = write(out, f"goals_{name}", offset, "()", t_end=2.0, steps=400)
        run(args, 0, cfg, out / f"goals_{name}", "start.offset=[0.5, 0.25, -1.0]")
        _, names, q0, v0, _ = robots_table(out / f"goals_{name}")
        summary = json.loads((out / f"goals_{name}" / "summary.json").read_text())
        moved = centre_of + [0.5, 0.25, -1.0]
        goals = target + (q0 - moved)
        check(f"target_offset ({name}): summary.json's goal_centroid = target + mean(q0) - centre (1e-12)",
              np.max(np.abs(np.array(summary["goal_centroid"]) - goals.mean(axis=0))) < 1e-12,
              f"{summary['goal_centroid']} vs {goals.mean(axis=0)}")
        # no edges: each robot m x'' = -k_f (x - g) - c x', a damped oscillator (m = 1, k_f = 2, c = 1.5)
        t = 2.0
        w = math.sqrt(2.0 - 1.5 ** 2 / 4)
        e0, de0 = q0 - goals, v0
        a_, b_ = e0, (de0 + 0.75 * e0) / w
        want = goals + math.exp(-0.75 * t) * (a_ * math.cos(w * t) + b_ * math.sin(w * t))
        last = np.array([np.loadtxt(out / f"goals_{name}" / f"Robot{n}.dat", ndmin=2)[-1, [1, 3, 5]] for n in names])
        err = np.max(np.abs(last - want))
        check(f"target_offset ({name}): every robot at t = 2 against the damped oscillator towards its goal in R^3 "
              f"(RK4 h = 0.005: {err:.1e} < 1e-8)", err < 1e-8)


def mode_refusals(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    def refused(what, cfg, pattern, *sets, ranks=2):
        done = run(args, ranks, cfg, out / "refused", *sets, expect=1)
        text = done.stdout + done.stderr
        check(what, re.search(pattern, text) is not None, text[-1500:])
        return text

    cfg = write(out, "short", BALL.replace("center = [0.5, -1.0, 0.75]", "center = [0.5, -1.0]")
                .replace("seed = 11;", "seed = 11; velocity = [1.0, 0.0];"))
    text = refused("3-D layout: a 2-component center refused with file, line, key and [x, y, z]", cfg,
                   r"short\.cfg:5: robots\.center: expected \[x, y, z\] \(simulation\.dimension = 3\), got 2")
    check("3-D layout: a 2-component velocity refused too (every problem at once)",
          re.search(r"short\.cfg:5: robots\.velocity: expected \[x, y, z\]", text) is not None, text[-1500:])
    (out / "few.csv").write_text("name,x,y,z,vx,vy,vz\na,0,0,0,0,0,0\nb,1,0,0,0,0\nc,0,1,0,0,0,0,0\n")
    cfg = write(out, "few", '{ layout = "file"; path = "few.csv"; }')
    text = refused("file: a row with too few columns refused with file:line and the expected count", cfg,
                   r"few\.csv:3: expected 7 comma-separated fields \(as the header\), got 6")
    check("file: a row with too many refused in the same run",
          re.search(r"few\.csv:4: expected 7 comma-separated fields \(as the header\), got more than 7", text)
          is not None, text[-1500:])
    (out / "noz.csv").write_text("name,x,y\na,0,0\n")
    cfg = write(out, "noz", '{ layout = "file"; path = "noz.csv"; }')
    refused("file: a 3-D header without z refused", cfg,
            r"noz\.csv:1: expected a header with the columns name, x, y and z \(and vx, vy and vz together; "
            r"simulation\.dimension = 3\)")
    (out / "novz.csv").write_text("name,x,y,z,vx,vy\na,0,0,0,0,0\n")
    cfg = write(out, "novz", '{ layout = "file"; path = "novz.csv"; }')
    refused("file: vx, vy without vz refused in 3-D", cfg, r"novz\.csv:1: expected a header with the columns name, x, y and z")
    (out / "badz.csv").write_text("name,x,y,z\na,0,0,high\n")
    cfg = write(out, "badz", '{ layout = "file"; path = "badz.csv"; }')
    refused("file: a z that is no number refused with file:line and column", cfg,
            r'badz\.csv:2: z: expected a finite number, got "high"')
    (out / "plane.csv").write_text("name,x,y,z\na,0,0,0\nb,1,0,0\n")
    plane_cfg = out / "plane.cfg"
    plane_cfg.write_text(BASE.format(robots='{ layout = "file"; path = "plane.csv"; }', edges='"complete"', t_end=0.05,
                                     steps=5, ks=5.0).replace("dimension = 3; ", "").replace(", 2.0]", "]"))
    refused("2-D file: a z column refused (the plane's header)", plane_cfg,
            r'plane\.csv:1: expected a header of the columns name,x,y and optionally vx,vy,mass \(each once\), got "z"')
    box2 = out / "box2d.cfg"
    box2.write_text(BASE.format(robots=BALL.replace("center = [0.5, -1.0, 0.75]", "center = [0.5, -1.0]")
                                .replace("seed = 11;", 'seed = 11; region = "box";'), edges='"complete"', t_end=0.05,
                                steps=5, ks=5.0).replace("dimension = 3; ", "").replace(", 2.0]", "]"))
    refused("2-D: region \"box\" refused with its key", box2, r'box2d\.cfg:5: robots\.region: a box is 3-D\'s: expected "ball"')
    cfg = write(out, "region", BALL.replace("seed = 11;", 'seed = 11; region = "cube";'))
    refused("region other than ball or box refused", cfg, r'robots\.region: expected one of "ball", "box"|robots\.region.*ball.*box')
    cfg = write(out, "full", BALL.replace("count = 300", "count = 2000").replace("min_separation = 0.08", "min_separation = 0.5"))
    refused("random ball that cannot hold its robots refused, with the ball's estimate", cfg,
            r'robots: layout "random" placed only \d+ of 2000 robots: 100000 candidates in a row were outside the ball')
    (out / "twins.csv").write_text("name,x,y,z\na,0,0,0\nb,1,0,0\nc,0,1,0\nd,0,0,1\ne,1,0,0\n")
    cfg = write(out, "twins", '{ layout = "file"; path = "twins.csv"; }', '{ type = "delaunay"; }')
    refused("delaunay: robots at the same position refused", cfg,
            r'formation\.edges: type "delaunay": robots 1 and 4 start at the same position \(1, 0, 0\)')
    cfg = write(out, "many", '{ layout = "polygon"; count = 4; radius = 1.0; }', '{ type = "nearest"; k = 4; }')
    refused("nearest: k >= N refused", cfg, r"formation\.edges\.k: expected k < the number of robots \(4\), got 4")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mode", choices=["edges", "layouts", "refusals"])
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", required=True)
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    {"edges": mode_edges, "layouts": mode_layouts, "refusals": mode_refusals}[args.mode](args)
    return summary_line("check_space_layouts", args.mode)


if __name__ == "__main__":
    sys.exit(main())
