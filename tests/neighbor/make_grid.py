#!/usr/bin/env python3
"""Writes an apfsim config with explicit robots and an explicit edge list, until the
config layer grows generators (issue 8):

  make_grid.py grid ROWS COLS OUT.cfg [--steps N] [--t-end T] [--radius R]
      robots r<k> at (col, row) (spacing 1), k = row * cols + col; edges: every pair
      closer than R (default 1.5: the 4 axis and 4 diagonal neighbours), in sorted (i, j)
      order; quadratic potential, gradient law, rest lengths "initial".
  make_grid.py swarm COUNT OUT.cfg [--seed S] [--steps N] [--t-end T]
      COUNT robots uniform in a disc of radius R = 0.6 sqrt(COUNT) around (-(R + 3), -(R + 3)),
      at least 0.8 apart (numpy's PCG64 with the seed, rejection), edges to every robot
      closer than 1.6, a navigation potential with three obstacles between the swarm and
      the target.

Pairs are found through a cell list (scipy's cKDTree), never over all pairs."""
import argparse
import os
import sys

import numpy as np
from scipy.spatial import cKDTree


def pairs_within(points, radius):
    tree = cKDTree(points)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    if len(pairs) == 0:
        return pairs
    pairs = np.sort(pairs, axis=1)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order]


def main():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="kind", required=True)
    g = sub.add_parser("grid")
    g.add_argument("rows", type=int)
    g.add_argument("cols", type=int)
    g.add_argument("out")
    g.add_argument("--radius", type=float, default=1.5)
    s = sub.add_parser("swarm")
    s.add_argument("count", type=int)
    s.add_argument("out")
    s.add_argument("--seed", type=int, default=2005)
    for p in (g, s):
        p.add_argument("--steps", type=int, default=200)
        p.add_argument("--t-end", type=float, default=1.0)
    a = parser.parse_args()

    if a.kind == "grid":
        rows, cols = np.meshgrid(np.arange(a.rows), np.arange(a.cols), indexing="ij")
        points = np.column_stack([cols.ravel(), rows.ravel()]).astype(float)
        pairs = pairs_within(points, a.radius)
        target = [float(a.cols), float(a.rows)]
        potential = f'potential: {{ type = "quadratic"; target = [{target[0]!r}, {target[1]!r}]; }};\n'
        control = 'control: { law = "gradient"; gain = 1.0; damping = 2.0; };\n'
        formation = 'stiffness = 50.0; damping = 0.5;'
    else:
        rng = np.random.Generator(np.random.PCG64(a.seed))
        radius = 0.6 * float(np.sqrt(a.count))
        center = np.array([-(radius + 3.0), -(radius + 3.0)])
        points = []
        tree_points = np.empty((0, 2))
        attempts = 0
        while len(points) < a.count:
            attempts += 1
            if attempts > 1000 * a.count:
                sys.exit(f"make_grid.py: cannot place {a.count} robots")
            r = radius * np.sqrt(rng.random())
            phi = 2 * np.pi * rng.random()
            p = center + r * np.array([np.cos(phi), np.sin(phi)])
            if len(points) and np.min(np.hypot(*(tree_points - p).T)) < 0.8:
                continue
            points.append(p)
            tree_points = np.vstack([tree_points, p])
        points = np.array(points)
        pairs = pairs_within(points, 1.6)
        ws = 3.0 * (radius + 3.0) + 10.0
        potential = (
            'potential: { type = "navigation"; target = [6.0, 6.0]; kappa = 4.0;\n'
            f'  workspace = {{ center = [0.0, 0.0]; radius = {ws!r}; }};\n'
            '  obstacles = ( { center = [0.0, 0.0]; radius = 1.0; }, { center = [3.0, -2.0]; radius = 0.7; },\n'
            '                { center = [-2.5, 3.0]; radius = 0.9; } ); };\n')
        control = 'control: { law = "normalized"; gain = 4.0; damping = 3.0; };\n'
        formation = "stiffness = 60.0; damping = 0.5;"

    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    with open(a.out, "w") as out:
        out.write(f"# written by tests/neighbor/make_grid.py {' '.join(sys.argv[1:])}\n")
        out.write(f'simulation: {{ t_end = {a.t_end!r}; steps = {a.steps}; }};\n')
        out.write(potential)
        out.write(control)
        out.write(f'formation: {{ {formation} rest_length = "initial";\n  edges = (\n')
        out.write(",\n".join(f'    ["r{i}", "r{j}"]' for i, j in pairs.tolist()))
        out.write(" ); };\n")
        out.write("robots = (\n")
        out.write(",\n".join(f'  {{ name = "r{k}"; position = [{x!r}, {y!r}]; }}'
                             for k, (x, y) in enumerate(points.tolist())))
        out.write(" );\n")
    print(f"{a.out}: {len(points)} robots, {len(pairs)} edges")


if __name__ == "__main__":
    main()
