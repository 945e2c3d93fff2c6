#!/usr/bin/env python3
"""Checks DIR/summary.json (docs/output.md, "summary.json") against what the run wrote.

    check_summary.py run DIR --config CFG --ranks N --steps S --status WORD --exit-status K
                     [--exchange KIND] [--reason REGEX] [--records RECORDS] [--quiet-log LOG]
        summary.json parses (json.load); status, exit_status and reason are the ones claimed;
        exchange.kind is KIND (--exchange, default allgather) and its per-rank figures add up;
        with --records (tests/rank_record.sh's directory) every rank's own exit status is
        the summary's exit_status; steps_planned is S (and steps_done too when completed);
        every per-rank array has N values; the largest formation error with its edge, robots
        and time, and the smallest obstacle and workspace clearances with their robot and
        time, equal what this script computes from the Robot*.dat rows (output_every = 1, so
        the rows are every step the run checked) and the config's edges and obstacles read
        with libconf; when completed, the final centroid is the mean of the files' last
        rows (1e-12). --quiet-log: the run's output (run_check.py --log) holds no summary
        text.
    check_summary.py same DIR DIR [DIR ...]
        the summaries agree in every figure (1e-12 relative) but the timings, the output
        directory and what depends on the number of ranks; the budget's figures to 1e-9
        relative (they are reduced over ranks), its largest residual to 1e-6 absolute and
        not where it peaks (rounding-sized, so rounding decides).
    check_summary.py kind DIR STATUS FAILURE EXIT_STATUS REASON
        summary.json parses and says how the run ended: status, failure kind, exit status,
        and a reason matching REGEX (a run whose figures overflowed: nothing else is looked
        at).
    check_summary.py none DIR
        there is no summary.json file (the run could not write it) and no summary.json.tmp.
    check_summary.py strings DIR
        the file tests/summary/summary_writer.c wrote: strings escaped (quotes, backslashes,
        newlines, control characters; UTF-8 kept, other bytes as U+FFFD), NaN and
        infinities as null.
    check_summary.py output DIR FORMAT ROWS
        summary.json parses, completed, and names the output format FORMAT ("text", "hdf5",
        "none"), its files and ROWS rows written (none: null), and the energy budget (null
        with "none", which opens none).
Every summary.json is read as strict JSON: UTF-8, and NaN or Infinity (which json.load
would take) is a failure.
Prints one line per check and "check_summary: P passed, F failed"; exit status 1 on a failure.
"""
import argparse
import glob
import json
import math
import os
import re
import sys

import libconf

RESULTS = {"passed": 0, "failed": 0}


def check(what, ok, detail=""):
    RESULTS["passed" if ok else "failed"] += 1
    print(f"{'ok' if ok else 'FAIL'}: {what}" + (f" ({detail})" if detail else ""))
    return ok


def close(a, b, tol):
    """a and b agree to tol, relative above 1 and absolute below"""
    return a is not None and b is not None and abs(a - b) <= tol * max(1.0, abs(a), abs(b))


def relative(a, b, tol):
    """a and b agree to tol relative to their size (small figures too)"""
    return a is not None and b is not None and abs(a - b) <= tol * max(abs(a), abs(b))


def no_constant(name):
    raise ValueError(f"{name} in summary.json: JSON has no such number (apfsim writes null)")


def load(directory):
    """summary.json as strict JSON: UTF-8, and no NaN or Infinity (which json.load takes)"""
    path = os.path.join(directory, "summary.json")
    with open(path, encoding="utf-8", errors="strict") as handle:
        return json.load(handle, parse_constant=no_constant)


