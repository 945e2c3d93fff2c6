#!/usr/bin/env python3
"""Checks that the Robot*.dat files of several output directories are byte-identical
(the decomposition test: the same run on 1, 2 and 3 ranks). Identical files are not
enough: each of the first directory's files must hold at least one row and only rows of
finite numbers, as many as its "# columns:" header names (t x vx y vy: 5; in 3-D, with
z vz: 7), with increasing times (the same NaN on every decomposition fails)."""
import math
import pathlib
import sys


def invalid(path):
    """why path is not a valid Robot*.dat file, or None"""
    rows = 0
    last = -math.inf
    width = 5
    for lineno, line in enumerate(path.read_text().splitlines(), start=1):
        if line.startswith("# columns:"):
            width = len(line.split(":", 1)[1].split())
        if line.startswith("#"):
            continue
        try:
            values = [float(v) for v in line.split()]
        except ValueError:
            return f"{path}:{lineno}: not a number in {line!r}"
        if len(values) != width or not all(math.isfinite(v) for v in values):
            return f"{path}:{lineno}: expected {width} finite numbers, got {line!r}"
        if not values[0] > last:
            return f"{path}:{lineno}: time {values[0]!r} does not increase"
        last = values[0]
        rows += 1
    return None if rows else f"{path}: no data rows"


def main():
    if len(sys.argv) < 3:
        print("usage: same_files.py DIR DIR [DIR ...]")
        return 2
    dirs = [pathlib.Path(d) for d in sys.argv[1:]]
    names = sorted(p.name for p in dirs[0].glob("Robot*.dat"))
    if not names:
        print(f"FAIL: no Robot*.dat files in {dirs[0]}")
        return 1
    failures = 0
    for name in names:
        problem = invalid(dirs[0] / name)
        if problem:
            print(f"FAIL: {problem}")
            failures += 1
    for other in dirs[1:]:
        other_names = sorted(p.name for p in other.glob("Robot*.dat"))
        if other_names != names:
            print(f"FAIL: {other} has files {other_names}, {dirs[0]} has {names}")
            failures += 1
            continue
        for name in names:
            a, b = (dirs[0] / name).read_bytes(), (other / name).read_bytes()
            if a != b:
                print(f"FAIL: {dirs[0] / name} and {other / name} differ")
                failures += 1
            else:
                print(f"identical: {dirs[0] / name} == {other / name} ({len(a)} bytes)")
    passed = len(names) * (len(dirs) - 1) - failures if not failures else 0
    print(f"same_files: {passed} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
