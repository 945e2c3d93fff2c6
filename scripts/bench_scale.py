#!/usr/bin/env python3
"""apfsim against LAMMPS on the same grid spring network, in the same run.

For each grid (default 100 x 100, 316 x 316, 1000 x 1000: N = 10^4, 10^5, 10^6) it runs,
interleaved and --repeat times (the order rotated every round):
  LAMMPS on each rank count (scripts/bench_lammps.py: bond_style harmonic, nve + viscous +
  spring/self, 2-D, no pair style), and
  apfsim on each rank count with each simulation.exchange (default neighbor, allgather),
  output_format = "none", quadratic potential, gradient law, RK4 with stage coupling,
  robots = { layout = "grid"; } and formation.edges = { type = "radius"; radius = 1.5; }
  (or "delaunay": see --edges),
and reports medians with their spread: apfsim robot-stages/s (4 force evaluations per
robot and RK4 step) against LAMMPS atom-steps/s (one force evaluation per atom and
velocity-Verlet step) and their ratio, parallel efficiency 1 -> 2 ranks, time per step,
bytes sent per rank per step, ghosts per rank, setup time and peak memory per rank.
With --baseline-apfsim it also times case 2 (3 robots, 3 ranks, configs/case2_navigation.cfg)
with that binary and with --apfsim, interleaved.

With --configs CFG [CFG ...] it times those configurations instead (what
scripts/benchmark.py did): each configuration on each rank count (--ranks, default 1,2,3
here) is run --repeat times, interleaved, with --set KEY=VALUE passed on, and the median
loop time (apfsim's own summary line) is printed with its min, max and ratio to the first
row. Timings on a loaded or oversubscribed machine are noisy: compare ratios from one
invocation, not numbers across invocations.

It rewrites the section between the bench_scale markers of docs/performance.md and writes
a JSON record of every run. Rates come from the loop timers of the programs themselves
(apfsim's "steps ... in W s" summary line, LAMMPS's "Loop time of"), never from the
process wall time, which only gives the setup time (process wall minus loop).

What it reads from apfsim's summary is SUMMARY_EXPECTED below; a line it cannot find is
recorded as null and shown as "n/a", not guessed.
"""
import argparse
import datetime
import json
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_lammps  # noqa: E402

MPI_ENV = dict(bench_lammps.MPI_ENV)
TIME = shutil.which("time") or "/usr/bin/time"

# --------------------------------------------------------------------------------------
# What bench_scale.py expects of apfsim's summary (rank 0, stdout). Only the first two
# lines are required; the parser is tolerant of spacing, of extra words and of the order
# of the lines, and records what it does not find as null.
SUMMARY_EXPECTED = r"""
apfsim CONFIG: N robots on P ranks, INTEGRATOR, ... coupling, h = H          (required)
  steps            S to t = T in W s (...)                                    (required)
      W = wall time of the time loop (max over ranks), setup excluded
  exchange         MODE ..., ghosts per rank min / avg / max G1 / G2 / G3,
                   ... bytes sent per rank per step min / avg / max B1 / B2 / B3 ...
      any line (or lines) holding the word "ghosts" and/or "bytes": the first "a / b / c"
      triplet after "ghosts", before the next of the words ghost / bytes / neighbo(u)r,
      is min/avg/max of the ghosts per rank; without a triplet, the number right before
      the word, else the first plain number after it (min = avg = max). "bytes" likewise
      gives the bytes sent per rank per step, "neighbors" / "neighbour ranks" the
      neighbour ranks (messages per stage) per rank. Numbers may have thousands commas.
      MODE is the first of "neighbor" / "allgather" on a line starting with "exchange"
      or holding ghosts/bytes.
  setup            X s ...
      any line that starts with "setup" (or holds "setup time"): the first number
      followed by "s" (wall seconds of parse, generate, graph, partition, allocate).
  timers           calls   min   avg   max   (...)
    NAME           C       a     b     c
      a table: a line starting with "timers" that holds "calls", then indented rows
      "NAME C a b c" (calls, min / avg / max seconds over ranks) until the first other line;
  or (today's form) time per rank    min / avg / max: NAME a / b / c s, NAME ...
      every "NAME [C calls] a / b / c s" group on a line starting with "time per rank";
      either way recorded as {NAME: {calls, min, avg, max}}.
"""
# --------------------------------------------------------------------------------------

NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
TRIPLET = re.compile(rf"({NUM})\s*/\s*({NUM})\s*/\s*({NUM})")
HEAD_RE = re.compile(r"apfsim\s+(.*?):\s+(\d+)\s+robots?\s+on\s+(\d+)\s+ranks?")
STEPS_RE = re.compile(rf"steps\s+(\d+)\s+to\s+t\s*=\s*({NUM})\s+in\s+({NUM})\s*s")
TIMER_ROW_RE = re.compile(rf"^\s+([A-Za-z_][\w-]*)\s+(\d+)\s+({NUM})\s+({NUM})\s+({NUM})\s*$")
TIMER_RE = re.compile(rf"([A-Za-z_][\w-]*)\s*(?:\(?\s*(\d+)\s+calls?\)?,?)?\s*({NUM})\s*/\s*({NUM})\s*/\s*({NUM})\s*s")


KEYWORDS = ("ghost", "bytes", "neighbo")
NEIGHBORS_RE = r"neighbou?r(?:s\b| ranks)"


def _triplet_near(line, word):
    """The min/avg/max of `word` (a regular expression) on `line`: a triplet 'a / b / c'
    between the word and the next keyword (KEYWORDS), else the number right before the
    word, else the first plain number between the word and the next keyword (then
    min = avg = max). None when there is none."""
    low = line.lower()
    found = re.search(word, low)
    if not found:
        return None
    at = found.start()
    stops = [low.find(k, found.end()) for k in KEYWORDS]
    stop = min([p for p in stops if p >= 0] or [len(line)])
    after = TRIPLET.search(line, at, stop)
    if after:
        return [float(v) for v in after.groups()]
    number = re.search(rf"({NUM})\s*$", line[:at])
    if not number:
        number = re.search(rf"(?<![\w.])({NUM})(?![\w.]|\s*/)", line[found.end():stop])
    if number:
        v = float(number.group(1))
        return [v, v, v]
    return None


def parse_summary(text):
    """apfsim's summary -> dict (see SUMMARY_EXPECTED); raises ValueError without the
    required lines."""
    head = HEAD_RE.search(text)
    steps = STEPS_RE.search(text)
    if not head or not steps:
        raise ValueError("no apfsim summary (the 'apfsim CONFIG: N robots on P ranks' and "
                         "'steps S to t = T in W s' lines)")
    out = {"robots": int(head.group(2)), "ranks": int(head.group(3)), "steps": int(steps.group(1)),
           "t_end": float(steps.group(2)), "loop_s": float(steps.group(3)), "ghosts": None,
           "bytes_per_step": None, "neighbors": None, "exchange": None, "setup_s": None, "timers": {}}
    in_table = False
    for line in text.splitlines():
        line = re.sub(r"(?<=\d),(?=\d{3}\b)", "", line)  # 128,128 -> 128128
        low = line.lower()
        if "ghost" in low and out["ghosts"] is None:
            out["ghosts"] = _triplet_near(line, "ghost")
        if "bytes" in low and out["bytes_per_step"] is None:
            out["bytes_per_step"] = _triplet_near(line, "bytes")
        if out["neighbors"] is None and re.search(NEIGHBORS_RE, low):
            out["neighbors"] = _triplet_near(line, NEIGHBORS_RE)
        if ("ghost" in low or "bytes" in low or low.strip().startswith("exchange")) and out["exchange"] is None:
            mode = re.search(r"\b(neighbor|allgather)\b", low)
            if mode:
                out["exchange"] = mode.group(1)
        if (low.strip().startswith("setup") or "setup time" in low) and out["setup_s"] is None:
            m = re.search(rf"({NUM})\s*s\b", line)
            if m:
                out["setup_s"] = float(m.group(1))
        row = TIMER_ROW_RE.match(line)
        if in_table and row:
            out["timers"][row.group(1)] = {"calls": int(row.group(2)), "min": float(row.group(3)),
                                           "avg": float(row.group(4)), "max": float(row.group(5))}
            continue
        in_table = low.strip().startswith("timers") and "calls" in low
        if low.strip().startswith(("time per rank", "timer")) and not in_table:
            body = line.split(":", 1)[1] if ":" in line else line
            for m in TIMER_RE.finditer(body):
                out["timers"][m.group(1)] = {"calls": int(m.group(2)) if m.group(2) else None,
                                             "min": float(m.group(3)), "avg": float(m.group(4)),
                                             "max": float(m.group(5))}
    return out


