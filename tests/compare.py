#!/usr/bin/env python3
"""Compare an apfsim run with reference trajectories.

    compare.py RUN_DIR REF_DIR --tol TOL [--vtol VTOL]

For every Robot<name>.dat in REF_DIR, RUN_DIR/Robot<name>.dat is read (a missing file is a
failure). Rows are matched by time: every reference time must occur in the run within
1e-9 (the run may have more rows, e.g. one per step). Per robot the largest absolute
position error (over x and y) and velocity error (over vx and vy) are printed, then the
overall maxima.

Exit status: 0 if max position error <= TOL (and max velocity error <= VTOL when given);
1 otherwise, or when a file is missing, unreadable, truncated or malformed (one clear
line on stderr); 2 for bad usage.

File format (docs/output.md): header lines start with '#', then rows "t x vx y vy".
Only the standard library is used, so the tool runs with any python3.
"""

import argparse
import bisect
import math
import os
import re
import sys

TIME_MATCH = 1e-9
NCOLS = 5  # t x vx y vy


class DataError(Exception):
    pass


def read_dat(path):
    """rows of 5 floats; raises DataError with a one-line reason"""
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as e:
        raise DataError(f"{path}: cannot read: {e.strerror}")
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError:
        raise DataError(f"{path}: unreadable: not a text file")
    if text and not text.endswith("\n"):
        raise DataError(f"{path}: truncated: last line has no newline")
    rows = []
    for lineno, line in enumerate(text.split("\n")[:-1] if text else [], start=1):
        if line.startswith("#"):
            if rows:
                raise DataError(f"{path}:{lineno}: header line after data rows")
            continue
        fields = line.split(" ")
        if len(fields) != NCOLS:
            raise DataError(f"{path}:{lineno}: malformed or truncated row: expected {NCOLS} "
                            f"numbers separated by single spaces, got {line[:60]!r}")
        try:
            vals = [float(f) for f in fields]
        except ValueError:
            raise DataError(f"{path}:{lineno}: malformed row: not a number in {line[:60]!r}")
        if not all(math.isfinite(v) for v in vals):
            raise DataError(f"{path}:{lineno}: non-finite value in row {line[:60]!r}")
        if rows and not vals[0] > rows[-1][0]:
            raise DataError(f"{path}:{lineno}: times not increasing ({vals[0]!r} after {rows[-1][0]!r})")
        rows.append(vals)
    if not rows:
        raise DataError(f"{path}: no data rows (empty or truncated file)")
    return rows


def nan_max(worst, value):
    """the larger of worst and value, a NaN winning (max() would keep worst when value is NaN)"""
    return value if math.isnan(value) or value > worst else worst


def robot_name(fname):
    m = re.fullmatch(r"Robot(.+)\.dat", fname)
    return m.group(1) if m else None


def compare_robot(run_rows, ref_rows, run_path):
    """max position and velocity error over the reference times"""
    tr = [r[0] for r in run_rows]
    eq = ev = 0.0
    for ref in ref_rows:
        t = ref[0]
        k = bisect.bisect_left(tr, t - TIME_MATCH)
        if k >= len(tr) or abs(tr[k] - t) >= TIME_MATCH:
            if t > tr[-1] + TIME_MATCH:
                raise DataError(f"{run_path}: run ends at t = {tr[-1]:.17g}, before reference "
                                f"time {t:.17g} (truncated or stopped run)")
            raise DataError(f"{run_path}: no row at reference time t = {t:.17g} "
                            f"(|t_run - t_ref| < {TIME_MATCH:g})")
        run = run_rows[k]
        # columns: t x vx y vy
        dq = max(abs(run[1] - ref[1]), abs(run[3] - ref[3]))
        dv = max(abs(run[2] - ref[2]), abs(run[4] - ref[4]))
        eq = nan_max(eq, dq)
        ev = nan_max(ev, dv)
    return eq, ev


def main(argv=None):
    ap = argparse.ArgumentParser(description="Compare an apfsim run with reference trajectories.")
    ap.add_argument("run_dir", metavar="RUN_DIR")
    ap.add_argument("ref_dir", metavar="REF_DIR")
    ap.add_argument("--tol", type=float, required=True, help="max allowed position error")
    ap.add_argument("--vtol", type=float, default=None, help="max allowed velocity error (optional)")
    a = ap.parse_args(argv)
    if not a.tol >= 0 or (a.vtol is not None and not a.vtol >= 0):
        ap.error("--tol and --vtol must be >= 0")

    def fail(msg):
        print(f"compare.py: FAIL: {msg}", file=sys.stderr)
        return 1

    if not os.path.isdir(a.ref_dir):
        return fail(f"reference directory {a.ref_dir} not found")
    if not os.path.isdir(a.run_dir):
        return fail(f"run directory {a.run_dir} not found")
    names = sorted(n for n in (robot_name(f) for f in os.listdir(a.ref_dir)) if n is not None)
    if not names:
        return fail(f"no Robot<name>.dat in reference directory {a.ref_dir}")

    results = []
    try:
        for name in names:
            ref_path = os.path.join(a.ref_dir, f"Robot{name}.dat")
            run_path = os.path.join(a.run_dir, f"Robot{name}.dat")
            ref_rows = read_dat(ref_path)
            if not os.path.exists(run_path):
                raise DataError(f"{run_path}: missing (reference has robot {name})")
            run_rows = read_dat(run_path)
            results.append((name, len(ref_rows)) + compare_robot(run_rows, ref_rows, run_path))
    except DataError as e:
        return fail(str(e))

    eq_all = ev_all = 0.0
    for r in results:
        eq_all, ev_all = nan_max(eq_all, r[2]), nan_max(ev_all, r[3])
    for name, n, eq, ev in results:
        print(f"robot {name}: {n} reference times, max |position error| {eq:.3e}, "
              f"max |velocity error| {ev:.3e}")
    vt = f" (vtol {a.vtol:g})" if a.vtol is not None else ""
    print(f"overall: max |position error| {eq_all:.3e} (tol {a.tol:g}), "
          f"max |velocity error| {ev_all:.3e}{vt}")
    bad = []
    if not eq_all <= a.tol:
        bad.append(f"position error {eq_all:.3e} > tol {a.tol:g}")
    if a.vtol is not None and not ev_all <= a.vtol:
        bad.append(f"velocity error {ev_all:.3e} > vtol {a.vtol:g}")
    if bad:
        worst = max(results, key=lambda r: r[2])[0]
        return fail("; ".join(bad) + f" (worst position: robot {worst}) "
                    f"[{a.run_dir} vs {a.ref_dir}]")
    print("compare.py: PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
