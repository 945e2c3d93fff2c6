#!/usr/bin/env python3
"""Throughput of apfsim --sweep against its goals (issue 16), measured side by side:

  t1        a standalone 1-rank case-2 run's loop time (summary.json's total timer), the
            median of --repeat runs; 2 / t1 is what 2 ranks could do with no overhead
  sweep     members per second of `mpirun -np 2 apfsim --sweep` over --members case-2
            members (control.gain varied a little: the same cost each), keep = "none",
            counted over the whole command (MPI start included) and by sweep.json
  loop      members per second of a shell loop of standalone `mpirun -np 1 apfsim --set
            control.gain=...` launches (--loop of them, output_format none)
  --big N   one sweep of N members (the issue's 10^4), its wall time

Goals: sweep >= 0.85 x 2 / t1, sweep >= 20 x loop. On a machine shared with other jobs the
wall times depend on them; the CPU seconds (user + sys, the commands and their children)
per member do not, so they are printed too: t1 / (sweep CPU per member) >= 0.85 is the
overhead goal on 2 idle cores, with t1 in CPU seconds: a full launch's less a 1-step one's. Prints a table, writes --json.

    .venv/bin/python scripts/bench_sweep.py [--members 400] [--loop 12] [--big 10000]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1", OMPI_MCA_mpi_yield_when_idle="1")


def sweep_file(path: Path, members: int) -> Path:
    path.write_text("sweep = {\n  axes = ( { key = \"control.gain\"; from = 4.9; to = 5.1; "
                    f"count = {members}; }} );\n  keep = \"none\";\n}};\n")
    return path


CPU = [0.0]  # CPU seconds (user + sys) of the last timed command and its descendants


def timed(command) -> float:
    import resource
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, env=ENV, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    CPU[0] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if done.returncode != 0:
        sys.exit(f"bench_sweep: {' '.join(map(str, command))} failed ({done.returncode}): {done.stderr[-2000:]}")
    return wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--apfsim", default=str(ROOT / "build/release/apfsim"))
    ap.add_argument("--mpirun", default="mpirun")
    ap.add_argument("--config", default=str(ROOT / "configs/case2_navigation.cfg"))
    ap.add_argument("--members", type=int, default=400)
    ap.add_argument("--loop", type=int, default=12)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--big", type=int, default=0, help="also time one sweep of this many members")
    ap.add_argument("--json", default=None, help="write the figures here")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    base = [args.mpirun, "-np"]

    t1s, t1_cpus = [], []
    for r in range(args.repeat):
        out = work / f"t1_{r}"
        timed(base + ["1", args.apfsim, "-q", args.config, "--set", "simulation.output_format=none",
                      "-o", str(out)])
        full = CPU[0]
        t1s.append(json.loads((out / "summary.json").read_text())["timers"]["total"]["max"])
        # the same launch with one step: what the loop adds in CPU seconds is t1 on an idle core
        timed(base + ["1", args.apfsim, "-q", args.config, "--set", "simulation.output_format=none",
                      "--set", "simulation.steps=1", "--set", "simulation.t_end=0.0005", "-o", str(out) + "_1"])
        t1_cpus.append(full - CPU[0])
    t1 = statistics.median(t1s)
    t1_cpu = statistics.median(t1_cpus)

    sweeps, sweep_cpu, busy = [], [], []
    for r in range(args.repeat):
        out = work / f"sweep_{r}"
        wall = timed(base + ["2", args.apfsim, "--sweep", str(sweep_file(work / "bench.sweep", args.members)),
                             args.config, "-o", str(out)])
        sweep_cpu.append(CPU[0] / args.members)
        info = json.loads((out / "sweep.json").read_text())
        sweeps.append((args.members / wall, info["members_per_second"]))
        # the share of the ranks' time spent inside members (the rest: dispatch, waiting)
        with (out / "sweep.csv").open() as f:
            inside = sum(float(row["wall_s"]) for row in csv.DictReader(f))
        busy.append(inside / (2 * info["wall_s"]))
    cpu_per_member = statistics.median(sweep_cpu)
    command_rate = statistics.median(s[0] for s in sweeps)
    inner_rate = statistics.median(s[1] for s in sweeps)

    start, loop_cpu = time.perf_counter(), 0.0
    for k in range(args.loop):
        timed(base + ["1", args.apfsim, "-q", args.config, "--set", "simulation.output_format=none",
                      "--set", f"control.gain={4.9 + 0.2 * k / max(args.loop - 1, 1):.17g}",
                      "-o", str(work / f"loop_{k}")])
        loop_cpu += CPU[0]
    loop_rate = args.loop / (time.perf_counter() - start)
    uptime = Path("/proc/loadavg").read_text().split()[:3]

    figures = {"t1_s": t1, "t1_runs": t1s, "ideal_2_ranks_members_per_s": 2 / t1,
               "sweep_members": args.members, "sweep_members_per_s_command": command_rate,
               "sweep_members_per_s_json": inner_rate, "sweep_runs": sweeps,
               "loop_launches": args.loop, "loop_members_per_s": loop_rate,
               "overhead_goal_met": command_rate >= 0.85 * 2 / t1,
               "vs_loop": command_rate / loop_rate,
               # on a shared machine the wall times depend on the other jobs; CPU seconds
               # per member do not: 2 idle cores would run 2 / cpu_per_member members/s
               "sweep_cpu_s_per_member": cpu_per_member, "sweep_cpu_runs": sweep_cpu,
               "loop_cpu_s_per_member": loop_cpu / args.loop,
               "busy_fraction": statistics.median(busy), "t1_cpu_s": t1_cpu, "t1_cpu_runs": t1_cpus,
               "cpu_goal_met": t1_cpu / cpu_per_member >= 0.85, "load_average": uptime}
    print(f"t1 (1-rank loop, median of {args.repeat})      {t1 * 1e3:8.2f} ms   -> 2/t1 = {2 / t1:7.1f} members/s")
    print(f"sweep, 2 ranks, {args.members} members (command)   {command_rate:8.1f} members/s  "
          f"({command_rate / (2 / t1):.2f} x 2/t1; sweep.json {inner_rate:.1f})")
    print(f"shell loop of {args.loop} mpirun -np 1 launches  {loop_rate:8.2f} members/s  "
          f"(sweep = {command_rate / loop_rate:.0f} x)")
    print(f"CPU per member: sweep {cpu_per_member * 1e3:.1f} ms, t1 in CPU {t1_cpu * 1e3:.1f} ms "
          f"(t1 / sweep = {t1_cpu / cpu_per_member:.2f}), "
          f"standalone launch {loop_cpu / args.loop * 1e3:.0f} ms; load average {' '.join(uptime)}")
    print(f"ranks inside members {100 * statistics.median(busy):.1f} % of the sweep's wall time")
    if args.big:
        out = work / "big"
        wall = timed(base + ["2", args.apfsim, "--sweep", str(sweep_file(work / "big.sweep", args.big)),
                             args.config, "-o", str(out)])
        info = json.loads((out / "sweep.json").read_text())
        figures.update(big_members=args.big, big_wall_s=wall, big_members_per_s=args.big / wall,
                       big_counts=info["counts"])
        print(f"{args.big} members, 2 ranks, one command    {wall:8.1f} s       ({args.big / wall:.1f} members/s)")
    if args.json:
        Path(args.json).write_text(json.dumps(figures, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
