#!/usr/bin/env python3
"""Checks of apfsim --sweep (issue 16), each a subcommand; prints "sweep_check NAME: N passed,
0 failed" and exits 0 when every check holds.

  identity  a sweep's rows against standalone runs of CONFIG with the same --sets: every
            figure of their summary.json the table carries, exactly; arrived and t_arrival
            recomputed here from the standalone run's Robot*.dat files (the centroid at
            every row, as %.17g numbers)
  same      the tables of several sweep directories equal, wall_s aside
  values    the varied columns recomputed here from the sweep file (product/zip order,
            linear/log spacing, SplitMix64 draws of the random keys)
  statuses  a sweep's statuses are the given list, member by member
  start     the start setting: every robot turned about the centroid, then moved
            (apfsim --check's positions against the same arithmetic here)
  resume    SIGINT to every rank once sweep.csv holds --after rows and a member waits at
            its start (--hold-shim: tests/sweep/hold_shim.c; members --hold-from on wait
            for the signal, so that the sweep cannot have ended first), then --resume: the stopped
            sweep.json has members_done < members (the precondition), exit 130, the
            resumed table equals an uninterrupted sweep's (wall_s aside)

Commands are given after "--" as the mpirun prefix (e.g. mpiexec -n 2 build/apfsim)."""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

FAILURES: list[str] = []
PASSED = [0]


def check(condition, what):
    if condition:
        PASSED[0] += 1
    else:
        FAILURES.append(what)
        print(f"FAIL: {what}")


