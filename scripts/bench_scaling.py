#!/usr/bin/env python3
"""Weak-scaling projection of apfsim's neighbor exchange (docs/scaling.md).

1. Census: for P = 2, 4, ..., 64 ranks on a grid with radius-1.5 edges, the ghosts per
   rank, the robots each rank sends per stage, the neighbour ranks (messages per stage)
   and the bytes sent per rank per RK4 step:
   - predicted here, independently of apfsim: robots sorted along a Hilbert curve of their
     grid cells (curve of order k, 2^k >= max(rows, cols), cell (col, row)), cut into P
     contiguous blocks of floor(r N / P) .. floor((r + 1) N / P), every edge that crosses
     blocks makes each end a ghost of the other's rank;
   - measured (--apfsim): apfsim run with P ranks (oversubscribed: counts, not timings),
     output "none", exchange "neighbor", 1 step; ghosts / bytes / neighbours parsed from
     its summary (bench_scale.SUMMARY_EXPECTED).
2. Model: the per-step time for --robots robots on --ranks ranks of a cluster with
   latency --alpha and bandwidth --beta per link, from the census (ghosts and messages of
   the busiest rank, scaled as sqrt(n) to n = robots / ranks robots per rank) and the
   compute rate per core (robot-stages/s) measured by bench_scale.py (docs/performance.json)
   or given with --rate.

Bytes: a robot's state is STATE_BYTES = 4 doubles (x, y, vx, vy); the stage-coupled RK4
exchanges states 4 times per step, so a rank sends 4 * 32 * (robots it sends) bytes per
step; allgather sends its block to P - 1 ranks: 4 * 32 * n_local * (P - 1).
It rewrites the bench_scaling section of docs/scaling.md and writes docs/scaling.json.
"""
import argparse
import json
import math
import os
import statistics
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_lammps  # noqa: E402
import bench_scale  # noqa: E402

STATE_BYTES = 32
STAGES = 4


def hilbert_key(x, y, order):
    """Index along the Hilbert curve of order `order` of integer cells (x, y), vectorized
    (the classic rotate-and-flip walk from the top bit down)."""
    x = np.asarray(x, dtype=np.int64).copy()
    y = np.asarray(y, dtype=np.int64).copy()
    d = np.zeros_like(x)
    s = 1 << (order - 1)
    while s > 0:
        rx = ((x & s) > 0).astype(np.int64)
        ry = ((y & s) > 0).astype(np.int64)
        d += s * s * ((3 * rx) ^ ry)
        # rotate the quadrant so the sub-curve has the standard orientation
        flip = (ry == 0) & (rx == 1)
        x = np.where(flip, s - 1 - x, x)
        y = np.where(flip, s - 1 - y, y)
        swap = ry == 0
        x, y = np.where(swap, y, x), np.where(swap, x, y)
        s >>= 1
    return d


def hilbert_owner(rows, cols, ranks):
    """Rank of each robot k = row * cols + col under the Hilbert block partition."""
    order = max(1, math.ceil(math.log2(max(rows, cols))))
    col, row = np.meshgrid(np.arange(cols), np.arange(rows))
    key = hilbert_key(col.ravel(), row.ravel(), order)
    rank_of_position = np.empty(rows * cols, dtype=np.int64)
    n = rows * cols
    bounds = (np.arange(ranks + 1) * n) // ranks
    sizes = np.diff(bounds)
    rank_of_position[np.argsort(key, kind="stable")] = np.repeat(np.arange(ranks), sizes)
    return rank_of_position, sizes


