#!/usr/bin/env python3
"""What writing the results costs: output_format "hdf5" against "text" and "none".

    scripts/bench_output.py [--apfsim build/release/apfsim] [--repeat 3] [--ranks 2]
                            [--json docs/output_cost.json]

For each case (case 2: 3 robots, 16001 rows, on 1 rank; a 100 x 100 and a 316 x 316 grid
from configs/swarm_grid_1000.cfg with 100 steps and 101 rows, on --ranks ranks) it runs
apfsim with each output format, interleaved and --repeat times (the order rotated every
round), and reports the medians of the process wall time and of apfsim's own "output"
timer (rows and the final close, max over ranks), and the size of what was written. Wall
times on a loaded 2-core machine are noisy: compare within one case and one round.
"""
import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")
FORMATS = ["none", "text", "hdf5"]


def cases(ranks):
    grid = os.path.join(ROOT, "configs", "swarm_grid_1000.cfg")
    def grid_case(side):
        origin = -(side - 1) / 2
        return ["--set", f"robots.rows={side}", "--set", f"robots.cols={side}",
                "--set", f"robots.origin=[{origin}, {origin}]", "--set", "simulation.steps=100",
                "--set", "simulation.t_end=0.1"]
    return [("case 2 (N = 3, 16001 rows)", 1, [os.path.join(ROOT, "configs", "case2_navigation.cfg")]),
            ("grid 100 x 100 (N = 10^4, 101 rows)", ranks, [grid] + grid_case(100)),
            ("grid 316 x 316 (N = 99856, 101 rows)", ranks, [grid] + grid_case(316))]


def directory_bytes(path):
    return sum(os.path.getsize(os.path.join(d, f)) for d, _, files in os.walk(path) for f in files)


def one_run(apfsim, ranks, arguments, output_format, directory):
    shutil.rmtree(directory, ignore_errors=True)
    command = ["mpiexec", "-n", str(ranks), apfsim, *arguments, "-o", directory,
               "--set", f"simulation.output_format={output_format}"]
    started = time.monotonic()
    done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ENV)
    wall = time.monotonic() - started
    if done.returncode != 0:
        sys.exit(f"bench_output: {' '.join(command)} failed ({done.returncode}):\n{done.stdout}")
    match = re.search(r"^\s+output\s+\d+\s+\S+\s+\S+\s+(\S+)", done.stdout, re.M)
    return {"wall": wall, "output_timer": float(match.group(1)) if match else None,
            "bytes": directory_bytes(directory)}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apfsim", default=os.path.join(ROOT, "build", "release", "apfsim"))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--json")
    args = parser.parse_args()
    scratch = tempfile.mkdtemp(prefix="apfsim_bench_output_")
    results = []
    try:
        for label, ranks, arguments in cases(args.ranks):
            runs = {f: [] for f in FORMATS}
            for round_ in range(args.repeat):
                order = FORMATS[round_ % 3:] + FORMATS[:round_ % 3]
                for output_format in order:
                    runs[output_format].append(one_run(args.apfsim, ranks, arguments, output_format,
                                                       os.path.join(scratch, output_format)))
            row = {"case": label, "ranks": ranks}
            for output_format in FORMATS:
                row[output_format] = {
                    "wall_median": statistics.median(r["wall"] for r in runs[output_format]),
                    "output_timer_median": statistics.median(r["output_timer"] or 0 for r in runs[output_format]),
                    "bytes": runs[output_format][-1]["bytes"], "runs": runs[output_format]}
            results.append(row)
            print(f"{label}, {ranks} rank(s), median of {args.repeat}:")
            for output_format in FORMATS:
                r = row[output_format]
                print(f"  {output_format:5s} wall {r['wall_median']:7.2f} s   output timer "
                      f"{r['output_timer_median']:7.3f} s   {r['bytes'] / 1e6:9.1f} MB")
            print(f"  hdf5 / text: wall {row['hdf5']['wall_median'] / row['text']['wall_median']:.2f}, output timer "
                  f"{row['hdf5']['output_timer_median'] / max(row['text']['output_timer_median'], 1e-9):.2f}",
                  flush=True)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(results, handle, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
