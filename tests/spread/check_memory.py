#!/usr/bin/env python3
"""The stability advisor's memory in a spread run: its Lanczos pass runs in the run's own
memory before the first step (sim.c numerics_analyze lends it the forces and y), so the
peak RSS of the largest rank with the advisor on is at most that with it off plus 8 bytes
per robot of the rank (before the loan, about 33 bytes per robot more).

Each rank's peak RSS from /usr/bin/time -f %M (one file per rank). Both runs exit 0.

Usage: check_memory.py MPIEXEC APFSIM OUT_DIR CONFIG ROWS RANKS"""
import os
import shutil
import subprocess
import sys
import tempfile

PER_RANK = 'exec /usr/bin/time -f "%M" -o "$0/rss.${OMPI_COMM_WORLD_RANK:-$PMI_RANK}" "$@"'


def peak_kb(mpiexec, apfsim, out, config, rows, ranks, stability):
    """the largest rank's peak RSS (kB), or None if the run failed"""
    shutil.rmtree(out, ignore_errors=True)
    with tempfile.TemporaryDirectory(prefix="check_memory_") as rss_dir:
        command = [mpiexec, "-n", str(ranks), "sh", "-c", PER_RANK, rss_dir, apfsim, "-q", config, "-o", out,
                   "--set", f"robots.rows={rows}", "--set", f"robots.cols={rows}", "--set", "simulation.steps=2",
                   "--set", 'simulation.output_format="none"', "--set", f'simulation.stability="{stability}"']
        done = subprocess.run(command, capture_output=True, text=True, timeout=600)
        peaks = []
        for name in os.listdir(rss_dir):
            with open(os.path.join(rss_dir, name)) as f:
                peaks.append(int(f.read().split()[-1]))
    print(f"stability {stability}: exit {done.returncode}, peak RSS per rank (kB) {sorted(peaks, reverse=True)}")
    if done.returncode != 0 or len(peaks) != ranks:
        print(done.stdout[-2000:], done.stderr[-2000:])
        return None
    return max(peaks)


def main():
    if len(sys.argv) != 7:
        sys.exit(__doc__)
    mpiexec, apfsim, out, config, rows, ranks = sys.argv[1:]
    rows, ranks = int(rows), int(ranks)
    on = peak_kb(mpiexec, apfsim, os.path.join(out, "on"), config, rows, ranks, "warn")
    off = peak_kb(mpiexec, apfsim, os.path.join(out, "off"), config, rows, ranks, "ignore")
    if on is None or off is None:
        print("check_memory: FAIL (a run failed)")
        sys.exit(1)
    robots_per_rank = rows * rows / ranks
    allowed = off + 8 * robots_per_rank / 1024
    per_robot = (on - off) * 1024 / robots_per_rank
    ok = on <= allowed
    print(f"check_memory: {'ok' if ok else 'FAIL'}: advisor on {on} kB, off {off} kB "
          f"({per_robot:.1f} B a robot more; at most 8)")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
