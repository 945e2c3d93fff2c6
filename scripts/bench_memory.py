#!/usr/bin/env python3
"""Peak memory per rank: apfsim against LAMMPS on the same grid spring network.

Every rank runs under /usr/bin/time -f %M (`mpiexec -n P /usr/bin/time ... PROGRAM`), so
each rank's peak resident set (RSS) is measured by itself; oversubscribed ranks measure
memory truthfully (unlike time). For each grid (--grids, default 100x100, 316x316,
1000x1000: N = 10^4, 10^5, 10^6) and rank count (--ranks, default 1,2,4):
  apfsim  configs/swarm_grid_1000.cfg with robots.rows / cols set, simulation.steps = 2,
          output_format "none" (radius-1.5 edges: 4 per robot; the stability advisor on,
          as shipped), and
  LAMMPS  (at the grids of --lammps-grids, default 1000x1000 only) the same network through
          scripts/bench_lammps.py (read_data, bond_style harmonic, 2 steps),
and a rank of an almost empty apfsim run (the same configuration with 2 x max(2, P) robots):
the memory of the MPI library and the program alone. Then the setup's time at the largest
grid on 1 and 2 ranks (the slowest rank's process wall less summary.json's time loop;
--setup-repeats runs each, interleaved, medians), and the issue's goals computed from it.

Prints a markdown table: every rank's peak RSS (largest first), the sum over the ranks,
and bytes per robot (largest rank / N, and the largest rank minus the empty rank, / N).
With --markdown FILE it also rewrites FILE's section between the bench_scale:memory
markers; with --json FILE it records every run. One run per point: peak RSS does not
depend on the load of the machine (the numbers repeat to a few MB).

3-D (--dimension 3): the spread 3-D swarm, configs/3d/lattice_100k.cfg at --lattice
(COLSxROWSxLAYERS, default 200x200x250: 10^7 robots, 6 axis bonds each) on --space-ranks
ranks (default 8), 2 steps, output none, and an almost empty run of the same configuration
(2 x 2 x max(2, P) robots) on as many ranks: every rank's peak RSS, the sum over the ranks
and bytes per robot summed over the ranks (the issue's goal: at most 500), and the same
less the empty ranks. --markdown FILE rewrites its bench_scale:memory_3d section.
"""
import argparse
import datetime
import json
import statistics
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_lammps  # noqa: E402
import bench_scale  # noqa: E402

TIME = "/usr/bin/time"
# each rank writes its own /usr/bin/time file (ranks printing to one stderr interleave)
PER_RANK = ('exec ' + TIME + ' -f "%M %e" -o "$0/rss.${OMPI_COMM_WORLD_RANK:-$PMI_RANK}" "$@"')


