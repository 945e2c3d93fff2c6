#!/usr/bin/env python3
"""Two runs' DIR/diagnostics.dat hold the same rows: same times, same header columns, and
every value equal to within 1e-9 relative (or 1e-12 absolute): the per-row sums are
grouped by rank, so different rank counts differ only in rounding.

    same_diagnostics.py DIR_A DIR_B
"""
import math
import pathlib
import sys


def rows(directory):
    text = (pathlib.Path(directory) / "diagnostics.dat").read_text().splitlines()
    columns = [line for line in text if line.startswith("# columns:")]
    return columns, [[float(x) for x in line.split()] for line in text if line and not line.startswith("#")]


(columns_a, a), (columns_b, b) = rows(sys.argv[1]), rows(sys.argv[2])
problems = []
if columns_a != columns_b or not columns_a:
    problems.append(f"columns differ: {columns_a} / {columns_b}")
if len(a) != len(b) or not a:
    problems.append(f"{len(a)} rows against {len(b)}")
worst = 0.0
for ra, rb in zip(a, b):
    for x, y in zip(ra, rb):
        if x == y:
            continue
        if not (math.isfinite(x) and math.isfinite(y)) or abs(x - y) > 1e-9 * max(abs(x), abs(y)) + 1e-12:
            problems.append(f"t = {ra[0]}: {x!r} against {y!r}")
            break
        worst = max(worst, abs(x - y) / max(abs(x), abs(y)))
for problem in problems[:10]:
    print("FAIL:", problem)
print(f"same_diagnostics: {len(a)} rows, largest relative difference {worst:.2e}, {len(problems)} problems")
sys.exit(1 if problems else 0)
