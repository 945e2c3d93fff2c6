#!/usr/bin/env python3
"""Times apfsim runs side by side: each configuration and rank count is run --repeat
times, interleaved, and the median wall time (apfsim's own summary line) is reported
with its ratio to the first row. Timings on a loaded or oversubscribed machine are
noisy: compare ratios from one invocation, not numbers across invocations."""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile

ENV = {
    "OMPI_ALLOW_RUN_AS_ROOT": "1",
    "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    "OMPI_MCA_rmaps_base_oversubscribe": "1",
    "OMPI_MCA_mpi_yield_when_idle": "1",
}


def run_once(apfsim, ranks, config, extra, outdir):
    # the repeats rerun into one directory: --overwrite replaces the run before
    command = ["mpiexec", "-n", str(ranks), apfsim, config, "--overwrite", "-o", outdir] + extra
    done = subprocess.run(command, capture_output=True, text=True, env={**os.environ, **ENV})
    if done.returncode != 0:
        sys.exit(f"benchmark: {' '.join(command)} failed:\n{done.stderr}")
    match = re.search(r"steps +(\d+) to t = \S+ in ([0-9.]+) s", done.stdout)
    if not match:
        sys.exit(f"benchmark: no summary in the output of {' '.join(command)}")
    return int(match.group(1)), float(match.group(2))


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--apfsim", default="build/release/apfsim")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--ranks", default="1,2,3", help="comma-separated rank counts")
    parser.add_argument("--set", action="append", default=[], help="passed to apfsim as --set")
    parser.add_argument("configs", nargs="+")
    args = parser.parse_args()
    extra = [item for s in args.set for item in ("--set", s)]
    cases = [(c, int(r)) for c in args.configs for r in args.ranks.split(",")]
    times = {case: [] for case in cases}
    steps = {}
    with tempfile.TemporaryDirectory() as work:
        for _ in range(args.repeat):
            for config, ranks in cases:
                n, seconds = run_once(args.apfsim, ranks, config, extra, work)
                steps[(config, ranks)] = n
                times[(config, ranks)].append(seconds)
    base = None
    print(f"{'config':40} {'ranks':>5} {'steps':>7} {'median s':>9} {'min s':>8} {'max s':>8} {'ratio':>6}")
    for case in cases:
        median = statistics.median(times[case])
        base = base or median
        print(f"{case[0]:40} {case[1]:5d} {steps[case]:7d} {median:9.4f} {min(times[case]):8.4f} "
              f"{max(times[case]):8.4f} {median / base:6.2f}")


if __name__ == "__main__":
    main()
