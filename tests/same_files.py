#!/usr/bin/env python3
"""Checks that the Robot*.dat files of several output directories are byte-identical
(the decomposition test: the same run on 1, 2 and 3 ranks)."""
import pathlib
import sys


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
    print(f"same_files: {len(names) * (len(dirs) - 1) - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