def check_strings(args):
    """the file of tests/summary/summary_writer.c: escaped strings and null numbers"""
    summary = load(args.dir)
    check("summary.json parses (strict UTF-8, no NaN)", True)
    check("a path with quotes, a backslash and a tab", summary["config"] == 'dir with "quotes"/back\\slash/tab\there.cfg',
          repr(summary["config"]))
    reason = ('line one\nline "two"\r\x01\x1f\x7f caf\u00e9 \u20ac \U0001f642 bad \ufffd\ufffd overlong '
              '\ufffd\ufffd surrogate \ufffd\ufffd\ufffd end')
    check("the reason: newlines, quotes, control characters, UTF-8 kept, other bytes U+FFFD",
          summary["reason"] == reason, f"{summary['reason']!r} vs {reason!r}")
    check("status failed, failure collision, exit_status 1", summary["status"] == "failed"
          and summary["failure"] == "collision" and summary["exit_status"] == 1)
    check("NaN and infinities are null", summary["h"] is None and summary["wall_seconds"] is None
          and summary["steps_per_second"] is None and summary["timers"]["total"]["per_rank"] == [1.5, None])
    check("-0 and 0.1 read back", summary["centroid"] == [0.1, -0.0] and math.copysign(1, summary["centroid"][1]) < 0)
    check("a NaN formation error is null", summary["formation_error"] is None)
    check("a robot name with a quote", summary["obstacle_clearance"]["robot"] == 'r"1')
    check("no budget, output none", summary["energy_budget"] is None and summary["output"]["rows_written"] is None
          and summary["output"]["format"] == "none")
    check("no summary.json.tmp left", not os.path.exists(os.path.join(args.dir, "summary.json.tmp")))


def read_rows(path):
    rows = []
    with open(path) as handle:
        for line in handle:
            if line.startswith("#") or not line.strip():
                continue
            rows.append([float(v) for v in line.split()])  # t x vx y vy
    return rows


def config_geometry(path):
    """robots (names in index order), edges (index pairs), rest lengths or "initial",
    obstacles, workspace, from the config itself (not from apfsim's output)"""
    with open(path) as handle:
        cfg = libconf.load(handle)
    names = [robot["name"] for robot in cfg["robots"]]
    formation = cfg.get("formation", {})
    edges = formation.get("edges", "complete")
    if edges == "complete":
        pairs = [(i, j) for i in range(len(names)) for j in range(i + 1, len(names))]
    else:
        pairs = [(names.index(a), names.index(b)) for a, b in edges]
    potential = cfg["potential"]
    obstacles = [(o["center"][0], o["center"][1], o["radius"]) for o in potential.get("obstacles", ())]
    workspace = potential.get("workspace")
    if workspace is not None:
        center = workspace.get("center", [0.0, 0.0])
        workspace = (center[0], center[1], workspace["radius"])
    return names, pairs, formation.get("rest_length", "initial"), obstacles, workspace


