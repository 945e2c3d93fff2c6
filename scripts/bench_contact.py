#!/usr/bin/env python3
"""What the robot-robot contact search and the safety filter cost (issue 23, "Measured").

    scripts/bench_contact.py [--apfsim build/release/apfsim] [--ranks 2] [--repeat 3]
                             [--steps 10] [--small] [--json FILE]

The case: configs/swarm_grid_1000.cfg, 10^6 robots on a grid of spacing 1 with radius-1.5
edges (the issue's "radius-1.5 grid"), bodies of radius 0.2 (robots.body_radius), output
"none", --steps steps, on --ranks ranks (2). Four variants, run interleaved (the order
rotated every round), --repeat rounds, in the tests' Open MPI environment
(OMPI_MCA_mpi_yield_when_idle=1, a session directory of its own):

    none     simulation.contact = "ignore", control.safety none
    contact  simulation.contact = "count"
    filter   control.safety = { type = "barrier"; range = 1.2; } with
             control.max_acceleration = 10 (D_s = r_i + r_j = 0.4: each robot's four grid
             neighbours at distance 1 give rows), contact "ignore"
    both     contact "count" and the filter

Every rank runs under /usr/bin/time -f %M (its peak RSS, kB). Reported, side by side:
the medians of the loop time (summary.json timers.total.max, the slowest rank), the ratios
contact / none (the issue's goal: <= 1.3) and filter / none (<= 3), both / none, and the
peak RSS per robot (the ranks' peaks summed, over the robots) of both against none (<= 1.3),
with the load average before and after: on a shared machine timings are noisy; only the
ratios of one invocation (same rounds, same load) compare.

--small: the same at 100 x 100 robots (10^4), a check that the script works (well under a
minute on 2 ranks); its timings mean little.

--instructions: each variant once under valgrind's callgrind, counting the instructions of
the time loop only (sim_advance_to, --toggle-collect), summed over the ranks, and their
ratios to "none": deterministic, so that a shared machine can compare variants (the peak
RSS is measured without valgrind, as above). --side SIDE sets the grid (default 1000;
316 gives 10^5 robots, a few minutes under callgrind). docs/performance.md, "Contact search and the
safety filter", says how the numbers there were taken.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONFIG = os.path.join(ROOT, "configs", "swarm_grid_1000.cfg")
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_mpi_yield_when_idle="1")
TIME = "/usr/bin/time"
# each rank writes its own /usr/bin/time file (ranks printing to one stderr interleave)
PER_RANK = 'exec ' + TIME + ' -f "%M" -o "$0/rss.${OMPI_COMM_WORLD_RANK:-$PMI_RANK}" "$@"'
CONTACT = ["--set", 'simulation.contact="count"']
FILTER = ["--set", "control.max_acceleration=10.0", "--set", 'control.safety.type="barrier"',
          "--set", "control.safety.range=1.2"]
VARIANTS = {"none": ["--set", 'simulation.contact="ignore"'],
            "contact": CONTACT,
            "filter": FILTER + ["--set", 'simulation.contact="ignore"'],
            "both": CONTACT + FILTER}


def instructions(apfsim, ranks, side, steps, extra, out):
    """One run under callgrind: the time loop's instructions summed over the ranks."""
    with tempfile.TemporaryDirectory(prefix="bench_contact_cg_") as cg:
        command = ["mpiexec", "-n", str(ranks), "valgrind", "--tool=callgrind", "--toggle-collect=sim_advance_to",
                   f"--callgrind-out-file={cg}/cg.%p", apfsim, "-q", "--overwrite", "-o", out,
                   "--set", f"robots.rows={side}", "--set", f"robots.cols={side}",
                   "--set", f"simulation.steps={steps}", "--set", "robots.body_radius=0.2",
                   "--set", 'simulation.output_format="none"'] + extra + [CONFIG]
        done = subprocess.run(command, capture_output=True, text=True, env=ENV)
        if done.returncode != 0:
            sys.exit(f"bench_contact: {' '.join(command)} failed:\n{done.stderr[-3000:]}")
        total = 0
        for name in os.listdir(cg):
            with open(os.path.join(cg, name)) as f:
                total += next(int(line.split()[1]) for line in f if line.startswith("totals:"))
    return total


