#!/usr/bin/env python3
"""Checks on an apfsim output directory (tests/neighbor/CMakeLists.txt):

    check_outputs.py none DIR            run.cfg is there and no Robot*.dat file
    check_outputs.py rows DIR N ROWS     N Robot*.dat files, each with its 4 header lines and
                                         ROWS complete rows of 5 numbers

Exit status 0 when the check passed, 1 otherwise (the reason on stdout)."""
import math
import pathlib
import sys


def fail(message):
    print(f"FAIL: {message}")
    return 1


def check_none(directory):
    if not (directory / "run.cfg").is_file():
        return fail(f"{directory}/run.cfg is missing")
    data = sorted(directory.glob("Robot*.dat"))
    if data:
        return fail(f"{directory} has {len(data)} Robot*.dat files, e.g. {data[0].name}")
    print(f"ok: {directory} has run.cfg and no data files")
    return 0


def check_rows(directory, count, rows):
    files = sorted(directory.glob("Robot*.dat"))
    if len(files) != count:
        return fail(f"{directory} has {len(files)} Robot*.dat files, expected {count}")
    for path in files:
        text = path.read_text()
        if not text.endswith("\n"):
            return fail(f"{path} ends in an incomplete row")
        lines = text.splitlines()
        header = [line for line in lines if line.startswith("#")]
        body = [line for line in lines if not line.startswith("#")]
        if len(header) != 4 or lines[:4] != header:
            return fail(f"{path}: expected the 4 header lines first, found {len(header)}")
        if len(body) != rows:
            return fail(f"{path}: {len(body)} rows, expected {rows}")
        for number, line in enumerate(body, 5):
            fields = line.split(" ")
            if len(fields) != 5 or not all(math.isfinite(float(f)) for f in fields):
                return fail(f"{path}:{number}: not 5 finite numbers: {line!r}")
    print(f"ok: {count} files in {directory}, {rows} complete rows each")
    return 0


def main():
    if len(sys.argv) == 3 and sys.argv[1] == "none":
        return check_none(pathlib.Path(sys.argv[2]))
    if len(sys.argv) == 5 and sys.argv[1] == "rows":
        return check_rows(pathlib.Path(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]))
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main())
