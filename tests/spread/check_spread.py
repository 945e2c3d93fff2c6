#!/usr/bin/env python3
"""Spread swarms (parallel/spread.c: each rank makes only its share of the robots and edges).

identity CONFIG...: each config once whole (simulation.exchange = "allgather", 1 rank:
    every rank makes the whole swarm, the setup of small swarms) and spread on 1, 2, 3 and
    4 ranks ("neighbor"); every run exits 0, its summary.json names its setup ("whole",
    "spread"), and every Robot*.dat (and diagnostics.dat of the 1-rank runs) is
    byte-identical to the whole run's.
share CONFIG RANKS: the config spread on RANKS ranks; the most robot records a rank held
    at once during the setup (summary.json's setup.robots_held_max) is at most twice its
    share (its block and its sort bucket) plus its ghosts' candidates (bounded by 4 x the
    largest rank's ghosts), and the edges it held at most twice its share of the edges
    (the pairs found, then the part) plus its ghost edges; then the same config whole on RANKS ranks must break that bound
    (so the check can fail: a rank holding the whole swarm does).

Usage: check_spread.py MPIEXEC APFSIM OUT_DIR identity|share ARGS..."""
import filecmp
import json
import math
import os
import shutil
import subprocess
import sys

failures = 0


def check(what, ok):
    global failures
    print(("ok   " if ok else "FAIL ") + what)
    failures += not ok


def run(mpiexec, apfsim, ranks, config, out, exchange):
    shutil.rmtree(out, ignore_errors=True)
    command = [mpiexec, "-n", str(ranks), apfsim, "-q", config, "-o", out, "--set",
               f'simulation.exchange="{exchange}"']
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    check(f"{os.path.basename(config)} {exchange} on {ranks} exits 0 (got {done.returncode})",
          done.returncode == 0)
    if done.returncode != 0:
        print(done.stdout[-2000:], done.stderr[-2000:])
        return None
    with open(os.path.join(out, "summary.json")) as handle:
        return json.load(handle)


def robot_files(directory):
    return sorted(f for f in os.listdir(directory) if f.startswith("Robot") and f.endswith(".dat"))


def identity(mpiexec, apfsim, out, configs):
    for config in configs:
        name = os.path.splitext(os.path.basename(config))[0]
        whole_dir = os.path.join(out, f"{name}_whole")
        whole = run(mpiexec, apfsim, 1, config, whole_dir, "allgather")
        if whole is None:
            continue
        check(f"{name}: the allgather run is whole", whole["setup"]["swarm"] == "whole")
        files = robot_files(whole_dir)
        check(f"{name}: {len(files)} Robot files, one per robot", len(files) == whole["robots"] > 0)
        for ranks in (1, 2, 3, 4):
            spread_dir = os.path.join(out, f"{name}_spread_np{ranks}")
            spread = run(mpiexec, apfsim, ranks, config, spread_dir, "neighbor")
            if spread is None:
                continue
            check(f"{name} on {ranks}: spread", spread["setup"]["swarm"] == "spread")
            differ = [f for f in files if not filecmp.cmp(os.path.join(whole_dir, f),
                                                            os.path.join(spread_dir, f), shallow=False)]
            check(f"{name} on {ranks}: {len(files)} Robot files identical to the whole run's"
                  + (f" (differ: {differ[:3]})" if differ else ""), not differ and robot_files(spread_dir) == files)
            if ranks == 1:
                check(f"{name} on 1: diagnostics.dat identical",
                      filecmp.cmp(os.path.join(whole_dir, "diagnostics.dat"),
                                  os.path.join(spread_dir, "diagnostics.dat"), shallow=False))


def within_share(summary, ranks, ghosts):
    share = math.ceil(summary["robots"] / ranks)
    robots_bound = 2 * share + 4 * (ghosts + 1)
    held = summary["setup"]["robots_held_max"]
    return held, robots_bound, held <= robots_bound


def share(mpiexec, apfsim, out, config, ranks):
    spread = run(mpiexec, apfsim, ranks, config, os.path.join(out, "share_spread"), "neighbor")
    whole = run(mpiexec, apfsim, ranks, config, os.path.join(out, "share_whole"), "allgather")
    if spread is None or whole is None:
        return
    check("the share run is spread", spread["setup"]["swarm"] == "spread")
    ghosts = spread["exchange"]["ghosts"]["max"]  # the spread partition's: the share's ghosts
    held, bound, ok = within_share(spread, ranks, ghosts)
    check(f"spread on {ranks}: a rank held at most {held} robot records (bound {bound}, "
          f"share {math.ceil(spread['robots'] / ranks)})", ok)
    edges_share = math.ceil(spread["setup"]["edges"] / ranks)
    edges_bound = 2 * edges_share + 8 * (spread["exchange"]["ghosts"]["max"] + 1)
    check(f"spread on {ranks}: a rank held at most {spread['setup']['edges_held_max']} edge records "
          f"(bound {edges_bound})", spread["setup"]["edges_held_max"] <= edges_bound)
    held, bound, ok = within_share(whole, ranks, ghosts)
    check(f"whole on {ranks}: {held} robot records exceed the bound {bound} (the check can fail)", not ok)


def main():
    if len(sys.argv) < 5:
        print(__doc__)
        return 2
    mpiexec, apfsim, out, what = sys.argv[1:5]
    os.makedirs(out, exist_ok=True)
    if what == "identity":
        identity(mpiexec, apfsim, out, sys.argv[5:])
    else:
        share(mpiexec, apfsim, out, sys.argv[5], int(sys.argv[6]))
    print(f"check_spread: {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