def max_rss_kb(stderr):
    """Largest 'bench-maxrss-kb K' line of /usr/bin/time over the ranks, or None."""
    values = [int(v) for v in re.findall(r"bench-maxrss-kb (\d+)", stderr)]
    return max(values) if values else None


# ------------------------------------------------------------------------------------ #
# apfsim                                                                                 #
# ------------------------------------------------------------------------------------ #

def apfsim_config(rows, cols, edges, radius, model=bench_lammps.MODEL):
    """The benchmark configuration: the LAMMPS peer's network and parameters."""
    m = model
    edge_group = (f'{{ type = "radius"; radius = {radius!r}; }}' if edges == "radius"
                  else '{ type = "delaunay"; }')
    target = [(cols - 1) / 2.0, (rows - 1) / 2.0]
    return f"""# apfsim side of scripts/bench_scale.py (grid spring network; see docs/performance.md)
simulation: {{ t_start = 0.0; t_end = 1.0; steps = 100; integrator = "rk4"; coupling = "stage";
              output_dir = "out/bench"; output_every = 1; output_format = "none";
              exchange = "neighbor"; }};
potential:  {{ type = "quadratic"; target = [{target[0]!r}, {target[1]!r}]; gradient = "analytic"; }};
control:    {{ law = "gradient"; gain = {m['gain']!r}; damping = {m['damping']!r}; }};
formation:  {{ stiffness = {m['stiffness']!r}; damping = 0.0; edges = {edge_group}; rest_length = "initial"; }};
robots = {{ layout = "grid"; rows = {rows}; cols = {cols}; spacing = 1.0; origin = [0.0, 0.0];
           velocity = [{m['velocity'][0]!r}, {m['velocity'][1]!r}]; mass = 1.0; }};
"""


MPI_ARGS = []  # extra mpiexec options; main() sets them from --mpi-args


def run_apfsim(apfsim, ranks, config, outdir, settings, rss=True, env=None):
    """One apfsim run; returns parse_summary's dict plus wall_s, setup_s, rss_kb, command."""
    extra = [x for key, value in settings.items() for x in ("--set", f"{key}={value}")]
    wrap = [TIME, "-f", "bench-maxrss-kb %M"] if rss and os.path.exists(TIME) else []
    command = ["mpiexec", *MPI_ARGS, "-n", str(ranks)] + wrap + [apfsim, config, "--overwrite", "-o", outdir] + extra
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env={**os.environ, **MPI_ENV, **(env or {})})
    wall = time.perf_counter() - started
    if done.returncode != 0:
        sys.exit(f"bench_scale: {' '.join(command)} failed (exit {done.returncode}):\n"
                 f"{done.stdout[-3000:]}\n{done.stderr[-3000:]}")
    try:
        out = parse_summary(done.stdout)
    except ValueError as e:
        sys.exit(f"bench_scale: {' '.join(command)}: {e}; its output:\n{done.stdout[-3000:]}")
    out["wall_s"] = wall
    out["process_minus_loop_s"] = wall - out["loop_s"]
    out["rss_kb"] = max_rss_kb(done.stderr)
    out["command"] = " ".join(command)
    return out


# ------------------------------------------------------------------------------------ #
# Statistics and tables                                                                  #
# ------------------------------------------------------------------------------------ #

def stats(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    if not values:
        return None
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "n": len(values)}


def fmt(s, scale=1.0, digits=2):
    if not s:
        return "n/a"
    return f"{s['median'] / scale:.{digits}f} [{s['min'] / scale:.{digits}f}-{s['max'] / scale:.{digits}f}]"