def check_run(args):
    summary = load(args.dir)
    check("summary.json parses", True)
    check(f"status is {args.status!r}", summary["status"] == args.status, repr(summary["status"]))
    failure = args.failure or args.status  # completed, interrupted: the kind is the status
    check(f"failure is {failure!r}", summary["failure"] == failure, repr(summary["failure"]))
    check(f"exit_status is {args.exit_status}", summary["exit_status"] == args.exit_status,
          repr(summary["exit_status"]))
    if args.reason:
        check(f"reason matches {args.reason!r}", re.search(args.reason, summary["reason"]) is not None,
              repr(summary["reason"]))
    if args.records:
        for status_file in sorted(glob.glob(os.path.join(args.records, "rank*.status"))):
            with open(status_file) as handle:
                status = int(handle.read().strip())
            check(f"{os.path.basename(status_file)}: the rank exited with the summary's exit_status",
                  status == summary["exit_status"], f"{status} vs {summary['exit_status']}")
    check(f"ranks is {args.ranks}", summary["ranks"] == args.ranks, repr(summary["ranks"]))
    check(f"steps_planned is {args.steps}", summary["steps_planned"] == args.steps, repr(summary["steps_planned"]))
    if args.status == "completed":
        check(f"steps_done is {args.steps}", summary["steps_done"] == args.steps, repr(summary["steps_done"]))
        check("t_reached is t_end", summary["t_reached"] == summary["t_end"])
    else:
        check("steps_done < steps_planned", summary["steps_done"] < summary["steps_planned"])
    per_rank = {f"timers.{name}.{field}": timer[field] for name, timer in summary["timers"].items()
                for field in ("per_rank", "calls_per_rank")}
    per_rank["exchange.ghosts.per_rank"] = summary["exchange"]["ghosts"]["per_rank"]
    per_rank["exchange.bytes_sent_per_step.per_rank"] = summary["exchange"]["bytes_sent_per_step"]["per_rank"]
    check("the timers are total, compute, exchange, checks, output",
          list(summary["timers"]) == ["total", "compute", "exchange", "checks", "output"], str(list(summary["timers"])))
    for name, values in per_rank.items():
        check(f"{name} has {args.ranks} values", isinstance(values, list) and len(values) == args.ranks, str(values))
    for name, timer in summary["timers"].items():
        values = timer["per_rank"]
        check(f"timers.{name}: min / avg / max of per_rank",
              close(timer["min"], min(values), 1e-12) and close(timer["max"], max(values), 1e-12)
              and close(timer["avg"], sum(values) / len(values), 1e-9))
    check("wall_seconds is the total timer's max", summary["wall_seconds"] == summary["timers"]["total"]["max"])
    exchange = summary["exchange"]
    check(f"exchange.kind is {args.exchange!r}", exchange["kind"] == args.exchange, repr(exchange["kind"]))
    for name in ("ghosts", "bytes_sent_per_step"):
        spread = exchange[name]
        values = spread["per_rank"]
        check(f"exchange.{name}: min / avg / max of per_rank",
              close(spread["min"], min(values), 1e-12) and close(spread["max"], max(values), 1e-12)
              and close(spread["avg"], sum(values) / len(values), 1e-12), str(spread))
    check("exchange.ghosts_total is the sum of ghosts.per_rank",
          exchange["ghosts_total"] == sum(exchange["ghosts"]["per_rank"]))

    names, pairs, rest_spec, obstacles, workspace = config_geometry(args.config)
    rows = [read_rows(os.path.join(args.dir, f"Robot{name}.dat")) for name in names]
    n_rows = min(len(r) for r in rows)
    check(f"every Robot file holds steps_done + 1 = {summary['steps_done'] + 1} rows",
          all(len(r) == summary["steps_done"] + 1 for r in rows), str([len(r) for r in rows]))
    if rest_spec == "initial":
        rest = [math.sqrt((rows[i][0][1] - rows[j][0][1]) ** 2 + (rows[i][0][3] - rows[j][0][3]) ** 2)
                for i, j in pairs]
    else:
        rest = [float(rest_spec)] * len(pairs)
    # the largest | |r_ij| - d_ij | over every step (row) and edge: the first one wins ties
    best, at = -1.0, None
    for k in range(n_rows):
        for e, (i, j) in enumerate(pairs):
            dx, dy = rows[i][k][1] - rows[j][k][1], rows[i][k][3] - rows[j][k][3]
            error = abs(math.sqrt(dx * dx + dy * dy) - rest[e])
            if error > best:
                best, at = error, (e, k)
    f = summary["formation_error"]
    e, k = at
    check("formation_error.max is the rows' (1e-12 relative)", relative(f["max"], best, 1e-12), f"{f['max']!r} vs {best!r}")
    check("formation_error.edge and robot_indices", f["edge"] == e and f["robot_indices"] == list(pairs[e]),
          f"{f['edge']} {f['robot_indices']} vs {e} {list(pairs[e])}")
    check("formation_error.robots", f["robots"] == [names[pairs[e][0]], names[pairs[e][1]]], str(f["robots"]))
    check("formation_error.step and t", f["step"] == k and f["t"] == rows[0][k][0],
          f"{f['step']} {f['t']!r} vs {k} {rows[0][k][0]!r}")
    check("formation_error.rest_length and relative",
          relative(f["rest_length"], rest[e], 1e-12) and relative(f["relative"], f["max"] / rest[e], 1e-12))

    # the smallest clearances (distance to an obstacle's boundary, to the workspace's)
    def clearance(distance_of, label, key):
        best, at = math.inf, None
        for k in range(n_rows):
            for i in range(len(names)):
                value = distance_of(rows[i][k][1], rows[i][k][3])
                if value < best:
                    best, at = value, (i, k)
        c = summary[key]
        if at is None:
            check(f"{key} is null ({label})", c is None, repr(c))
            return
        i, k = at
        check(f"{key}.min is the rows' (1e-12 relative)", c is not None and relative(c["min"], best, 1e-12),
              f"{c and c['min']!r} vs {best!r}")
        if c is not None:
            check(f"{key}: robot, index, step and t",
                  c["robot"] == names[i] and c["robot_index"] == i and c["step"] == k and c["t"] == rows[0][k][0],
                  f"{c['robot']} {c['robot_index']} {c['step']} {c['t']!r} vs {names[i]} {i} {k} {rows[0][k][0]!r}")

    def to_obstacles(x, y):
        return min((math.sqrt((x - cx) ** 2 + (y - cy) ** 2) - r for cx, cy, r in obstacles), default=math.inf)

    clearance(lambda x, y: to_obstacles(x, y) if obstacles else math.inf, "no obstacles", "obstacle_clearance")
    if workspace:
        clearance(lambda x, y: workspace[2] - math.sqrt((x - workspace[0]) ** 2 + (y - workspace[1]) ** 2),
                  "workspace", "workspace_clearance")
    else:
        check("workspace_clearance is null (no workspace)", summary["workspace_clearance"] is None)

    if args.status == "completed":
        # the robots' state at the end is the last row of each file
        mean = [sum(r[-1][1] for r in rows) / len(rows), sum(r[-1][3] for r in rows) / len(rows)]
        c = summary["centroid"]
        check("centroid is the mean of the last rows (1e-12)", close(c[0], mean[0], 1e-12) and close(c[1], mean[1], 1e-12),
              f"{c} vs {mean}")
        t = summary["target"]
        check("centroid_distance", close(summary["centroid_distance"], math.hypot(c[0] - t[0], c[1] - t[1]), 1e-12))
    out = summary["output"]
    check("output: directory, format and rows", os.path.samefile(out["directory"], args.dir) and out["format"] == "text"
          and out["rows_written"] == n_rows, f"{out['directory']} {out['format']} {out['rows_written']}")
    if args.quiet_log:
        with open(args.quiet_log, errors="replace") as handle:
            text = handle.read()
        check("-q: no summary text in the output", "final centroid" not in text and "timers " not in text)


