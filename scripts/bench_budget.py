#!/usr/bin/env python3
"""What the energy budget (simulation.diagnostics) costs in the time loop, before and after.

    scripts/bench_budget.py [--after build/release/apfsim] [--before /work/before/apfsim]
                            [--config configs/case2_navigation.cfg] [--ranks 3] [--repeat 5]
                            [--set KEY=VALUE ...] [--json FILE]

Runs CONFIG (default case 2: 3 robots, 16000 steps, a row every step) on --ranks ranks with
text output, simulation.diagnostics = true and = false, with the binary under test (after)
and with --before (skipped if it does not exist), interleaved, --repeat rounds (the order
rotated every round), in the tests' Open MPI environment (OMPI_MCA_mpi_yield_when_idle=1,
OMPI_MCA_pml=ob1, a session directory of its own). Reports the medians of the loop time
(summary.json's "total" timer, max over ranks) and the ratios diagnostics on / off (the
goal: <= 1.05), with the load average before and after (the machine may be shared: timings
on a loaded machine are noisy; medians, side by side, in one run).

    scripts/bench_budget.py --instructions [--after ...] [--before ...] [--config ...]

counts instead what no load changes: the instructions of one run on 1 rank (valgrind
--tool=callgrind, its "totals"), diagnostics on and off, after and before, and their ratio;
on 1 rank the budget's rows and the robots' rows are all one process's work.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_mpi_yield_when_idle="1", OMPI_MCA_pml="ob1")


def loop_seconds(binary, ranks, config, extra, out):
    command = ["mpirun", "-np", str(ranks), binary, "-q", config, "-o", out, "--overwrite"] + extra
    result = subprocess.run(command, capture_output=True, text=True, env=ENV)
    if result.returncode != 0:
        sys.exit(f"bench_budget: {' '.join(command)} failed:\n{result.stderr}")
    with open(os.path.join(out, "summary.json")) as handle:
        return json.load(handle)["timers"]["total"]["max"]


def instructions(binary, config, extra, work):
    """instructions (callgrind's Ir) of one run of binary on 1 rank, mpirun-less"""
    counts = os.path.join(work, "callgrind.out")
    command = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={counts}", binary, "-q", config, "-o",
               os.path.join(work, "out"), "--overwrite"] + extra
    result = subprocess.run(command, capture_output=True, text=True, env=ENV)
    if result.returncode != 0:
        sys.exit(f"bench_budget: {' '.join(command)} failed:\n{result.stderr}")
    with open(counts) as handle:
        for line in handle:
            if line.startswith("totals:"):
                return int(line.split()[1])
    sys.exit(f"bench_budget: no totals in {counts}")


def count_instructions(args, binaries, sets):
    counts = {}
    with tempfile.TemporaryDirectory() as work:
        ENV["OMPI_MCA_orte_tmpdir_base"] = os.path.join(work, "sessions")
        for who, binary in binaries:
            for state, value in (("on", "true"), ("off", "false")):
                counts[f"{who}, diagnostics {state}"] = instructions(
                    binary, args.config, ["--set", f"simulation.diagnostics={value}"] + sets, work)
    print(f"{os.path.relpath(args.config, ROOT)} {' '.join(args.set)} on 1 rank, instructions of the run (callgrind):")
    for name, value in counts.items():
        print(f"  {name:24s} {value:14,d}")
    for who, _ in binaries:
        print(f"  {who + ': diagnostics on / off':30s} {counts[f'{who}, diagnostics on'] / counts[f'{who}, diagnostics off']:.3f}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--after", default=os.path.join(ROOT, "build", "release", "apfsim"))
    parser.add_argument("--before", default="/work/before/apfsim")
    parser.add_argument("--config", default=os.path.join(ROOT, "configs", "case2_navigation.cfg"))
    parser.add_argument("--ranks", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--json")
    parser.add_argument("--instructions", action="store_true", help="count instructions (callgrind) instead")
    args = parser.parse_args()
    sets = sum((["--set", s] for s in args.set), [])
    binaries = [("after", args.after)] + ([("before", args.before)] if os.path.exists(args.before) else [])
    if args.instructions:
        return count_instructions(args, binaries, sets)
    variants = [(f"{who}, diagnostics {state}", binary, ["--set", f"simulation.diagnostics={value}"])
                for who, binary in binaries for state, value in (("on", "true"), ("off", "false"))]
    times = {name: [] for name, _, _ in variants}
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory() as work:
        # a session directory of its own: Open MPI 4's shared one races (open-mpi/ompi#8510)
        ENV["OMPI_MCA_orte_tmpdir_base"] = os.path.join(work, "sessions")
        for round_ in range(args.repeat):
            for k in range(len(variants)):
                name, binary, extra = variants[(k + round_) % len(variants)]
                out = os.path.join(work, f"v{(k + round_) % len(variants)}")
                times[name].append(loop_seconds(binary, args.ranks, args.config, extra + sets, out))
            print(f"round {round_ + 1}: " + ", ".join(f"{n} {t[-1]:.3f} s" for n, t in times.items()), flush=True)
    load_after = os.getloadavg()
    median = {name: statistics.median(t) for name, t in times.items()}
    ratios = {f"{who}: diagnostics on / off": median[f"{who}, diagnostics on"] / median[f"{who}, diagnostics off"]
              for who, _ in binaries}
    print(f"{os.path.relpath(args.config, ROOT)} {' '.join(args.set)} on {args.ranks} ranks, loop time (summary.json "
          f"timers.total.max), medians of {args.repeat}; load average (1, 5, 15 min) "
          f"{' '.join(f'{v:.2f}' for v in load_before)} before, {' '.join(f'{v:.2f}' for v in load_after)} after:")
    for name, value in median.items():
        print(f"  {name:24s} {value:.3f} s")
    for name, value in ratios.items():
        print(f"  {name:30s} {value:.3f}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"config": args.config, "ranks": args.ranks, "repeat": args.repeat, "seconds": times,
                       "median": median, "ratios": ratios, "load_before": load_before, "load_after": load_after},
                      handle, indent=2)


if __name__ == "__main__":
    main()