def fnum(v, digits=0, scale=1.0):
    return "n/a" if v is None else f"{v / scale:,.{digits}f}"


def grid_of(text):
    """'100x100' or '10000' (a square grid of about that many) -> (rows, cols)."""
    if "x" in text:
        r, c = text.lower().split("x")
        return int(r), int(c)
    n = int(float(text))
    side = int(round(math.sqrt(n)))
    return side, side


def summarize(record):
    """Adds medians, ratios and efficiencies to record['cases'] (in place); returns rows."""
    rows = []
    for case in record["cases"]:
        n = case["robots"]
        for ranks in record["ranks"]:
            lam = [r["atom_steps_per_s"] for r in case["lammps"].get(str(ranks), [])]
            row = {"grid": case["grid"], "robots": n, "edges": case["edges"], "bonds": case["n_edges"],
                   "ranks": ranks, "lammps": stats(lam),
                   "lammps_setup_s": stats([r["setup_s"] for r in case["lammps"].get(str(ranks), [])]),
                   "lammps_rss_kb": stats([r.get("rss_kb") for r in case["lammps"].get(str(ranks), [])]),
                   "lammps_step_s": stats([r["loop_s"] / r["steps"] for r in case["lammps"].get(str(ranks), [])]),
                   "apfsim": {}}
            for ex in record["exchanges"]:
                runs = case["apfsim"].get(f"{ex}/{ranks}", [])
                rate = [4.0 * r["robots"] * r["steps"] / r["loop_s"] for r in runs if r["loop_s"] > 0]
                entry = {"rate": stats(rate),
                         "step_s": stats([r["loop_s"] / r["steps"] for r in runs if r["steps"]]),
                         "bytes": runs[0]["bytes_per_step"] if runs else None,
                         "ghosts": runs[0]["ghosts"] if runs else None,
                         "reported_exchange": runs[0]["exchange"] if runs else None,
                         "setup_s": stats([r["setup_s"] if r["setup_s"] is not None else r["process_minus_loop_s"]
                                           for r in runs]),
                         "setup_from": ("summary" if runs and runs[0]["setup_s"] is not None
                                        else "process wall - loop"),
                         "rss_kb": stats([r["rss_kb"] for r in runs])}
                if entry["rate"] and row["lammps"]:
                    entry["ratio"] = entry["rate"]["median"] / row["lammps"]["median"]
                row["apfsim"][ex] = entry
            rows.append(row)
    # parallel efficiency 1 -> max ranks, from the medians
    for row in rows:
        if row["ranks"] == 1:
            continue
        base = next((r for r in rows if r["grid"] == row["grid"] and r["ranks"] == 1), None)
        if not base:
            continue
        p = row["ranks"]
        if row["lammps"] and base["lammps"]:
            row["lammps_efficiency"] = row["lammps"]["median"] / (p * base["lammps"]["median"])
        for ex, entry in row["apfsim"].items():
            b = base["apfsim"].get(ex)
            if entry["rate"] and b and b["rate"]:
                entry["efficiency"] = entry["rate"]["median"] / (p * b["rate"]["median"])
    return rows