def check_output(args):
    summary = load(args.dir)
    check("summary.json parses, completed", summary["status"] == "completed" and summary["exit_status"] == 0)
    out = summary["output"]
    check(f"output.format is {args.format!r}", out["format"] == args.format, repr(out["format"]))
    files = {"text": ["Robot<name>.dat", "robots.dat", "edges.dat", "run.cfg", "diagnostics.dat", "summary.json"],
             "hdf5": ["trajectory.h5", "trajectory.xdmf", "run.cfg", "diagnostics.dat", "summary.json"],
             "none": ["run.cfg", "diagnostics.dat", "summary.json"]}[args.format]
    if not args.diagnostics:  # simulation.diagnostics = false: no diagnostics.dat, no budget
        files = [name for name in files if name != "diagnostics.dat"]
    check("output.files", out["files"] == files, str(out["files"]))
    for name in files:
        if "<" not in name:
            check(f"{name} is in the directory", os.path.isfile(os.path.join(args.dir, name)))
    rows = None if args.format == "none" else args.rows
    check(f"output.rows_written is {rows}", out["rows_written"] == rows, repr(out["rows_written"]))
    budget = summary["energy_budget"]
    if not args.diagnostics:
        check("energy_budget is null (simulation.diagnostics = false)", budget is None, repr(budget))
    else:  # any output format, "none" too
        check("energy_budget has a row per output row", budget is not None and budget["rows"] == args.rows
              and out["diagnostics_rows"] == args.rows, repr(budget))
    check("no summary.json.tmp left", not os.path.exists(os.path.join(args.dir, "summary.json.tmp")))


# what depends on the ranks, or is a measured time: not compared
RANK_DEPENDENT = {"ranks", "wall_seconds", "steps_per_second", "us_per_robot_step", "robot_stages_per_second",
                  "timers", "exchange"}


