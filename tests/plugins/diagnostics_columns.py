#!/usr/bin/env python3
"""Checks that two diagnostics.dat files agree, as text, in the columns that do not depend
on how the energy budget accounts for the control law: t, dissipation, dissipated,
max_edge_error, min_obstacle_clearance, min_workspace_clearance, centroid_distance. (A
plugin's u is an input power, u . v, where the built-in gradient law's work is k_f phi in
E: the columns E, input_power, input_work and budget_residual differ by design.)

usage: diagnostics_columns.py A/diagnostics.dat B/diagnostics.dat"""
import sys

COLUMNS = ["t", "dissipation", "dissipated", "max_edge_error", "min_obstacle_clearance",
           "min_workspace_clearance", "centroid_distance"]


def table(path):
    names, rows = None, []
    for line in open(path):
        if line.startswith("# columns:"):
            names = line.split(":", 1)[1].split()
        elif not line.startswith("#"):
            rows.append(line.split())
    if names is None or not rows:
        sys.exit(f"FAIL: {path}: no columns header or no rows")
    at = [names.index(c) for c in COLUMNS]
    return [[row[k] for k in at] for row in rows]


a, b = table(sys.argv[1]), table(sys.argv[2])
if len(a) != len(b):
    sys.exit(f"FAIL: {len(a)} rows against {len(b)}")
differ = [k for k, (ra, rb) in enumerate(zip(a, b)) if ra != rb]
if differ:
    k = differ[0]
    sys.exit(f"FAIL: {len(differ)} rows differ, the first {k}: {a[k]} against {b[k]}")
print(f"diagnostics_columns: {len(a)} rows, {len(COLUMNS)} law-independent columns identical")
