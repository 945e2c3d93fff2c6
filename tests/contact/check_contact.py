#!/usr/bin/env python3
"""Robot-robot contact (run/duty_contact.c) against an independent brute-force reference.

reference CONFIG RANKS...: the config (contact = "count", output every step) on each rank
    count; every run exits 0 and writes the same data files as the first, byte for byte
    (Robot*.dat, robots.dat, edges.dat);
    numpy over all N (N - 1) / 2 pairs of the Robot*.dat positions at every step gives the
    entries into contact (a pair counts when it goes below r_i + r_j, again only after it
    separated) and the smallest separation |q_i - q_j| - r_i - r_j (with its step and pair),
    which summary.json's robot_contact must match on every rank count.
stop CONFIG RANKS...: the same config with contact = "stop": every run exits 1 with
    failure robot_collision, its reason names the first pair numpy finds in contact
    (lowest (i, j) at the first step with one) and that step, and every Robot*.dat has
    complete rows up to the step before it.
restart CONFIG RANKS RESTART_RANKS: the config (contact = "count") uninterrupted on RANKS
    ranks, and again with checkpoints every 140 steps, restarted from its last
    (step 280) on RESTART_RANKS ranks: the restart exits 0, its Robot*.dat are the
    uninterrupted run's byte for byte, and summary.json's robot_contact is the same (the
    checkpoint's section "contact" carries the count and the smallest separation; the
    pairs in contact at step 280 are not counted twice: numpy finds some).
Radii: body_radius of each robot (a list) or of the layout, read from the config.

Usage: check_contact.py MPIEXEC APFSIM OUT_DIR reference|stop CONFIG RANKS... [--set KEY=VALUE...]
       check_contact.py MPIEXEC APFSIM OUT_DIR restart CONFIG RANKS RESTART_RANKS
(stop reads the reference run's directory: run reference first.)"""
import filecmp
import glob
import json
import os
import re
import subprocess
import sys

import numpy as np

failures = 0


def check(what, ok):
    global failures
    print(("ok   " if ok else "FAIL ") + what)
    failures += 0 if ok else 1


def run(mpiexec, apfsim, ranks, config, out, extra):
    command = [mpiexec, "-n", str(ranks), apfsim, "-q", "--overwrite", "-o", out] + extra + [config]
    return subprocess.run(command, capture_output=True, text=True, timeout=600)


def radii_of(config, names):
    text = open(config).read()
    listed = dict(re.findall(r'name\s*=\s*"([^"]+)";[^}]*?body_radius\s*=\s*([0-9.eE+-]+)', text))
    uniform = re.search(r"layout\s*=.*?body_radius\s*=\s*([0-9.eE+-]+)", text)
    return np.array([float(listed[n]) if n in listed else float(uniform.group(1)) for n in names])


def positions(out):
    """names (index order) and positions [steps, robots, 2] of the Robot*.dat files."""
    robots = []
    for path in glob.glob(os.path.join(out, "Robot*.dat")):
        with open(path) as f:
            head = [next(f) for _ in range(3)]
        m = re.match(r"# robot: (\S+) \(index (\d+) of", head[2])
        data = np.loadtxt(path, comments="#", ndmin=2)
        robots.append((int(m.group(2)), m.group(1), data[:, [1, 3]]))
    robots.sort()
    return [r[1] for r in robots], np.stack([r[2] for r in robots], axis=1)


def brute_force(q, r):
    """per step: separations of all pairs i < j (canonical: i's operands first)."""
    n = q.shape[1]
    i, j = np.triu_indices(n, 1)
    d = q[:, i, :] - q[:, j, :]
    sep = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]) - (r[i] + r[j])
    return i, j, sep


def data_files(out):
    """Robot*.dat, robots.dat, edges.dat (diagnostics.dat's sums follow the ranks' order)."""
    return sorted(os.path.basename(p) for p in glob.glob(os.path.join(out, "*.dat"))
                  if os.path.basename(p) != "diagnostics.dat")