def read_table(directory):
    with open(Path(directory) / "sweep.csv", newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def run(command, **kw):
    done = subprocess.run(command, capture_output=True, text=True, **kw)
    return done


# ---------------------------------------------------------------------------------------
# values: the members recomputed from the sweep file
# ---------------------------------------------------------------------------------------

MASK = (1 << 64) - 1


def mix64(z):
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def uniform(seed, member, draw):
    """SplitMix64 (Steele, Lea, Flood 2014) from mix(seed ^ mix(member + 1)): output draw."""
    state = mix64(seed ^ mix64(member + 1))
    state = (state + 0x9E3779B97F4A7C15 * (draw + 1)) & MASK
    return (mix64(state) >> 11) * 2.0 ** -53


def expected_members(resolved):
    """Every member's varied numbers from sweep.json's resolved sweep (axes, random)."""
    axes, random = resolved["axes"], resolved["random"]
    samples, seed = resolved["samples"], resolved["seed"]
    if resolved["combine"] == "zip":
        points = [[a["values"][p] for a in axes] for p in range(len(axes[0]["values"]) if axes else 1)]
    else:
        points = [[]]
        for a in axes:
            points = [p + [v] for p in points for v in a["values"]]
    members = []
    for k in range(len(points) * samples):
        values = []
        for v in points[k // samples]:
            values += list(v) if isinstance(v, list) else [v]
        draw = 0
        for r in random:
            lo = r["lower"] if isinstance(r["lower"], list) else [r["lower"]]
            hi = r["upper"] if isinstance(r["upper"], list) else [r["upper"]]
            for a, b in zip(lo, hi):
                u = uniform(seed, k, draw)
                draw += 1
                values.append(a + (b - a) * u if b > a else a)
        members.append(values)
    return members


def spaced(spec):
    """An axis given by from, to, count (and spacing) as written in the sweep file."""
    n, a, b = spec["count"], spec["from"], spec["to"]
    out = []
    for i in range(n):
        f = i / (n - 1) if n > 1 else 0.0
        v = a * (b / a) ** f if spec.get("spacing") == "log" else a + (b - a) * f
        out.append(a if i == 0 else b if i == n - 1 else v)
    return out


def cmd_values(args):
    info = json.loads((Path(args.dir) / "sweep.json").read_text())
    resolved = info["resolved"]
    # the axes given by ranges: their values from the ends, as the file states them
    for given in json.loads(args.ranges or "[]"):
        axis = next(a for a in resolved["axes"] if a["key"] == given["key"])
        check(axis["values"] == spaced(given), f"{given['key']}: values {axis['values']} != {spaced(given)}")
    header, rows = read_table(args.dir)
    varied = header[1:header.index("status")]
    members = expected_members(resolved)
    check(len(rows) == len(members), f"{len(rows)} rows, expected {len(members)}")
    for row, values in zip(rows, members):
        got = [float(x) for x in row[1:1 + len(varied)]]
        check(got == [float(v) for v in values], f"member {row[0]}: {got} != {values}")
    for key, lo, hi in json.loads(args.bounds or "[]"):
        col = [float(r[header.index(key)]) for r in rows]
        check(all(lo <= x < hi for x in col), f"{key}: values outside [{lo}, {hi})")
        check(len(set(col)) == len(col), f"{key}: repeated draws")


# ---------------------------------------------------------------------------------------
# identity: rows against standalone runs
# ---------------------------------------------------------------------------------------

def member_sets(header, row, kinds):
    """The --sets of a row's varied values (a vector's columns key[0], key[1] (, key[2])
    joined), as the table holds them."""
    varied = header[1:header.index("status")]
    sets, i = [], 0
    while i < len(varied):
        name = varied[i]
        if name.endswith("[0]"):
            key = name[:-3]
            width = 3 if i + 2 < len(varied) and varied[i + 2] == f"{key}[2]" else 2
            sets.append(f"{key}=[{', '.join(row[1 + i + c] for c in range(width))}]")
            i += width
        else:
            sets.append(f"{name}={row[1 + i]}")
            i += 1
    return sets


def arrival_from_files(directory, names, target, radius):
    """(inside at the last row, t of the first row of the last stretch inside); in the
    plane (t x vx y vy) or in R^3 (t x vx y vy z vz: the target has three components)."""
    columns = []
    for name in names:
        rows = [ln.split() for ln in (Path(directory) / f"Robot{name}.dat").read_text().splitlines()
                if ln.strip() and not ln.startswith("#")]
        columns.append(rows)
    inside, entered = False, math.nan
    n = len(names)
    axes = [1, 3, 5][:len(target)]
    for k in range(len(columns[0])):
        centroid = [sum(float(rows[k][a]) for rows in columns) / n for a in axes]
        d = math.hypot(*(c - t for c, t in zip(centroid, target)))
        if d <= radius and not inside:
            entered = float(columns[0][k][0])
        inside = d <= radius
    return inside, entered


def number(text):
    return float(text) if text != "" else None


def cmd_identity(args, prefix):
    header, rows = read_table(args.dir)
    info = json.loads((Path(args.dir) / "sweep.json").read_text())
    radius = info["resolved"]["arrival_radius"]
    check(len(rows) == info["members"], f"{len(rows)} rows of {info['members']} members")
    col = {name: i for i, name in enumerate(header)}
    arrived_any = False
    for row in rows:
        out = Path(args.work) / f"member{row[0]}"
        command = prefix + ["-q", "--overwrite", args.config, "-o", str(out)]
        for s in args.set + member_sets(header, row, None):
            command += ["--set", s]
        done = run(command, timeout=600)
        summary = json.loads((out / "summary.json").read_text())
        k = row[0]
        check(row[col["status"]] in ("completed", "collision", "left_workspace", "non_finite", "robot_collision"),
              f"member {k}: status {row[col['status']]}")
        check((summary["status"] == "completed") == (row[col["status"]] == "completed"),
              f"member {k}: standalone {summary['status']}, table {row[col['status']]}")
        check(done.returncode == (0 if summary["status"] == "completed" else 1), f"member {k}: exit {done.returncode}")
        check(row[col["reason"]] == summary["reason"].replace("\n", "; "), f"member {k}: reason {row[col['reason']]!r} != {summary['reason']!r}")
        figures = {"steps": summary["steps_done"], "t": summary["t_reached"],
                   "final_distance": summary["centroid_distance"],
                   "max_formation_error": (summary["formation_error"] or {}).get("max"),
                   "min_obstacle_clearance": (summary["obstacle_clearance"] or {}).get("min"),
                   "min_workspace_clearance": (summary["workspace_clearance"] or {}).get("min"),
                   "min_robot_separation": ((summary["robot_contact"] or {}).get("min_separation") or {}).get("min"),
                   "saturated_stages": summary["saturated_stages"]}
        for name, value in figures.items():
            got = number(row[col[name]])
            check(got == value, f"member {k}: {name} {got!r} != summary.json's {value!r}")
        names = [ln.split()[0] for ln in (out / "robots.dat").read_text().splitlines()
                 if ln.strip() and not ln.startswith("#")]
        inside, entered = arrival_from_files(out, names, summary["target"], radius)
        arrived = inside and summary["status"] == "completed"
        arrived_any |= arrived
        check(row[col["arrived"]] == ("true" if arrived else "false"), f"member {k}: arrived {row[col['arrived']]}")
        check(number(row[col["t_arrival"]]) == (entered if arrived else None),
              f"member {k}: t_arrival {row[col['t_arrival']]!r}, from the files {entered!r}")
    if args.need_arrival:
        check(arrived_any, "no member arrived (the test would not test t_arrival)")


# ---------------------------------------------------------------------------------------
# same, statuses
# ---------------------------------------------------------------------------------------

def without_wall(directory):
    header, rows = read_table(directory)
    w = header.index("wall_s")
    return header, [r[:w] + r[w + 1:] for r in rows]


def cmd_same(args):
    first = without_wall(args.dirs[0])
    check(len(first[1]) > 0, f"{args.dirs[0]}: no rows")
    for d in args.dirs[1:]:
        other = without_wall(d)
        check(other[0] == first[0], f"{d}: header differs")
        check(len(other[1]) == len(first[1]), f"{d}: {len(other[1])} rows, {args.dirs[0]} {len(first[1])}")
        for a, b in zip(first[1], other[1]):
            check(a == b, f"{d}: member {b[0]} differs:\n  {a}\n  {b}")


def cmd_statuses(args):
    header, rows = read_table(args.dir)
    col = header.index("status")
    got = [r[col] for r in rows]
    check(got == args.expect, f"statuses {got} != {args.expect}")
    reasons = [r[header.index("reason")] for r in rows]
    for status, reason in zip(got, reasons):
        check(status != "invalid" or "expected a position in free space" in reason,
              f"invalid member's reason: {reason!r}")
        check(status != "collision" or " hit obstacle " in reason, f"collision's reason: {reason!r}")
    info = json.loads((Path(args.dir) / "sweep.json").read_text())
    for status in set(args.expect):
        check(info["counts"][status] == args.expect.count(status), f"sweep.json counts[{status}]")


# ---------------------------------------------------------------------------------------
# resume
# ---------------------------------------------------------------------------------------

def apfsim_pids(parent, program):
    """The processes of program below mpirun (pid parent): tests/restart's."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "restart"))
    from restart_check import apfsim_pids as below_mpirun
    return below_mpirun(parent, program)


def cmd_resume(args, prefix):
    import shutil
    stopped = Path(args.dir)
    shutil.rmtree(stopped, ignore_errors=True)
    shutil.rmtree(args.reference, ignore_errors=True)
    # the stopped sweep's ranks with the shim (env runs the program with it, not mpirun);
    # its cue next to DIR
    program = prefix.index("--sweep") - 1
    flag = Path(f"{stopped}.waiting")
    flag.unlink(missing_ok=True)
    command = (prefix[:program] + ["env", f"LD_PRELOAD={args.hold_shim}",
                                   f"APFSIM_HOLD_MEMBERS={stopped / 'members'}",
                                   f"APFSIM_HOLD_FROM={args.hold_from}", f"APFSIM_HOLD_FLAG={flag}"]
               + prefix[program:] + ["--overwrite", "-o", str(stopped)])
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    table = stopped / "sweep.csv"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and process.poll() is None:
        try:
            if flag.exists() and len(table.read_text().splitlines()) - 1 >= args.after:
                break
        except OSError:
            pass
        time.sleep(0.02)
    check(flag.exists(), f"no member waited at its start (members {args.hold_from} on, {flag})")
    check(process.poll() is None, "the sweep ended before it was signalled (a waiting member cannot end)")
    # every rank, as a terminal's Ctrl-C reaches them (mpirun would pass a signal to it on
    # only odls_base_sigkill_timeout seconds later, as SIGTERM, and SIGKILL as long after)
    ranks = apfsim_pids(process.pid, Path(prefix[program]).name)
    check(len(ranks) == 2, f"apfsim ranks below mpirun: {ranks}")
    for pid in ranks:
        os.kill(pid, signal.SIGINT)
    # the waiting members go on once their rank's handler has run; the sweep stops after them
    out, err = process.communicate(timeout=300)
    check(process.returncode == 130, f"stopped sweep: exit {process.returncode} (expected 130); {err[-2000:]}")
    info = json.loads((stopped / "sweep.json").read_text())
    check(0 < info["members_done"] < info["members"],
          f"precondition: members_done {info['members_done']} of {info['members']}")
    check(info["status"] == "interrupted" and info["exit_status"] == 130, "sweep.json: interrupted, 130")
    check("stopped by SIGINT" in err, f"no stop message: {err[-500:]}")
    header, rows = read_table(stopped)
    check(len(rows) == info["members_done"], "the table holds every completed member")
    check(not (stopped / "sweep.pending.csv").exists(), "sweep.pending.csv left")
    done = run(prefix + ["--resume", "-o", str(stopped)], timeout=600)
    check(done.returncode == 0, f"--resume: exit {done.returncode}: {done.stderr[-2000:]}")
    info = json.loads((stopped / "sweep.json").read_text())
    check(info["members_done"] == info["members"], "the resumed sweep is complete")
    check(info["members_run"] == info["members"] - len(rows), f"--resume ran {info['members_run']} members, "
          f"expected the {info['members'] - len(rows)} missing")
    full = Path(args.reference)
    done = run(prefix + ["--overwrite", "-o", str(full)], timeout=600)
    check(done.returncode == 0, f"uninterrupted sweep: exit {done.returncode}")
    args.dirs = [str(full), str(stopped)]
    cmd_same(args)


# ---------------------------------------------------------------------------------------
# start: the start setting moves the robots (rotation about the centroid, then offset)
# ---------------------------------------------------------------------------------------

def positions(apfsim, config, sets, work):
    """The robots' initial positions as the run made them: DIR/robots.dat of a 1-step run
    (numbers in the shortest form that reads back to the same double)."""
    out = Path(work) / "start_run"
    command = [apfsim, "-q", "--overwrite", config, "-o", str(out), "--set", "simulation.steps=1", "--set", "simulation.t_end=0.001"]
    command += [a for s in sets for a in ("--set", s)]
    done = run(command, timeout=60)
    check(done.returncode == 0, f"{' '.join(command)}: exit {done.returncode}: {done.stderr}")
    rows = [ln.split() for ln in (out / "robots.dat").read_text().splitlines()
            if ln.strip() and not ln.startswith("#")]
    return [(float(r[1]), float(r[2])) for r in rows]


def cmd_start(args, prefix):
    base = positions(prefix[0], args.config, [], args.work)
    check(len(base) >= 2, "no robots read from --check")
    cx = sum(x for x, _ in base) / len(base)
    cy = sum(y for _, y in base) / len(base)
    a, dx, dy = args.rotation, args.offset[0], args.offset[1]
    expected = [(cx + math.cos(a) * (x - cx) - math.sin(a) * (y - cy) + dx,
                 cy + math.sin(a) * (x - cx) + math.cos(a) * (y - cy) + dy) for x, y in base]
    moved = positions(prefix[0], args.config, [f"start.rotation={a!r}", f"start.offset=[{dx!r}, {dy!r}]"], args.work)
    check(len(moved) == len(base), "robot count")
    for (x, y), (ex, ey) in zip(moved, expected):
        check(abs(x - ex) < 1e-12 and abs(y - ey) < 1e-12, f"moved to ({x}, {y}), expected ({ex}, {ey})")
    # the pairwise distances are kept (a rigid motion)
    for i in range(len(base)):
        for j in range(i):
            d0 = math.dist(base[i], base[j])
            check(abs(math.dist(moved[i], moved[j]) - d0) < 1e-12, f"distance {i}-{j} changed")
    shifted = positions(prefix[0], args.config, [f"start.offset=[{dx!r}, {dy!r}]"], args.work)
    check(shifted == [(x + dx, y + dy) for x, y in base], "offset alone: x + dx exactly")
    check(positions(prefix[0], args.config, ["start.rotation=0.0"], args.work) == base, "no change: the positions to the bit")


def main():
    argv = sys.argv[1:]
    prefix = []
    if "--" in argv:
        i = argv.index("--")
        argv, prefix = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="name", required=True)
    p = sub.add_parser("identity")
    p.add_argument("dir")
    p.add_argument("work")
    p.add_argument("config")
    p.add_argument("--set", action="append", default=[])
    p.add_argument("--need-arrival", action="store_true")
    p = sub.add_parser("same")
    p.add_argument("dirs", nargs="+")
    p = sub.add_parser("values")
    p.add_argument("dir")
    p.add_argument("--ranges")
    p.add_argument("--bounds")
    p = sub.add_parser("statuses")
    p.add_argument("dir")
    p.add_argument("expect", nargs="+")
    p = sub.add_parser("start")
    p.add_argument("config")
    p.add_argument("work")
    p.add_argument("--rotation", type=float, default=0.7)
    p.add_argument("--offset", type=float, nargs=2, default=[0.25, -0.5])
    p = sub.add_parser("resume")
    p.add_argument("dir")
    p.add_argument("reference")
    p.add_argument("--after", type=int, default=3)
    p.add_argument("--hold-shim", required=True, help="tests/sweep/hold_shim.c's library")
    p.add_argument("--hold-from", type=int, required=True, help="the first member that waits")
    args = ap.parse_args(argv)
    if args.name == "identity":
        cmd_identity(args, prefix)
    elif args.name == "same":
        cmd_same(args)
    elif args.name == "values":
        cmd_values(args)
    elif args.name == "statuses":
        cmd_statuses(args)
    elif args.name == "start":
        cmd_start(args, prefix)
    else:
        cmd_resume(args, prefix)
    print(f"sweep_check {args.name}: {PASSED[0]} passed, {len(FAILURES)} failed")
    return 1 if FAILURES or PASSED[0] == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