def markdown(record, rows):
    ex = record["exchanges"]
    out = [f"Run of {record['date']} on {record['machine']['cpu']} ({record['machine']['cores']} cores, "
           f"load average at start {record['machine']['loadavg']}); "
           + (f"apfsim {record['apfsim']} ({record['apfsim_version']}), " if ex else "LAMMPS only, ")
           + f"{record['lammps_version']}; {record['repeat']} interleaved rounds, "
           "median [min-max]. apfsim: M robot-stages/s (4 per RK4 step); LAMMPS: M atom-steps/s; "
           "ratio = apfsim / LAMMPS at the same N and ranks.", ""]
    head = "| network | N | ranks | LAMMPS M atom-steps/s |"
    sep = "| --- | ---: | ---: | --- |"
    for e in ex:
        head += f" apfsim {e} M robot-stages/s | ratio |"
        sep += " --- | ---: |"
    out += [head, sep]
    for r in rows:
        line = f"| {r['edges']} {r['grid']} | {r['robots']:,} | {r['ranks']} | {fmt(r['lammps'], 1e6)} |"
        for e in ex:
            a = r["apfsim"].get(e, {})
            line += f" {fmt(a.get('rate'), 1e6)} | {a['ratio']:.2f} |" if a.get("ratio") else \
                    f" {fmt(a.get('rate'), 1e6)} | n/a |"
        out.append(line)
    out += ["", "Parallel efficiency 1 -> 2 ranks (rate on P ranks / (P x rate on 1 rank), medians):", ""]
    head = "| network | N | ranks | LAMMPS |" + "".join(f" apfsim {e} |" for e in ex)
    out += [head, "| --- | ---: | ---: | ---: |" + " ---: |" * len(ex)]
    for r in rows:
        if r["ranks"] == 1:
            continue
        line = f"| {r['edges']} {r['grid']} | {r['robots']:,} | {r['ranks']} | " + \
               (f"{100 * r['lammps_efficiency']:.0f}% |" if r.get("lammps_efficiency") else "n/a |")
        for e in ex:
            eff = r["apfsim"].get(e, {}).get("efficiency")
            line += f" {100 * eff:.0f}% |" if eff else " n/a |"
        out.append(line)
    out += ["", "Exchange: time per RK4 step, bytes sent per rank per step and ghosts per rank "
            "(min / avg / max over ranks, from apfsim's summary), setup time (median), peak memory per rank "
            "(max RSS, median over runs):", "",
            "| network | N | ranks | exchange | ms per step (apfsim: RK4, 4 force evaluations; LAMMPS: Verlet, 1) | bytes sent / rank / step | ghosts / rank | setup s | MB / rank |",
            "| --- | ---: | ---: | --- | --- | --- | --- | --- | ---: |"]
    for r in rows:
        for e in ex:
            a = r["apfsim"].get(e, {})
            b = a.get("bytes")
            g = a.get("ghosts")
            trip = (lambda t: "n/a" if not t else " / ".join(f"{v:,.0f}" for v in t))
            rss = a.get("rss_kb")
            shown = e if a.get("reported_exchange") in (None, e) else f"{e} (summary: {a['reported_exchange']})"
            out.append(f"| {r['edges']} {r['grid']} | {r['robots']:,} | {r['ranks']} | {shown} | "
                       f"{fmt(a.get('step_s'), 1e-3, 3)} | {trip(b)} | {trip(g)} | {fmt(a.get('setup_s'))} | "
                       f"{fnum(rss['median'] if rss else None, 0, 1024)} |")
        lrss = r.get("lammps_rss_kb")
        out.append(f"| {r['edges']} {r['grid']} | {r['robots']:,} | {r['ranks']} | LAMMPS | "
                   f"{fmt(r.get('lammps_step_s'), 1e-3, 3)} | | | "
                   f"{fmt(r.get('lammps_setup_s'))} | {fnum(lrss['median'] if lrss else None, 0, 1024)} |")
    c2 = record.get("case2")
    if c2:
        out += ["", f"Case 2 (configs/case2_navigation.cfg, 3 robots, 3 ranks on {record['machine']['cores']} cores, "
                f"text output): time loop wall, median [min-max] of {len(c2['new'])} interleaved runs:", "",
                "| binary | loop s | process s |", "| --- | --- | --- |",
                f"| baseline {c2['baseline_binary']} | {fmt(stats([r['loop_s'] for r in c2['baseline']]), 1, 3)} | "
                f"{fmt(stats([r['wall_s'] for r in c2['baseline']]), 1, 3)} |",
                f"| new {record['apfsim']} | {fmt(stats([r['loop_s'] for r in c2['new']]), 1, 3)} | "
                f"{fmt(stats([r['wall_s'] for r in c2['new']]), 1, 3)} |",
                "", f"new / baseline (loop medians): {c2['ratio']:.3f}"]
    out += ["", "Commands (one of each): " + "; ".join(f"`{c}`" for c in record["commands"])]
    return "\n".join(out) + "\n"


