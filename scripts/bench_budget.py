#!/usr/bin/env python3
"""What the energy budget (simulation.diagnostics) costs in the time loop, before and after.

    scripts/bench_budget.py [--after build/release/apfsim]
                            [--before /work/baseline/build/release/apfsim]
                            [--config configs/case2_navigation.cfg] [--ranks 3] [--repeat 5]
                            [--set KEY=VALUE ...] [--json FILE]

Runs CONFIG (default case 2: 3 robots, 16000 steps, a row every step) on --ranks ranks with
text output in these variants, interleaved, --repeat rounds (the order rotated every round):
  after, diagnostics on    the binary under test, simulation.diagnostics = true
  after, diagnostics off   the same, simulation.diagnostics = false
  before, text             the binary before (its budget is always on with text output)
  before, none             the same with output_format "none" (no budget, no rows: a bound)
and reports the medians of the loop time (summary.json's "total" timer, max over ranks)
and the ratios: after on / after off (the goal: <= 1.05), before text / after off (the
old budget against no budget, the same trajectories and text rows), before text / before
none. Timings on a loaded machine are noisy: medians, side by side, in one run.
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
           OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_mpi_yield_when_idle="1")


def loop_seconds(binary, ranks, config, extra, out):
    command = ["mpirun", "-np", str(ranks), binary, "-q", config, "-o", out, "--overwrite"] + extra
    result = subprocess.run(command, capture_output=True, text=True, env=ENV)
    if result.returncode != 0:
        sys.exit(f"bench_budget: {' '.join(command)} failed:\n{result.stderr}")
    with open(os.path.join(out, "summary.json")) as handle:
        return json.load(handle)["timers"]["total"]["max"]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--after", default=os.path.join(ROOT, "build", "release", "apfsim"))
    parser.add_argument("--before", default="/work/baseline/build/release/apfsim")
    parser.add_argument("--config", default=os.path.join(ROOT, "configs", "case2_navigation.cfg"))
    parser.add_argument("--ranks", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--json")
    args = parser.parse_args()
    sets = sum((["--set", s] for s in args.set), [])
    variants = [
        ("after, diagnostics on", args.after, ["--set", "simulation.diagnostics=true"]),
        ("after, diagnostics off", args.after, ["--set", "simulation.diagnostics=false"]),
        ("before, text", args.before, []),
        ("before, none", args.before, ["--set", "simulation.output_format=\"none\""]),
    ]
    times = {name: [] for name, _, _ in variants}
    with tempfile.TemporaryDirectory() as work:
        for round_ in range(args.repeat):
            for k in range(len(variants)):
                name, binary, extra = variants[(k + round_) % len(variants)]
                out = os.path.join(work, f"v{(k + round_) % len(variants)}")
                times[name].append(loop_seconds(binary, args.ranks, args.config, extra + sets, out))
            print(f"round {round_ + 1}: " + ", ".join(f"{n} {t[-1]:.3f} s" for n, t in times.items()), flush=True)
    median = {name: statistics.median(t) for name, t in times.items()}
    ratios = {
        "after: diagnostics on / off": median["after, diagnostics on"] / median["after, diagnostics off"],
        "before text / after diagnostics off": median["before, text"] / median["after, diagnostics off"],
        "before: text / none": median["before, text"] / median["before, none"],
    }
    print(f"{os.path.relpath(args.config, ROOT)} {' '.join(args.set)} on {args.ranks} ranks, loop time (summary.json "
          f"timers.total.max), medians of {args.repeat}:")
    for name, value in median.items():
        print(f"  {name:24s} {value:.3f} s")
    for name, value in ratios.items():
        print(f"  {name:38s} {value:.3f}")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"config": args.config, "ranks": args.ranks, "repeat": args.repeat, "seconds": times,
                       "median": median, "ratios": ratios}, handle, indent=2)


if __name__ == "__main__":
    main()