def compare(a, b, path, tol):
    if isinstance(a, dict) and isinstance(b, dict):
        ok = check(f"{path or 'top'}: the same keys", list(a) == list(b), f"{list(a)} vs {list(b)}")
        for key in a:
            if key in b and not (path == "" and key in RANK_DEPENDENT) and not (path == "output" and key == "directory"):
                compare(a[key], b[key], f"{path}.{key}" if path else key, 1e-9 if path == "energy_budget" else tol)
        return ok
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return all(compare(x, y, f"{path}[{n}]", tol) for n, (x, y) in enumerate(zip(a, b)))
    if isinstance(a, float) or isinstance(b, float):
        if path == "energy_budget.max_relative_residual":  # rounding-sized: to 1e-6 absolute
            return check(path, close(a, b, 1e-6), f"{a!r} vs {b!r}")
        if path == "energy_budget.max_relative_residual_t":  # where rounding peaks: not compared
            return True
        return check(path, a == b or relative(a, b, tol), f"{a!r} vs {b!r}")
    return check(path, a == b, f"{a!r} vs {b!r}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run")
    run.add_argument("dir")
    run.add_argument("--config", required=True)
    run.add_argument("--ranks", type=int, required=True)
    run.add_argument("--steps", type=int, required=True)
    run.add_argument("--status", required=True, choices=("completed", "failed", "interrupted"))
    run.add_argument("--exit-status", type=int, required=True)
    run.add_argument("--failure", choices=("collision", "left_workspace", "non_finite", "failed"),
                     help="the failure kind of a failed run (docs/output.md, \"Failure kinds\")")
    run.add_argument("--exchange", default="allgather", choices=("allgather", "neighbor"))
    run.add_argument("--reason")
    run.add_argument("--records")
    run.add_argument("--quiet-log")
    same = commands.add_parser("same")
    same.add_argument("dirs", nargs="+")
    kind = commands.add_parser("kind")
    kind.add_argument("dir")
    kind.add_argument("status")
    kind.add_argument("failure")
    kind.add_argument("exit_status", type=int)
    kind.add_argument("reason")
    none = commands.add_parser("none")
    none.add_argument("dir")
    strings = commands.add_parser("strings")
    strings.add_argument("dir")
    output = commands.add_parser("output")
    output.add_argument("dir")
    output.add_argument("format", choices=("text", "hdf5", "none"))
    output.add_argument("rows", type=int)
    output.add_argument("--no-diagnostics", dest="diagnostics", action="store_false",
                        help="the run had simulation.diagnostics = false")
    args = parser.parse_args()
    try:
        if args.command == "run":
            check_run(args)
        elif args.command == "same":
            first = load(args.dirs[0])
            check(f"{args.dirs[0]}: completed", first["status"] == "completed")
            for other in args.dirs[1:]:
                print(f"{args.dirs[0]} against {other}:")
                compare(first, load(other), "", 1e-12)
        elif args.command == "strings":
            check_strings(args)
        elif args.command == "output":
            check_output(args)
        elif args.command == "kind":
            summary = load(args.dir)
            for key in ("status", "failure", "exit_status"):
                check(f"{key} is {getattr(args, key)!r}", summary[key] == getattr(args, key), repr(summary[key]))
            check(f"reason matches {args.reason!r}", re.search(args.reason, summary["reason"]) is not None,
                  repr(summary["reason"]))
        else:
            path = os.path.join(args.dir, "summary.json")
            check(f"{path} is not a file", not os.path.isfile(path))
            check(f"no {path}.tmp (nor a link of that name)", not os.path.lexists(path + ".tmp"))
    except (OSError, ValueError, KeyError, TypeError) as error:
        check("reading the run", False, f"{type(error).__name__}: {error}")
    print(f"check_summary: {RESULTS['passed']} passed, {RESULTS['failed']} failed")
    return 1 if RESULTS["failed"] or not RESULTS["passed"] else 0


if __name__ == "__main__":
    sys.exit(main())