def replace_section(path, name, text):
    """Rewrites what lies between '<!-- bench_scale:NAME -->' and '<!-- /bench_scale:NAME -->'."""
    begin, end = f"<!-- bench_scale:{name} -->", f"<!-- /bench_scale:{name} -->"
    with open(path) as f:
        doc = f.read()
    if begin not in doc or end not in doc:
        sys.exit(f"bench_scale: {path} has no {begin} ... {end} section")
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    with open(path, "w") as f:
        f.write(head + begin + "\n" + text + end + tail)


def publish(text, record, json_path, markdown_path, section):
    """Prints the table TEXT, writes RECORD to json_path and TEXT into markdown_path's
    bench_scale:SECTION (each when given)."""
    print(text)
    if json_path:
        with open(json_path, "w") as f:
            json.dump(record, f, indent=1)
    if markdown_path:
        replace_section(markdown_path, section, text)


def machine():
    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "loadavg": " ".join(f"{v:.2f}" for v in os.getloadavg()),
            "host": platform.node(), "kernel": platform.release()}


def version_of(command):
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=30,
                              env={**os.environ, **MPI_ENV}, input="")
        return (done.stdout + done.stderr).strip().splitlines()[0]
    except (OSError, subprocess.TimeoutExpired, IndexError):
        return "?"


def time_configs(apfsim, configs, ranks, sets, repeat):
    """--configs: every configuration on every rank count, --repeat times interleaved;
    prints median / min / max loop seconds and the ratio to the first row."""
    settings = dict(s.split("=", 1) for s in sets)
    cases = [(c, r) for c in configs for r in ranks]
    times = {case: [] for case in cases}
    steps = {}
    with tempfile.TemporaryDirectory(prefix="bench_scale_") as work:
        for _ in range(repeat):
            for config, p in cases:
                # the repeats rerun into one directory (run_apfsim passes --overwrite); ranks
                # beyond the cores must yield when they wait
                r = run_apfsim(apfsim, p, config, work, settings, rss=False,
                               env={"OMPI_MCA_mpi_yield_when_idle": "1"})
                steps[(config, p)] = r["steps"]
                times[(config, p)].append(r["loop_s"])
    base = None
    print(f"{'config':40} {'ranks':>5} {'steps':>7} {'median s':>9} {'min s':>8} {'max s':>8} {'ratio':>6}")
    for case in cases:
        median = statistics.median(times[case])
        base = base or median
        print(f"{case[0]:40} {case[1]:5d} {steps[case]:7d} {median:9.4f} {min(times[case]):8.4f} "
              f"{max(times[case]):8.4f} {median / base:6.2f}")


# ------------------------------------------------------------------------------------ #
# main                                                                                   #
# ------------------------------------------------------------------------------------ #

