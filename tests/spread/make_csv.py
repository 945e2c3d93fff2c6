#!/usr/bin/env python3
"""Writes a robots file (CSV) and its configuration for the spread file layout's tests
(tests/spread/CMakeLists.txt):

    make_csv.py DIR NAME [--bad LINE:KIND ...] [--rows N] [--steps N]

DIR/NAME.cfg's robots file is DIR/NAME.csv (named relatively); DIR/list/NAME.cfg holds
the same robots as a list, which is never spread (run from their folders as NAME.cfg,
the runs write the same files: Robot*.dat name their configuration). The file has a
header (20 bytes) and lines of exactly 64 bytes each: N robots (default 300) named by a
permutation of their indices (so names are not r<k>), on a jittered 15-column grid of
spacing 1 (fixed seed), with velocity and mass columns; a line of blanks after every 50th
robot, and every 7th line ending in CR LF. The fixed widths put known lines on the parts'
boundaries: with 300 robots (306 lines, 19604 bytes) on 4 ranks, lines 78, 154 and 231
hold bytes S/4, S/2 and 3S/4 (each is read by the rank it starts in), and 79, 155, 232
begin the parts of ranks 1, 2, 3; on 3 ranks, lines 103 and 205 hold S/3 and 2S/3.
--obstacle-at LINE: the navigation function with an obstacle where line LINE's robot
starts (after start = { ... }): the start-position check's message.
--bad LINE:KIND spoils robot line LINE: number (y = "1.0x"), mass (mass = "-1"), name
("bad name!"), fields (5 fields), duplicate=OTHER (the name of line OTHER's robot)."""
import argparse
import math
import pathlib
import random
import sys

WIDTH = 64
HEADER = "name,x,y,vx,vy,mass\n"


def rows_of(n):
    rng = random.Random(20051)
    order = list(range(n))
    rng.shuffle(order)
    robots = []
    for k in range(n):
        x = (k % 15) + rng.uniform(-0.2, 0.2)
        y = (k // 15) + rng.uniform(-0.2, 0.2)
        robots.append([f"n{order[k]:05d}", f"{x:.6f}", f"{y:.6f}", f"{rng.uniform(-0.1, 0.1):.6f}",
                       f"{rng.uniform(-0.1, 0.1):.6f}", f"{rng.uniform(1.0, 2.0):.6f}"])
    return robots


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("dir")
    parser.add_argument("name")
    parser.add_argument("--bad", action="append", default=[])
    parser.add_argument("--rows", type=int, default=300)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--obstacle-at", type=int, default=0,
                        help="the navigation function, an obstacle where this line's robot starts")
    args = parser.parse_args()
    robots = rows_of(args.rows)
    pristine = [list(r) for r in robots]
    lines = []  # (robot fields or None for a blank line)
    for k, robot in enumerate(robots):
        lines.append(robot)
        if (k + 1) % 50 == 0:
            lines.append(None)
    number_of = {}  # file line -> index into lines
    for i in range(len(lines)):
        number_of[i + 2] = i
    for bad in args.bad:
        line, kind = bad.split(":", 1)
        fields = lines[number_of[int(line)]]
        if fields is None:
            sys.exit(f"make_csv.py: line {line} is blank")
        if kind == "number":
            fields[2] = "1.0x"
        elif kind == "mass":
            fields[5] = "-1"
        elif kind == "name":
            fields[0] = "bad name!"
        elif kind == "fields":
            del fields[5]
        elif kind.startswith("duplicate="):
            fields[0] = lines[number_of[int(kind.split("=")[1])]][0]
        else:
            sys.exit(f"make_csv.py: unknown kind {kind}")
    text = [HEADER]
    for i, fields in enumerate(lines):
        end = "\r\n" if (i + 2) % 7 == 0 else "\n"
        body = "" if fields is None else ",".join(fields)
        line = body + " " * (WIDTH - len(end) - len(body)) + end
        assert len(line) == WIDTH, line
        text.append(line)
    folder = pathlib.Path(args.dir)
    config, csv = folder / f"{args.name}.cfg", folder / f"{args.name}.csv"
    (folder / "list").mkdir(parents=True, exist_ok=True)
    csv.write_text("".join(text), newline="")
    potential = 'potential = { type = "quadratic"; target = [3.0, 4.0]; };\ncontrol = { law = "gradient"; gain = 1.0; damping = 1.0; };'
    if args.obstacle_at:
        # start = { ... } below: turned by 0.3 about the centroid, then moved
        xy = [(float(r[1]), float(r[2])) for r in pristine]
        cx, cy = sum(p[0] for p in xy) / len(xy), sum(p[1] for p in xy) / len(xy)
        x, y = float(lines[number_of[args.obstacle_at]][1]), float(lines[number_of[args.obstacle_at]][2])
        c, s_ = math.cos(0.3), math.sin(0.3)
        ox, oy = cx + c * (x - cx) - s_ * (y - cy) + 0.5, cy + s_ * (x - cx) + c * (y - cy) - 0.25
        potential = (f'potential = {{ type = "navigation"; target = [7.0, 30.0]; kappa = 2.0;\n'
                     f'  workspace = {{ center = [7.0, 10.0]; radius = 40.0; }};\n'
                     f'  obstacles = ( {{ center = [{ox:.6f}, {oy:.6f}]; radius = 0.3; }} ); }};\n'
                     'control = { law = "normalized"; gain = 1.0; damping = 1.0; };')
    common = f"""simulation = {{ t_end = 1.0; steps = {args.steps}; output_every = 5; exchange = "neighbor"; }};
{potential}
formation = {{ stiffness = 2.0; damping = 0.1; edges = {{ type = "radius"; radius = 1.5; }}; rest_length = "initial"; }};
start = {{ offset = [0.5, -0.25]; rotation = 0.3; }};
"""
    # the same robots as a list: never spread (every rank holds the whole swarm)
    listed = ",\n".join(f'  {{ name = "{r[0]}"; position = [{r[1]}, {r[2]}]; velocity = [{r[3]}, {r[4]}]; mass = {r[5]}; }}'
                        for r in pristine)
    (folder / "list" / f"{args.name}.cfg").write_text(
        f"# the robots of {csv.name} as a list (tests/spread/make_csv.py)\n{common}robots = (\n{listed}\n);\n")
    config.write_text(f"""# a spread file layout: {args.rows} robots from {csv.name} (tests/spread/make_csv.py)
{common}robots = {{ layout = "file"; path = "{csv.name}"; }};
""")
    return 0


if __name__ == "__main__":
    sys.exit(main())