def census(rows, cols, ranks, pairs=None, radius=1.5):
    """Per-rank ghosts, robots sent, neighbour ranks and bytes per step (dict of arrays)."""
    if pairs is None:
        pairs = bench_lammps.grid_edges(rows, cols, 1.0, "radius", radius)
    owner, sizes = hilbert_owner(rows, cols, ranks)
    oi, oj = owner[pairs[:, 0]], owner[pairs[:, 1]]
    cross = oi != oj
    # (receiving rank, ghost robot) pairs, both directions of each crossing edge
    recv = np.concatenate([oi[cross], oj[cross]])
    ghost = np.concatenate([pairs[cross, 1], pairs[cross, 0]])
    n = rows * cols
    uniq = np.unique(recv * n + ghost)
    recv_u, ghost_u = uniq // n, uniq % n
    ghosts = np.bincount(recv_u, minlength=ranks)
    sent = np.bincount(owner[ghost_u], minlength=ranks)  # each (receiver, robot) is one send
    links = np.unique(recv_u * ranks + owner[ghost_u])
    neighbours = np.bincount(links // ranks, minlength=ranks)
    return {"ranks": ranks, "n_local": sizes, "ghosts": ghosts, "sent": sent, "neighbours": neighbours,
            "bytes_per_step": STAGES * STATE_BYTES * sent,
            "allgather_bytes_per_step": STAGES * STATE_BYTES * sizes * (ranks - 1)}


def mma(a):
    a = np.asarray(a, dtype=float)
    return [float(a.min()), float(a.mean()), float(a.max())]


def measure(apfsim, rows, cols, ranks, radius):
    """apfsim's own ghosts / bytes / neighbours on `ranks` ranks (one step, output none)."""
    with tempfile.TemporaryDirectory() as work:
        config = os.path.join(work, "grid.cfg")
        with open(config, "w") as f:
            f.write(bench_scale.apfsim_config(rows, cols, "radius", radius))
        r = bench_scale.run_apfsim(apfsim, ranks, config, os.path.join(work, "out"),
                                   {"simulation.steps": 1, "simulation.t_end": 0.01,
                                    "simulation.exchange": '"neighbor"'}, rss=False,
                                   env={"OMPI_MCA_mpi_yield_when_idle": "1"})
    return {k: r[k] for k in ("ghosts", "bytes_per_step", "neighbors", "exchange", "setup_s", "command")}


def model(robots, ranks, rate, alpha, beta, ghost_const, messages, sent_over_ghosts=1.0, ranks_per_link=1):
    """Per-step time (s) of stage-coupled RK4 with the neighbor exchange, no overlap:
    4 stages x (compute + messages x alpha + bytes / (beta / ranks_per_link)) + one
    agreement reduction (ceil(log2 P) x alpha) per step. Ghosts of the busiest rank:
    ghost_const x sqrt(n). ranks_per_link > 1: that many ranks share a node's link and all
    their messages leave the node (the worst case)."""
    beta = beta / ranks_per_link
    n = robots / ranks
    ghosts = ghost_const * math.sqrt(n)
    sent = sent_over_ghosts * ghosts
    compute = n / rate
    comm = messages * alpha + sent * STATE_BYTES / beta
    agree = math.ceil(math.log2(ranks)) * alpha
    step = STAGES * (compute + comm) + agree
    # today's design for comparison: every rank receives every state (ring allgather)
    allgather = STAGES * (compute + math.ceil(math.log2(ranks)) * alpha
                          + (ranks - 1) / ranks * robots * STATE_BYTES / beta) + agree
    return {"robots": robots, "ranks": ranks, "ranks_per_link": ranks_per_link, "n_local": n, "ghosts": ghosts, "sent": sent,
            "messages": messages, "compute_stage_s": compute, "comm_stage_s": comm, "agree_step_s": agree,
            "step_s": step, "bytes_per_step": STAGES * STATE_BYTES * sent,
            "efficiency": STAGES * compute / step, "allgather_step_s": allgather, "robot_stages_per_s": STAGES * robots / step}


def rate_from_performance(path):
    """apfsim neighbor, 1 rank, the largest N: median robot-stages/s (None when absent)."""
    try:
        with open(path) as f:
            record = json.load(f)
    except (OSError, ValueError):
        return None, None
    best = None
    for row in record.get("summary", []):
        a = row.get("apfsim", {}).get("neighbor", {})
        if row.get("ranks") == 1 and a.get("rate") and (best is None or row["robots"] > best[0]):
            best = (row["robots"], a["rate"]["median"])
    return (best[1], f"{path}: apfsim neighbor, 1 rank, N = {best[0]:,}") if best else (None, None)


def main():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--grid", default="1000x1000", help="RxC grid of the census (default %(default)s)")
    parser.add_argument("--ranks-list", default="2,4,8,16,32,64")
    parser.add_argument("--weak", type=float, default=None, metavar="N_PER_RANK",
                        help="weak census: for each P a square grid of about P x N_PER_RANK robots "
                             "(e.g. 97656 = 10^8 / 1024) instead of --grid")
    parser.add_argument("--radius", type=float, default=1.5)
    parser.add_argument("--apfsim", help="also measure apfsim's own counts on each P (oversubscribed)")
    parser.add_argument("--robots", type=float, default=1e8)
    parser.add_argument("--ranks", type=int, default=1024)
    parser.add_argument("--alpha", type=float, default=1.5e-6, help="latency per message, s (default %(default)g)")
    parser.add_argument("--beta", type=float, default=12.5e9, help="bandwidth per link, B/s (default %(default)g)")
    parser.add_argument("--ranks-per-link", type=int, default=64,
                        help="the sensitivity row: that many ranks share one link (default %(default)s)")
    parser.add_argument("--rate", type=float, help="robot-stages/s per core (default: from --performance)")
    parser.add_argument("--performance", default=os.path.join(here, "docs/performance.json"))
    parser.add_argument("--markdown", default=os.path.join(here, "docs/scaling.md"))
    parser.add_argument("--json", default=os.path.join(here, "docs/scaling.json"))
    parser.add_argument("--section", default="scaling", help="the bench_scale:SECTION of --markdown to rewrite")
    args = parser.parse_args()
    rows, cols = bench_scale.grid_of(args.grid)
    pairs = None if args.weak else bench_lammps.grid_edges(rows, cols, 1.0, "radius", args.radius)
    table = []
    for p in [int(v) for v in args.ranks_list.split(",")]:
        if args.weak:
            rows, cols = bench_scale.grid_of(str(p * args.weak))
        c = census(rows, cols, p, pairs, args.radius)
        entry = {"ranks": p, "grid": f"{rows}x{cols}", "n_local": mma(c["n_local"]), "hilbert_ghosts": mma(c["ghosts"]),
                 "hilbert_sent": mma(c["sent"]), "hilbert_neighbours": mma(c["neighbours"]),
                 "hilbert_bytes_per_step": mma(c["bytes_per_step"]),
                 "allgather_bytes_per_step": mma(c["allgather_bytes_per_step"]),
                 "hilbert_ghost_const": float(c["ghosts"].max() / math.sqrt(rows * cols / p))}
        if args.apfsim:
            entry["apfsim"] = measure(os.path.abspath(args.apfsim), rows, cols, p, args.radius)
            g = entry["apfsim"]["ghosts"]
            entry["apfsim_ghost_const"] = g[2] / math.sqrt(rows * cols / p) if g else None
        table.append(entry)
        print(f"P = {p:3d}: Hilbert ghosts/rank {entry['hilbert_ghosts'][0]:.0f} / {entry['hilbert_ghosts'][1]:.1f} / "
              f"{entry['hilbert_ghosts'][2]:.0f}, neighbours max {entry['hilbert_neighbours'][2]:.0f}"
              + (f"; apfsim ghosts {entry['apfsim']['ghosts']}, bytes {entry['apfsim']['bytes_per_step']}"
                 if args.apfsim else ""), flush=True)

    # the model's inputs: the largest P of the census (most ranks interior, as at 1024)
    last = table[-1]
    measured = args.apfsim and last.get("apfsim_ghost_const")
    ghost_const = last["apfsim_ghost_const"] if measured else last["hilbert_ghost_const"]
    neighbours = (last["apfsim"]["neighbors"][2] if measured and last["apfsim"].get("neighbors")
                  else last["hilbert_neighbours"][2])
    sent_ratio = last["hilbert_sent"][2] / last["hilbert_ghosts"][2]
    rate, rate_from = (args.rate, "--rate") if args.rate else rate_from_performance(args.performance)
    projection = None
    if rate:
        projection = model(args.robots, args.ranks, rate, args.alpha, args.beta, ghost_const, neighbours, sent_ratio)
        projection["shared_link"] = model(args.robots, args.ranks, rate, args.alpha, args.beta, ghost_const,
                                          neighbours, sent_ratio, args.ranks_per_link)
    record = {"grid": f"weak: a grid of about {args.weak:,.0f} robots per rank" if args.weak else f"{rows}x{cols} grid",
              "radius": args.radius, "census": table, "alpha": args.alpha,
              "beta": args.beta, "rate": rate, "rate_from": rate_from, "ghost_const": ghost_const,
              "ghost_const_from": "apfsim" if measured else "Hilbert prediction", "messages": neighbours,
              "projection": projection}
    text = markdown(record)
    bench_scale.publish(text, record, args.json, args.markdown, args.section)


def markdown(record):
    t = lambda v: "n/a" if not v else " / ".join(f"{x:,.0f}" for x in v)  # noqa: E731
    out = [f"Census ({record['grid']}), radius {record['radius']} edges (min / avg / max over ranks; "
           "predicted = the Hilbert block partition computed by scripts/bench_scaling.py; "
           "apfsim = its summary, when measured):", "",
           "| P | grid | robots / rank | ghosts / rank (predicted) | neighbour ranks (predicted) | bytes sent / rank / step (predicted) "
           "| ghosts / rank (apfsim) | bytes sent / rank / step (apfsim) | allgather bytes / rank / step |",
           "| ---: | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for e in record["census"]:
        a = e.get("apfsim") or {}
        out.append(f"| {e['ranks']} | {e['grid']} | {t(e['n_local'])} | {t(e['hilbert_ghosts'])} | {t(e['hilbert_neighbours'])} | "
                   f"{t(e['hilbert_bytes_per_step'])} | {t(a.get('ghosts'))} | {t(a.get('bytes_per_step'))} | "
                   f"{t(e['allgather_bytes_per_step'])} |")
    out += ["", f"Ghosts of the busiest rank / sqrt(robots per rank) at the largest P: {record['ghost_const']:.3f} "
            f"({record['ghost_const_from']}); neighbour ranks (messages per stage): {record['messages']:.0f}.", ""]
    p = record["projection"]
    if p:
        out += [f"Projection: {p['robots']:.3g} robots on {p['ranks']} ranks, alpha = {record['alpha'] * 1e6:g} us, "
                f"beta = {record['beta'] / 1e9:g} GB/s, compute rate {record['rate'] / 1e6:.2f} M robot-stages/s "
                f"per core ({record['rate_from']}):", "",
                "| quantity | value |", "| --- | ---: |",
                f"| robots per rank n | {p['n_local']:,.0f} |",
                f"| ghosts of the busiest rank | {p['ghosts']:,.0f} |",
                f"| robots it sends per stage | {p['sent']:,.0f} |",
                f"| messages per stage | {p['messages']:.0f} |",
                f"| bytes sent per rank per step | {p['bytes_per_step']:,.0f} |",
                f"| compute per stage | {p['compute_stage_s'] * 1e3:.3f} ms |",
                f"| exchange per stage (messages x alpha + bytes / beta) | {p['comm_stage_s'] * 1e6:.1f} us |",
                f"| agreement per step (ceil(log2 P) x alpha) | {p['agree_step_s'] * 1e6:.1f} us |",
                f"| **time per step** | **{p['step_s'] * 1e3:.2f} ms** |",
                f"| for comparison: allgather time per step (bandwidth (P-1)/P x N x 32 B / beta per stage) | "
                f"{p['allgather_step_s'] * 1e3:,.0f} ms |",
                f"| weak-scaling efficiency (compute / step) | {100 * p['efficiency']:.1f}% |",
                f"| whole-machine rate | {p['robot_stages_per_s'] / 1e9:.2f} G robot-stages/s |",
                "", f"Sensitivity: {p['shared_link']['ranks_per_link']} ranks sharing one link, every message "
                f"off-node: exchange {p['shared_link']['comm_stage_s'] * 1e6:.1f} us per stage, time per step "
                f"{p['shared_link']['step_s'] * 1e3:.2f} ms, efficiency {100 * p['shared_link']['efficiency']:.1f}%."]
    else:
        out += ["Projection: no compute rate yet (run scripts/bench_scale.py first, or give --rate)."]
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    main()