def run_ranks(command, ranks, cwd=None, walls=None):
    """Runs `mpiexec -n ranks /usr/bin/time -f %M -o ... command`; returns each rank's peak
    RSS (kB), largest first, and the command (each rank's wall seconds appended to walls)."""
    with tempfile.TemporaryDirectory(prefix="bench_memory_rss_") as rss_dir:
        full = ["mpiexec", "-n", str(ranks), "sh", "-c", PER_RANK, rss_dir] + command
        done = subprocess.run(full, capture_output=True, text=True, cwd=cwd,
                              env={**os.environ, **bench_lammps.MPI_ENV})
        values = []
        for name in os.listdir(rss_dir):
            with open(os.path.join(rss_dir, name)) as f:
                fields = f.read().split()
                values.append(int(fields[-2]))
                if walls is not None:
                    walls.append(float(fields[-1]))
    if done.returncode != 0 or len(values) != ranks:
        sys.exit(f"bench_memory: {' '.join(full)} failed (exit {done.returncode}, {len(values)} ranks measured):\n"
                 f"{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    shown = ["mpiexec", "-n", str(ranks), TIME, "-f", "%M"] + command
    return sorted(values, reverse=True), " ".join(shown)


def apfsim_run(apfsim, root, ranks, rows, cols, outdir, setup=None):
    """setup (a list): gets the setup's seconds, the slowest rank's process wall less the
    time loop's (summary.json's wall_seconds)"""
    config = os.path.join(root, "configs/swarm_grid_1000.cfg")
    walls = []
    result = run_ranks([apfsim, "-q", config, "--overwrite", "-o", outdir,
                        "--set", f"robots.rows={rows}", "--set", f"robots.cols={cols}",
                        "--set", "simulation.steps=2", "--set", 'simulation.output_format="none"'], ranks,
                       walls=walls)
    if setup is not None:
        with open(os.path.join(outdir, "summary.json")) as f:
            setup.append(max(walls) - json.load(f)["wall_seconds"])
    return result


def empty_run(apfsim, root, ranks, outdir):
    """the same configuration with 2 x max(2, ranks) robots: MPI and the program alone"""
    return apfsim_run(apfsim, root, ranks, 2, max(2, ranks), outdir)


def lammps_run(lmp, workdir, ranks, rows, cols):
    script, _, _ = bench_lammps.prepare(workdir, rows, cols, steps=2)
    return run_ranks([lmp, "-in", os.path.basename(script), "-log", "none", "-nocite"], ranks,
                     cwd=os.path.dirname(script))


def mb(kb):
    return kb / 1024.0


def markdown(record):
    empty = {r["ranks"]: max(r["rss_kb"]) for r in record["runs"] if r["program"] == "empty"}
    lines = [f"Measured {record['date']} on {record['machine']['cpu']} ({record['machine']['cores']} cores), "
             f"{record['apfsim_version']}, {record['lammps_version']}: `python3 scripts/bench_memory.py`.",
             "Peak RSS of each rank (MB, largest first), one run each; 2 steps, output none.",
             "",
             "| program | robots N | ranks | peak RSS per rank (MB) | sum (MB) | largest rank / N (B) | "
             "(largest - empty rank) / N (B) |",
             "|---|---:|---:|---|---:|---:|---:|"]
    for r in record["runs"]:
        if r["program"] == "empty":
            continue
        ranks, n = r["ranks"], r["robots"]
        top = max(r["rss_kb"])
        base = empty.get(ranks)
        per_rank = " + ".join(f"{mb(v):.0f}" for v in r["rss_kb"])
        lines.append(f"| {r['program']} | {n:,} | {ranks} | {per_rank} | {mb(sum(r['rss_kb'])):.0f} | "
                     f"{top * 1024 / n:.0f} | "
                     + (f"{(top - base) * 1024 / n:.0f} |" if base is not None and r["program"] == "apfsim" else "- |"))
    lines += ["", "Empty apfsim rank (the same configuration with 2 x max(2, P) robots): "
              + ", ".join(f"{mb(v):.0f} MB on {p} rank{'s' if p > 1 else ''}" for p, v in sorted(empty.items())) + "."]
    runs = {(r["robots"], r["ranks"]): r for r in record["runs"] if r["program"] == "apfsim"}
    n = max((r["robots"] for r in record["runs"] if r["program"] == "apfsim"), default=0)
    one, four = runs.get((n, 1)), runs.get((n, 4))
    if one and four and 4 in empty:
        p1, e4 = max(one["rss_kb"]), empty[4]
        bound = 1.25 * (p1 - e4) / 4 + e4
        lines += ["", f"Goals at N = {n:,}: the largest rank at P = 4 {mb(max(four['rss_kb'])):.0f} MB against "
                  f"1.25 x (1-rank peak - empty rank) / 4 + empty rank = {mb(bound):.0f} MB; the sum over the 4 ranks "
                  f"{mb(sum(four['rss_kb'])):.0f} MB against 1.3 x the 1-rank peak = {mb(1.3 * p1):.0f} MB; "
                  f"bytes per robot on 1 rank {p1 * 1024 / n:.0f} (goal at most 400)."]
    setup = record.get("setup")
    if setup and all(setup["seconds"].values()):  # --setup-repeats 0: none measured
        medians = {p: statistics.median(v) for p, v in setup["seconds"].items()}
        lines += ["", f"Setup at N = {setup['robots']:,} (process wall less the time loop, the slowest rank; "
                  f"medians of {len(next(iter(setup['seconds'].values())))} runs, interleaved): "
                  + ", ".join(f"{medians[p]:.2f} s on {p} rank{'s' if int(p) > 1 else ''}" for p in sorted(medians))
                  + (f"; 2 ranks / 1 rank = {medians['2'] / medians['1']:.2f} (goal at most 0.6)"
                     if '1' in medians and '2' in medians else "") + "."]
    return "\n".join(lines) + "\n"


def lattice_run(apfsim, root, ranks, size, outdir):
    """configs/3d/lattice_100k.cfg at size (cols, rows, layers), 2 steps, output none"""
    config = os.path.join(root, "configs/3d/lattice_100k.cfg")
    cols, rows, layers = size
    return run_ranks([apfsim, "-q", config, "--overwrite", "-o", outdir, "--set", f"robots.cols={cols}",
                      "--set", f"robots.rows={rows}", "--set", f"robots.layers={layers}",
                      "--set", "simulation.steps=2", "--set", 'simulation.output_format="none"'], ranks)


def main_3d(args, root):
    size = tuple(int(v) for v in args.lattice.split("x"))
    n, p = size[0] * size[1] * size[2], args.space_ranks
    record = {"date": datetime.date.today().isoformat(), "machine": bench_scale.machine(),
              "apfsim_version": bench_scale.version_of([args.apfsim, "--version"]), "runs": []}
    with tempfile.TemporaryDirectory(prefix="bench_memory_3d_") as work:
        empty, empty_command = lattice_run(args.apfsim, root, p, (2, 2, max(2, p)), os.path.join(work, "empty"))
        rss, command = lattice_run(args.apfsim, root, p, size, os.path.join(work, "lattice"))
        with open(os.path.join(work, "lattice", "summary.json")) as f:
            summary = json.load(f)
    record["runs"] = [{"program": "empty", "robots": 4 * max(2, p), "ranks": p, "rss_kb": empty,
                       "command": empty_command},
                      {"program": "apfsim", "robots": n, "ranks": p, "rss_kb": rss, "command": command,
                       "edges": summary["setup"]["edges"], "swarm": summary["setup"]["swarm"]}]
    total, empty_total = sum(rss) * 1024, sum(empty) * 1024
    text = "\n".join([
        f"Measured {record['date']} on {record['machine']['cpu']} ({record['machine']['cores']} cores), "
        f"{record['apfsim_version']}: `python3 scripts/bench_memory.py --dimension 3`.",
        f"configs/3d/lattice_100k.cfg at {size[0]} x {size[1]} x {size[2]} ({n:,} robots, "
        f"{summary['setup']['edges']:,} edges, swarm {summary['setup']['swarm']}) on {p} ranks, 2 steps, output none; "
        "peak RSS of each rank (MB, largest first), one run.",
        "",
        "| run | robots N | ranks | peak RSS per rank (MB) | sum (MB) | sum / N (B) | (sum - empty ranks) / N (B) |",
        "|---|---:|---:|---|---:|---:|---:|",
        f"| 3-D lattice | {n:,} | {p} | " + " + ".join(f"{mb(v):.0f}" for v in rss)
        + f" | {mb(sum(rss)):.0f} | {total / n:.0f} | {(total - empty_total) / n:.0f} |",
        f"| empty (2 x 2 x {max(2, p)}) | {4 * max(2, p)} | {p} | " + " + ".join(f"{mb(v):.0f}" for v in empty)
        + f" | {mb(sum(empty)):.0f} | - | - |",
        "",
        f"Goal: at most 500 B a robot summed over the ranks: {total / n:.0f} B "
        f"({'met' if total / n <= 500 else 'not met'}).",
    ]) + "\n"
    bench_scale.publish(text, record, args.json, args.markdown, "memory_3d")


def main():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apfsim", default=os.path.join(root, "build/release/apfsim"))
    parser.add_argument("--lmp", default="lmp")
    parser.add_argument("--grids", default="100x100,316x316,1000x1000", help="apfsim's grids, ROWSxCOLS,...")
    parser.add_argument("--lammps-grids", default="1000x1000", help="LAMMPS's grids ('' for none)")
    parser.add_argument("--ranks", default="1,2,4")
    parser.add_argument("--data-dir", default="/work/bench-data", help="LAMMPS data files (kept, reused)")
    parser.add_argument("--markdown", help="rewrite this file's bench_scale:memory section")
    parser.add_argument("--json", help="write every run here")
    parser.add_argument("--setup-repeats", type=int, default=3,
                        help="runs of the largest grid on 1 and 2 ranks, interleaved, for the setup's time")
    parser.add_argument("--dimension", type=int, choices=[2, 3], default=2,
                        help="3: the spread 3-D lattice (see above)")
    parser.add_argument("--lattice", default="200x200x250", help="3-D: COLSxROWSxLAYERS")
    parser.add_argument("--space-ranks", type=int, default=8, help="3-D: ranks")
    args = parser.parse_args()
    if args.dimension == 3:
        main_3d(args, root)
        return
    ranks = [int(p) for p in args.ranks.split(",")]
    grids = [tuple(int(v) for v in g.split("x")) for g in args.grids.split(",") if g]
    lammps_grids = [tuple(int(v) for v in g.split("x")) for g in args.lammps_grids.split(",") if g]
    record = {"date": datetime.date.today().isoformat(), "machine": bench_scale.machine(),
              "apfsim_version": bench_scale.version_of([args.apfsim, "--version"]),
              "lammps_version": bench_scale.version_of([args.lmp, "-h"]), "runs": []}
    with tempfile.TemporaryDirectory(prefix="bench_memory_") as work:
        for p in ranks:
            rss, command = empty_run(args.apfsim, root, p, os.path.join(work, "empty"))
            record["runs"].append({"program": "empty", "robots": 2 * max(2, p), "ranks": p, "rss_kb": rss,
                                   "command": command})
        for rows, cols in sorted(set(grids) | set(lammps_grids), key=lambda g: g[0] * g[1]):
            for p in ranks:
                for program in ("apfsim", "LAMMPS"):
                    if program == "apfsim" and (rows, cols) in grids:
                        rss, command = apfsim_run(args.apfsim, root, p, rows, cols, os.path.join(work, "apfsim"))
                    elif program == "LAMMPS" and (rows, cols) in lammps_grids:
                        rss, command = lammps_run(args.lmp, args.data_dir, p, rows, cols)
                    else:
                        continue
                    record["runs"].append({"program": program, "robots": rows * cols, "ranks": p,
                                           "rss_kb": rss, "command": command})
                    print(f"{program:7} {rows}x{cols} on {p}: " + " + ".join(f"{mb(v):.0f}" for v in rss) + " MB",
                          flush=True)
        rows, cols = max(grids, key=lambda g: g[0] * g[1])
        seconds = {"1": [], "2": []}
        for _ in range(args.setup_repeats):
            for p in ("1", "2"):
                apfsim_run(args.apfsim, root, int(p), rows, cols, os.path.join(work, "setup"), seconds[p])
        record["setup"] = {"robots": rows * cols, "seconds": seconds}
        print("setup: " + ", ".join(f"{p} ranks {v}" for p, v in seconds.items()), flush=True)
    text = markdown(record)
    bench_scale.publish(text, record, args.json, args.markdown, "memory")


if __name__ == "__main__":
    main()