def run(apfsim, ranks, side, steps, extra, out):
    """One run: (loop seconds, the ranks' peak RSS summed in bytes, robots)."""
    with tempfile.TemporaryDirectory(prefix="bench_contact_rss_") as rss:
        command = ["mpiexec", "-n", str(ranks), "sh", "-c", PER_RANK, rss, apfsim, "-q", "--overwrite", "-o", out,
                   "--set", f"robots.rows={side}", "--set", f"robots.cols={side}",
                   "--set", f"simulation.steps={steps}", "--set", "robots.body_radius=0.2",
                   "--set", 'simulation.output_format="none"'] + extra + [CONFIG]
        done = subprocess.run(command, capture_output=True, text=True, env=ENV)
        if done.returncode != 0:
            sys.exit(f"bench_contact: {' '.join(command)} failed:\n{done.stderr[-3000:]}")
        peaks = []
        for name in os.listdir(rss):
            with open(os.path.join(rss, name)) as f:
                peaks.append(int(f.read().split()[-1]))
    if len(peaks) != ranks:
        sys.exit(f"bench_contact: {len(peaks)} of {ranks} ranks measured")
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    return summary["timers"]["total"]["max"], 1024 * sum(peaks), summary["robots"]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apfsim", default=os.path.join(ROOT, "build", "release", "apfsim"))
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--small", action="store_true", help="100 x 100 robots: a check that it works")
    parser.add_argument("--json")
    parser.add_argument("--instructions", action="store_true", help="the loop's instructions under callgrind")
    parser.add_argument("--side", type=int, help="robots a side (default 1000; --small: 100)")
    args = parser.parse_args()
    side = args.side or (100 if args.small else 1000)
    if args.instructions:
        with tempfile.TemporaryDirectory(prefix="bench_contact_") as work:
            ENV["OMPI_MCA_orte_tmpdir_base"] = os.path.join(work, "sessions")
            counts = {n: instructions(args.apfsim, args.ranks, side, args.steps, VARIANTS[n], os.path.join(work, n))
                      for n in VARIANTS}
        print(f"{side * side} robots, {args.steps} steps, {args.ranks} ranks: the time loop's instructions "
              "(callgrind, summed over the ranks)")
        for n, count in counts.items():
            print(f"  {n:10s} {count:16d}  {count / counts['none']:.3f} x none")
        if args.json:
            with open(args.json, "w") as f:
                json.dump({"robots": side * side, "steps": args.steps, "ranks": args.ranks,
                           "instructions": counts}, f, indent=2)
        return
    names = list(VARIANTS)
    loop = {n: [] for n in names}
    memory = {n: [] for n in names}
    robots = None
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench_contact_") as work:
        ENV["OMPI_MCA_orte_tmpdir_base"] = os.path.join(work, "sessions")  # open-mpi/ompi#8510
        for round_ in range(args.repeat):
            for k in range(len(names)):
                name = names[(k + round_) % len(names)]
                seconds, rss, robots = run(args.apfsim, args.ranks, side, args.steps, VARIANTS[name],
                                           os.path.join(work, name))
                loop[name].append(seconds)
                memory[name].append(rss)
            print(f"round {round_ + 1}: " + ", ".join(f"{n} {loop[n][-1]:.3f} s" for n in names), flush=True)
    load_after = os.getloadavg()
    median = {n: statistics.median(loop[n]) for n in names}
    per_robot = {n: statistics.median(memory[n]) / robots for n in names}
    ratios = {"contact / none (loop)": median["contact"] / median["none"],
              "filter / none (loop)": median["filter"] / median["none"],
              "both / none (loop)": median["both"] / median["none"],
              "both / none (peak RSS per robot)": per_robot["both"] / per_robot["none"]}
    print(f"{robots} robots (radius-1.5 grid, body radius 0.2), {args.steps} steps, {args.ranks} ranks, medians of "
          f"{args.repeat} interleaved rounds; load average (1, 5, 15 min) "
          f"{' '.join(f'{v:.2f}' for v in load_before)} before, {' '.join(f'{v:.2f}' for v in load_after)} after:")
    print(f"  {'variant':10s} {'loop s':>10s} {'peak RSS B/robot':>18s}")
    for n in names:
        print(f"  {n:10s} {median[n]:10.3f} {per_robot[n]:18.1f}")
    for name, value in ratios.items():
        print(f"  {name:34s} {value:.3f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"robots": robots, "steps": args.steps, "ranks": args.ranks, "repeat": args.repeat,
                       "loop_seconds": loop, "peak_rss_bytes": memory, "median": median,
                       "peak_rss_per_robot": per_robot, "ratios": ratios, "load_before": load_before,
                       "load_after": load_after}, f, indent=2)


if __name__ == "__main__":
    main()