def restart(mpiexec, apfsim, out_dir, config, ranks, restart_ranks):
    name = os.path.splitext(os.path.basename(config))[0]
    whole, part = os.path.join(out_dir, f"{name}_whole"), os.path.join(out_dir, f"{name}_restarted")
    check("uninterrupted run: exit 0", run(mpiexec, apfsim, ranks, config, whole, []).returncode == 0)
    first = run(mpiexec, apfsim, ranks, config, part, ["--set", "simulation.checkpoint_every=140"])
    check("run with checkpoints: exit 0", first.returncode == 0)
    command = [mpiexec, "-n", str(restart_ranks), apfsim, "-q", "--restart", os.path.join(part, "checkpoint.bin")]
    again = subprocess.run(command, capture_output=True, text=True, timeout=600)
    check(f"restart from step 280 on {restart_ranks} ranks: exit 0 {again.stderr[-300:]}", again.returncode == 0)
    a = json.load(open(os.path.join(whole, "summary.json")))
    b = json.load(open(os.path.join(part, "summary.json")))
    check(f"restart began at step 280 (start_step {b['start_step']})", b["start_step"] == 280)
    check(f"robot_contact the uninterrupted run's: {b['robot_contact']} == {a['robot_contact']}",
          a["robot_contact"] == b["robot_contact"])
    files = [f for f in data_files(whole) if f.startswith("Robot")]
    check(f"Robot files identical ({len(files)})", all(filecmp.cmp(os.path.join(whole, f), os.path.join(part, f),
                                                                  shallow=False) for f in files))
    names, q = positions(whole)
    _, _, sep = brute_force(q, radii_of(config, names))
    check(f"numpy: {int((sep[280] < 0).sum())} pairs in contact at step 280 (the test tests the repeat)",
          (sep[280] < 0).any())
    print(f"check_contact: {failures} failed")
    return 1 if failures else 0


def main():
    mpiexec, apfsim, out_dir, mode, config = sys.argv[1:6]
    if mode == "restart":
        return restart(mpiexec, apfsim, out_dir, config, int(sys.argv[6]), int(sys.argv[7]))
    rest = sys.argv[6:]
    sets = rest[rest.index("--set"):] if "--set" in rest else []
    ranks = [int(x) for x in rest[:len(rest) - len(sets)]]
    name = os.path.splitext(os.path.basename(config))[0] + ("_" + re.sub(r"\W+", "_", "".join(sets[1::2])) if sets else "")
    first = None
    for n in ranks:
        out = os.path.join(out_dir, f"{name}_{mode}_np{n}")
        extra = sets + (["--set", 'simulation.contact="stop"'] if mode == "stop" else [])
        p = run(mpiexec, apfsim, n, config, out, extra)
        summary = json.load(open(os.path.join(out, "summary.json")))
        names, q = positions(out)
        r = radii_of(config, names)
        i, j, sep = brute_force(q, r)
        touching = sep < 0
        if mode == "reference":
            check(f"{name} np{n}: exit 0", p.returncode == 0)
            entered = touching[0].sum() + (touching[1:] & ~touching[:-1]).sum()
            contact = summary["robot_contact"]
            check(f"{name} np{n}: contacts {contact['contacts']} == numpy's {entered}", contact["contacts"] == entered)
            check(f"{name} np{n}: numpy finds contacts (the case tests something)", entered > 0)
            step, k = np.unravel_index(np.argmin(sep), sep.shape)
            smallest = contact["min_separation"]
            check(f"{name} np{n}: min separation {smallest['min']!r} == numpy's {sep[step, k]!r}",
                  abs(smallest["min"] - sep[step, k]) <= 1e-12)
            check(f"{name} np{n}: at step {smallest['step']} pair {smallest['robot_indices']} (numpy: {step}, "
                  f"[{i[k]}, {j[k]}])", smallest["step"] == step and smallest["robot_indices"] == [i[k], j[k]])
        else:
            check(f"{name} np{n}: exit 1", p.returncode == 1)
            check(f"{name} np{n}: failure robot_collision", summary["failure"] == "robot_collision")
            # the run stopped at the first step with a contact: its rows end the step before
            hit = int(np.argmax(touching.any(axis=1))) if touching.any() else -1
            stop = q.shape[0]  # rows written: steps 0 .. stop - 1
            ref_names, qr = positions(os.path.join(out_dir, f"{name}_reference_np{ranks[0]}"))
            _, _, sep_ref = brute_force(qr, r)
            first_hit = int(np.argmax((sep_ref < 0).any(axis=1)))
            k = int(np.argmax(sep_ref[first_hit] < 0))
            pair = (names[i[k]], names[j[k]])
            check(f"{name} np{n}: first contact at step {first_hit} (numpy), rows 0 .. {stop - 1} kept",
                  hit == -1 and stop == first_hit)
            check(f"{name} np{n}: reason names {pair} and step {first_hit}: {summary['reason']}",
                  f"robots {pair[0]} and {pair[1]} collided" in summary["reason"] and
                  f"(step {first_hit} of" in summary["reason"])
        if first is None:
            first = out
        else:
            same = all(filecmp.cmp(os.path.join(first, f), os.path.join(out, f), shallow=False)
                       for f in data_files(first))
            check(f"{name} np{n}: data files identical to np{ranks[0]}'s ({len(data_files(first))} files)",
                  same and data_files(first) == data_files(out))
            a = json.load(open(os.path.join(first, "summary.json")))
            check(f"{name} np{n}: summary.json's robot_contact identical to np{ranks[0]}'s",
                  a["robot_contact"] == summary["robot_contact"] and a["reason"] == summary["reason"])
    print(f"check_contact: {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
