#!/usr/bin/env python3
"""Writes an apfsim configuration of an n x m grid of robots (spacing 1) whose formation
edges join every pair closer than a radius (1.5: the grid's sides and diagonals), as an
explicit edge list, until configurations can generate robots and edges themselves.

Masses cycle through 0.6, 0.8, 1.0, 1.2, 1.5 (unequal on purpose); the quadratic potential
pulls the grid to a target beside it with the gradient law.

    make_grid.py ROWS COLS [--radius R] [--stiffness K] [--damping KD] [--friction C]
                 [--t-end T] [--steps S] > grid.cfg
"""
import argparse
import math


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("rows", type=int)
    parser.add_argument("cols", type=int)
    parser.add_argument("--radius", type=float, default=1.5)
    parser.add_argument("--stiffness", type=float, default=1000.0)
    parser.add_argument("--damping", type=float, default=5.0, help="formation.damping k_d")
    parser.add_argument("--friction", type=float, default=2.0, help="control.damping c")
    parser.add_argument("--gain", type=float, default=1.0)
    parser.add_argument("--t-end", type=float, default=2.0)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--equal-masses", action="store_true")
    args = parser.parse_args()

    masses = [0.6, 0.8, 1.0, 1.2, 1.5]
    robots, edges = [], []
    for r in range(args.rows):
        for c in range(args.cols):
            k = r * args.cols + c
            mass = 1.0 if args.equal_masses else masses[(3 * r + c) % len(masses)]
            robots.append((f"g{r}_{c}", float(c), float(r), mass))
    for a in range(len(robots)):
        for b in range(a + 1, len(robots)):
            if math.dist(robots[a][1:3], robots[b][1:3]) < args.radius:
                edges.append((robots[a][0], robots[b][0]))
    print(f"# {args.rows} x {args.cols} grid, spacing 1, edges of length < {args.radius} "
          f"({len(edges)} edges); written by tests/numerics/make_grid.py")
    print(f"simulation: {{ t_start = 0.0; t_end = {args.t_end}; steps = {args.steps}; integrator = \"rk4\"; "
          f"coupling = \"stage\"; output_dir = \"out/grid\"; output_every = 1; }};")
    print(f"potential:  {{ type = \"quadratic\"; target = [{args.cols + 3.0}, {args.rows / 2.0}]; }};")
    print(f"control:    {{ law = \"gradient\"; gain = {args.gain}; damping = {args.friction}; }};")
    print(f"formation:  {{ stiffness = {args.stiffness}; damping = {args.damping}; rest_length = \"initial\";")
    print("              edges = (")
    print(",\n".join(f"                [\"{a}\", \"{b}\"]" for a, b in edges))
    print("              ); };")
    print("robots = (")
    print(",\n".join(f"  {{ name = \"{n}\"; position = [{x}, {y}]; mass = {m}; }}" for n, x, y, m in robots))
    print(");")


if __name__ == "__main__":
    main()