def main():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apfsim", default=os.path.join(here, "build/release/apfsim"))
    parser.add_argument("--lmp", default="lmp")
    parser.add_argument("--grids", default="100x100,316x316,1000x1000",
                        help="comma-separated RxC grids, or N for a square grid of about N (default: %(default)s)")
    parser.add_argument("--ranks", default=None, help="comma-separated rank counts (default 1,2; 1,2,3 with --configs)")
    parser.add_argument("--exchanges", default="neighbor,allgather")
    parser.add_argument("--edges", choices=["radius", "delaunay"], default="radius",
                        help="radius: radius-1.5 graph (4 edges per robot); delaunay: 3 per robot "
                             "(LAMMPS takes apfsim's own edges from a text-output probe run, see --delaunay-probe)")
    parser.add_argument("--radius", type=float, default=1.5)
    parser.add_argument("--delaunay-probe", type=int, default=100000,
                        help="largest N for which apfsim writes its Delaunay edges.dat for LAMMPS to read; "
                             "larger grids use the diagonal that probe found (default %(default)s)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--work", type=float, default=1e8,
                        help="force evaluations per run and program: LAMMPS steps = work / N, "
                             "apfsim steps = work / (4 N), at least 20 and 5 (default %(default)g)")
    parser.add_argument("--baseline-apfsim", help="time case 2 (3 robots, 3 ranks) with this binary and --apfsim")
    parser.add_argument("--case2-repeat", type=int, default=7)
    parser.add_argument("--data-dir", default="/work/bench-data", help="LAMMPS data files (kept, reused)")
    parser.add_argument("--markdown", default=os.path.join(here, "docs/performance.md"),
                        help="rewrite its bench_scale:table section ('' for none)")
    parser.add_argument("--json", default=os.path.join(here, "docs/performance.json"))
    parser.add_argument("--scaling", nargs="?", const="2,4,8,16,32,64", default=None, metavar="P_LIST",
                        help="then run scripts/bench_scaling.py (ghost census on P_LIST ranks, default "
                             "2,...,64, and the 10^8-robot projection from this run's rate)")
    parser.add_argument("--scaling-grid", default="1000x1000")
    parser.add_argument("--scaling-markdown", default=os.path.join(here, "docs/scaling.md"))
    parser.add_argument("--scaling-json", default=os.path.join(here, "docs/scaling.json"))
    parser.add_argument("--section", default="table", help="the bench_scale:SECTION of --markdown to rewrite")
    parser.add_argument("--from-json", metavar="PATH",
                        help="run nothing: render the tables of JSON records written before (comma-separated)")
    parser.add_argument("--mpi-args", default="",
                        help="extra mpiexec options for every run of both programs (default none: Open MPI's "
                             "own binding, one rank per core; e.g. '--bind-to none' on a machine busy with "
                             "other work)")
    parser.add_argument("--no-rss", action="store_true", help="do not wrap runs in /usr/bin/time")
    parser.add_argument("--configs", nargs="+", metavar="CFG",
                        help="time these configurations instead (see above); --ranks, --repeat and --set apply")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="with --configs: passed to apfsim as --set")
    args = parser.parse_args()
    if args.configs:
        ranks = [int(r) for r in (args.ranks or "1,2,3").split(",")]
        time_configs(os.path.abspath(args.apfsim), args.configs, ranks, args.set, args.repeat)
        return
    if args.set:
        parser.error("--set applies to --configs only")

    if args.from_json:
        texts = []
        for path in args.from_json.split(","):
            with open(path) as f:
                record = json.load(f)
            texts.append(markdown(record, summarize(record)))
        text = "\n".join(texts)
        print(text)
        if args.markdown:
            replace_section(args.markdown, args.section, text)
        return
    global MPI_ARGS
    MPI_ARGS = args.mpi_args.split()
    apfsim = os.path.abspath(args.apfsim)
    ranks = [int(r) for r in (args.ranks or "1,2").split(",")]
    exchanges = [e for e in args.exchanges.split(",") if e]  # "": LAMMPS only
    grids = [grid_of(g) for g in args.grids.split(",") if g]
    record = {"date": datetime.datetime.now().isoformat(timespec="seconds"), "machine": machine(),
              "apfsim": apfsim, "apfsim_version": version_of([apfsim, "--version"]),
              "lammps_version": version_of([args.lmp, "-h"]).strip(), "ranks": ranks, "exchanges": exchanges,
              "repeat": args.repeat, "work": args.work, "mpi_args": args.mpi_args, "model": bench_lammps.MODEL,
              "summary_expected": SUMMARY_EXPECTED, "cases": [], "commands": []}
    work = tempfile.mkdtemp(prefix="bench_scale_")
    diagonal = "ne"
    try:
        for rows, cols in grids:
            n = rows * cols
            config = os.path.join(work, f"grid_{rows}x{cols}.cfg")
            with open(config, "w") as f:
                f.write(apfsim_config(rows, cols, args.edges, args.radius))
            edges_file = None
            if args.edges == "delaunay" and n <= args.delaunay_probe:
                probe = os.path.join(work, f"probe_{rows}x{cols}")
                run_apfsim(apfsim, 1, config, probe, {"simulation.output_format": '"text"',
                                                      "simulation.steps": 1, "simulation.t_end": 0.01}, rss=False)
                edges_file = os.path.join(probe, "edges.dat")
                if not os.path.exists(edges_file):
                    sys.exit(f"bench_scale: apfsim wrote no {edges_file} (needs the generators work)")
                found = bench_lammps.diagonal_of(bench_lammps.read_edges_dat(edges_file), cols)
                diagonal = max(found, key=found.get)
                print(f"bench_scale: apfsim's Delaunay edges of {rows} x {cols}: diagonals {found}", flush=True)
            lsteps = max(20, int(args.work // n))
            asteps = max(5, int(args.work // (4 * n)))
            script, n_edges, written = bench_lammps.prepare(
                args.data_dir, rows, cols, 1.0, args.edges, args.radius, diagonal, edges_file, lsteps)
            case = {"grid": f"{rows}x{cols}", "robots": n, "edges": args.edges, "n_edges": n_edges,
                    "lammps_steps": lsteps, "apfsim_steps": asteps, "lammps_data_write_s": written,
                    "lammps_input": script, "apfsim_config": config, "diagonal": diagonal if args.edges == "delaunay" else None,
                    "lammps": {}, "apfsim": {}}
            jobs = [("lammps", p, None) for p in ranks] + [("apfsim", p, e) for e in exchanges for p in ranks]
            settings = {"simulation.steps": asteps, "simulation.t_end": repr(asteps * bench_lammps.MODEL["dt"])}
            for round_ in range(args.repeat):
                k = round_ % len(jobs)
                for kind, p, ex in jobs[k:] + jobs[:k]:
                    if kind == "lammps":
                        r = bench_lammps.run(script, p, args.lmp, rss=not args.no_rss, mpi_args=MPI_ARGS)
                        case["lammps"].setdefault(str(p), []).append(r)
                        print(f"  {rows}x{cols} LAMMPS np {p}: {r['atom_steps_per_s'] / 1e6:.2f} M atom-steps/s",
                              flush=True)
                    else:
                        r = run_apfsim(apfsim, p, config, os.path.join(work, "out"),
                                       {**settings, "simulation.exchange": f'"{ex}"'}, rss=not args.no_rss)
                        if r["robots"] != n or r["ranks"] != p:
                            sys.exit(f"bench_scale: apfsim ran {r['robots']} robots on {r['ranks']} ranks, "
                                     f"expected {n} on {p}")
                        case["apfsim"].setdefault(f"{ex}/{p}", []).append(r)
                        print(f"  {rows}x{cols} apfsim {ex} np {p}: "
                              f"{4 * n * r['steps'] / r['loop_s'] / 1e6:.2f} M robot-stages/s", flush=True)
                    if round_ == 0 and p == max(ranks) and ex in (None, *exchanges[:1]) and not record["cases"]:
                        record["commands"].append(r["command"])
            record["cases"].append(case)
        if args.baseline_apfsim:
            c2cfg = os.path.join(here, "configs/case2_navigation.cfg")
            c2 = {"baseline_binary": os.path.abspath(args.baseline_apfsim), "baseline": [], "new": []}
            for round_ in range(args.case2_repeat):
                pair = [("baseline", c2["baseline_binary"]), ("new", apfsim)]
                for which, binary in (pair if round_ % 2 == 0 else pair[::-1]):
                    # 3 ranks on 2 cores: ranks that wait must yield
                    r = run_apfsim(binary, 3, c2cfg, os.path.join(work, f"case2_{which}"), {}, rss=False,
                                   env={"OMPI_MCA_mpi_yield_when_idle": "1"})
                    c2[which].append(r)
            c2["ratio"] = (statistics.median(r["loop_s"] for r in c2["new"]) /
                           statistics.median(r["loop_s"] for r in c2["baseline"]))
            record["case2"] = c2
            record["commands"].append(c2["new"][0]["command"])
    finally:
        shutil.rmtree(work, ignore_errors=True)
    rows = summarize(record)
    record["summary"] = rows
    text = markdown(record, rows)
    publish(text, record, args.json, args.markdown, args.section)
    if args.scaling:
        command = [sys.executable, os.path.join(here, "scripts/bench_scaling.py"), "--apfsim", apfsim,
                   "--grid", args.scaling_grid, "--ranks-list", args.scaling, "--performance", args.json,
                   "--markdown", args.scaling_markdown, "--json", args.scaling_json]
        print(" ".join(command), flush=True)
        sys.exit(subprocess.run(command).returncode)


if __name__ == "__main__":
    main()
