#!/usr/bin/env python3
"""The safety filter in runs (control.safety; integrate/safety_filter.c) against independent
computations.

loop [--obstacle] [--deadlock]: the antipodal swap (configs/safety/antipodal_swap.cfg) with the filter, 3 s at
    output_every 1, against this file's own closed loop: RK4 with the filter's QP solved by
    quadprog at every stage, rows from issue 23's formulas (pair share alpha_i / (alpha_i +
    alpha_j), friction c / m v_i in the bound), neighbours within range, an obstacle and the
    workspace added (--obstacle), the nominal acceleration turned by the deadlock rule
    (--deadlock: this file's own turn, from docs/model.md's formula): every Robot*.dat row
    within 1e-7 of numpy's.
swap: the whole swap (10 s, output every step) with the filter: exit 0, no contact, the
    smallest centre distance over all pairs and rows >= D_s - 1e-9 (numpy), no infeasible
    stage, summary.json's min_h <= numpy's smallest h at the rows; without it contacts.
triangles: configs/safety/two_triangles.cfg as shipped (the filter on) runs to the end, the
    bodies apart at every row (numpy) and the triangles at rest apart at the end; without the
    filter and its limit (--set) it stops with robot_collision.
ranks CONFIG RANKS... [--set ...]: the config with the filter on each rank count: exit 0,
    the same Robot*.dat (byte for byte) and the same summary.json safety ledger as the first.
restart: configs/safety/antipodal_swap_filter.cfg cut to 300 steps on 2 ranks, uninterrupted,
    and again with a checkpoint every 140 steps restarted from its last (step 280) on 3
    ranks: the same Robot*.dat byte for byte (the filter's halo and lists are rebuilt on a
    restart: its answers do not depend on when they were built), safety.dat continued.
sweep: the shipped configs/safety/sweep_gamma_alpha.sweep over antipodal_swap_filter.cfg on 2
    ranks: 25 completed members; every member without an infeasible stage has
    min_robot_separation >= 0 (the guarantee), and some member has infeasible stages (the
    table shows both sides).
deadlock: swaps that deadlock under the filter alone, with control.safety.deadlock =
    "right_hand" (docs/model.md, "Deadlocks"): 4, 6, 8 (the shipped
    antipodal_swap_filter.cfg), 12 and 16 robots on circles, other body radii, alphas,
    gammas and ranges, and two rows of 4 head-on: each exits 0 with no contact and no
    infeasible stage, the smallest centre distance over every pair and output row (every
    step) >= D_s - 1e-9 and every robot within 0.05 of its goal at the end (numpy from the
    Robot*.dat files and the goals); the shipped file with deadlock = "none" stays short of
    its goals (> 1), so the rule is what gets them there.
infeasible: two robots head-on too fast to brake (tests/safety/headon.cfg): the QP is
    infeasible at some stages, summary.json counts them (infeasible_stages > 0) and the
    smallest h is negative.

Usage: check_filter.py MPIEXEC APFSIM OUT_DIR MODE [ARGS...]"""
import filecmp
import glob
import json
import math
import os
import re
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_safety import pair_h_b, reference_qp, right_hand_turn  # noqa: E402  the QP, h_ij, b_ij, the turn

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SWAP = os.path.join(ROOT, "configs/safety/antipodal_swap.cfg")
TRIANGLES = os.path.join(ROOT, "configs/safety/two_triangles.cfg")
ALPHA, GAMMA, RANGE, RADIUS = 4.0, 1.0, 2.0, 0.3
FILTER = ["--set", "control.max_acceleration=%r" % ALPHA, "--set", 'control.safety.type="barrier"',
          "--set", "control.safety.gamma=%r" % GAMMA, "--set", "control.safety.range=%r" % RANGE]
# the shipped two triangles without the filter and its limit: the run before the filter
WITHOUT = ["--set", 'control.safety.type="none"', "--set", 'control.max_acceleration="none"']
failures = passed = 0


def check(what, ok):
    global failures, passed
    print(("ok   " if ok else "FAIL ") + what)
    failures += 0 if ok else 1
    passed += 1 if ok else 0


def run(mpiexec, apfsim, ranks, config, out, extra):
    command = [mpiexec, "-n", str(ranks), apfsim, "-q", "--overwrite", "-o", out] + extra + [config]
    return subprocess.run(command, capture_output=True, text=True, timeout=900)


def trajectories(out):
    """names and states [rows, robots, 4] (x, y, vx, vy) of the Robot*.dat files, by index."""
    robots = []
    for path in glob.glob(os.path.join(out, "Robot*.dat")):
        with open(path) as f:
            head = [next(f) for _ in range(3)]
        m = re.match(r"# robot: (\S+) \(index (\d+) of", head[2])
        data = np.loadtxt(path, comments="#", ndmin=2)
        robots.append((int(m.group(2)), m.group(1), data[:, [1, 3, 2, 4]]))
    robots.sort()
    return [r[1] for r in robots], np.stack([r[2] for r in robots], axis=1)


def summary(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def swap_scene():
    text = open(SWAP).read()
    robots = re.findall(r"position = \[([^]]+)\];.*?target = \[([^]]+)\]", text)
    q = np.array([[float(x) for x in p.split(",")] for p, _ in robots])
    goals = np.array([[float(x) for x in t.split(",")] for _, t in robots])
    return q, goals


def smallest_distance(states):
    q = states[..., :2]
    i, j = np.triu_indices(q.shape[1], 1)
    d = q[:, i, :] - q[:, j, :]
    return float(np.min(np.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2)))


def smallest_h(states, alpha, distance, rng):
    """numpy's smallest h_ij over the rows, pairs within range."""
    best = math.inf
    n = states.shape[1]
    for row in states:
        for i in range(n):
            for j in range(n):
                dp, dv = row[i, :2] - row[j, :2], row[i, 2:] - row[j, 2:]
                if i != j and np.linalg.norm(dp) < rng:
                    best = min(best, pair_h_b(dp, dv, 2 * alpha, distance, GAMMA)[0])
    return best


# ------------------------------------------------------------------------------------------
# loop: an independent closed loop
# ------------------------------------------------------------------------------------------
def filtered_derivative(y, goals, gain, damping, mass, obstacle, workspace, deflection=None):
    """dy/dt of every robot, each commanded acceleration through its QP (quadprog); with a
    deflection, the QP's target turned by the deadlock rule first."""
    n = len(y)
    d = np.zeros_like(y)
    for i in range(n):
        q, v = y[i, :2], y[i, 2:]
        a_des = -gain * (q - goals[i]) / mass
        if deflection is not None:
            a_des = right_hand_turn(a_des, q, [y[j, :2] for j in range(n) if j != i], 2 * RADIUS, RANGE, deflection)
        normals, bounds = [], []
        friction = damping / mass
        for j in range(n):  # by increasing index, as the filter appends them
            dp, dv = q - y[j, :2], v - y[j, 2:]
            norm = np.linalg.norm(dp)
            if j == i or not norm < RANGE:
                continue
            h, b = pair_h_b(dp, dv, 2 * ALPHA, 2 * RADIUS, GAMMA)
            n_row = -dp / norm
            normals.append(n_row)
            bounds.append(0.5 * b / norm + friction * n_row @ v)  # share alpha_i / (alpha_i + alpha_j)
        if obstacle is not None:
            center, rho = obstacle
            dp = q - center
            norm = np.linalg.norm(dp)
            if norm - rho < RANGE:
                h, b = pair_h_b(dp, v, ALPHA, rho + RADIUS, GAMMA)  # alpha_j = 0: the whole margin
                n_row = -dp / norm
                normals.append(n_row)
                bounds.append(b / norm + friction * n_row @ v)
        if workspace is not None:
            center, reach = workspace[0], workspace[1] - RADIUS
            e = q - center
            rho = np.linalg.norm(e)
            u = e / rho
            gap = reach - rho
            h = math.sqrt(2 * ALPHA * gap) - e @ v / rho
            vt2 = v @ v - (u @ v) ** 2
            b = GAMMA * h ** 3 * rho - ALPHA * (e @ v) / math.sqrt(2 * ALPHA * gap) - vt2
            normals.append(u)
            bounds.append(b / rho + friction * u @ v)
        normals = np.array(normals).reshape(-1, 2)
        a = reference_qp(a_des, normals, np.array(bounds), ALPHA)
        if a is None:
            raise RuntimeError("infeasible QP in the reference loop")
        d[i, :2] = v
        d[i, 2:] = a - friction * v
    return d


def cmd_loop(mpiexec, apfsim, out, args):
    with_obstacle = "--obstacle" in args
    deflection = 1.0 if "--deadlock" in args else None
    obstacle = (np.array([0.0, 0.0]), 0.4) if with_obstacle else None
    workspace = (np.array([0.0, 0.0]), 6.0) if with_obstacle else None
    steps, t_end = 600, 3.0
    extra = FILTER + ["--set", "simulation.steps=%d" % steps, "--set", "simulation.t_end=%r" % t_end,
                      "--set", "simulation.output_every=1"]
    if deflection is not None:
        extra += ["--set", 'control.safety.deadlock="right_hand"', "--set", "control.safety.deflection=%r" % deflection]
    config = SWAP
    if with_obstacle:  # the swap's file with an obstacle at the centre and a workspace (lists: no --set)
        config = os.path.join(out, "swap_obstacle.cfg")
        text = open(SWAP).read().replace(
            'potential:  { type = "quadratic"; target = [0.0, 0.0]; };',
            'potential:  { type = "quadratic"; target = [0.0, 0.0]; obstacles = ( { center = [0.0, 0.0]; '
            'radius = 0.4; } ); workspace = { center = [0.0, 0.0]; radius = 6.0; }; };')
        check("loop: the obstacle put into the swap's file", "obstacles" in text)
        with open(config, "w") as f:
            f.write(text)
        out = os.path.join(out, "run")
    r = run(mpiexec, apfsim, 1, config, out, extra)
    check(f"loop run exits 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
    if r.returncode != 0:
        return
    _, states = trajectories(out)
    q0, goals = swap_scene()
    y = np.hstack([q0, np.zeros_like(q0)])
    h = t_end / steps
    worst = 0.0
    for step in range(steps):
        k1 = filtered_derivative(y, goals, 2.0, 2.0, 1.0, obstacle, workspace, deflection)
        k2 = filtered_derivative(y + h / 2 * k1, goals, 2.0, 2.0, 1.0, obstacle, workspace, deflection)
        k3 = filtered_derivative(y + h / 2 * k2, goals, 2.0, 2.0, 1.0, obstacle, workspace, deflection)
        k4 = filtered_derivative(y + h * k3, goals, 2.0, 2.0, 1.0, obstacle, workspace, deflection)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        worst = max(worst, float(np.max(np.abs(states[step + 1] - y))))
    moved = float(np.max(np.abs(states[-1, :, :2] - q0)))
    what = (" with an obstacle and the workspace" if with_obstacle else "") + \
        (" with the deadlock rule" if deflection is not None else "")
    check(f"loop{what}: every row within 1e-7 of "
          f"numpy's RK4 with quadprog's QP at each stage (largest difference {worst:.3g}; robots moved {moved:.3g})",
          worst <= 1e-7 and moved > 1.0)
    ledger = summary(out)["safety"]
    check(f"loop: the filter changed accelerations ({ledger['filtered_stages']} robot-stages) and none was "
          f"infeasible", ledger["filtered_stages"] > 0 and ledger["infeasible_stages"] == 0)


# ------------------------------------------------------------------------------------------
# swap, triangles, ranks, infeasible
# ------------------------------------------------------------------------------------------
def cmd_swap(mpiexec, apfsim, out, args):
    on, off = os.path.join(out, "on"), os.path.join(out, "off")
    r = run(mpiexec, apfsim, 1, SWAP, on, FILTER + ["--set", "simulation.output_every=1"])
    check(f"swap with the filter exits 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
    if r.returncode != 0:
        return
    s = summary(on)
    _, states = trajectories(on)
    distance = smallest_distance(states)
    check(f"swap: smallest centre distance over every pair and row {distance:.12g} >= D_s - 1e-9 = "
          f"{2 * RADIUS - 1e-9:.12g}", distance >= 2 * RADIUS - 1e-9)
    check(f"swap: no contact counted ({s['robot_contact']['contacts']})", s["robot_contact"]["contacts"] == 0)
    ledger = s["safety"]
    check(f"swap: no infeasible stage ({ledger['infeasible_stages']}), filtered {ledger['filtered_stages']}",
          ledger["infeasible_stages"] == 0 and ledger["filtered_stages"] > 0)
    h_rows = smallest_h(states[::10], ALPHA, 2 * RADIUS, RANGE)
    check(f"swap: summary.json's min_h {ledger['min_h']:.12g} <= numpy's smallest h at the rows {h_rows:.12g} "
          f"(+1e-9), and >= 0 (the certificate)", ledger["min_h"] <= h_rows + 1e-9 and ledger["min_h"] >= 0)
    print(f"note swap: the largest distance to a goal at the end is {s['max_goal_distance']:.4g} "
          f"(the symmetric swap deadlocks under the filter without its right-hand rule: docs/model.md)")
    r = run(mpiexec, apfsim, 1, SWAP, off, [])
    s = summary(off) if r.returncode == 0 else {}
    check("swap without the filter: contacts counted",
          r.returncode == 0 and s["robot_contact"]["contacts"] > 0 and s["safety"] is None)


def cmd_triangles(mpiexec, apfsim, out, args):
    on, off = os.path.join(out, "on"), os.path.join(out, "off")
    r = run(mpiexec, apfsim, 1, TRIANGLES, off, WITHOUT)
    s = summary(off)
    check(f"two triangles without the filter: failure robot_collision (exit {r.returncode})",
          r.returncode == 1 and s["failure"] == "robot_collision")
    r = run(mpiexec, apfsim, 1, TRIANGLES, on, ["--set", "simulation.output_every=1"])
    check(f"two triangles as shipped (the filter on) exit 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
    if r.returncode != 0:
        return
    names, states = trajectories(on)
    radii = 0.15
    distance = smallest_distance(states)
    check(f"two triangles with the filter: bodies apart at every row (smallest centre distance {distance:.6g} "
          f">= {2 * radii})", distance >= 2 * radii - 1e-9)
    speed = float(np.max(np.linalg.norm(states[-1, :, 2:], axis=1)))
    left = states[-1, :3, 0].max() < states[-1, 3:, 0].min()
    check(f"two triangles with the filter: they stop apart (largest speed at the end {speed:.3g}, L still left "
          f"of R: {left})", speed < 0.05 and left)


def cmd_ranks(mpiexec, apfsim, out, args):
    config, rest = args[0], args[1:]
    ranks = [a for a in rest if a.isdigit()]
    extra = rest[len(ranks):]
    first = None
    for n in ranks:
        d = os.path.join(out, f"np{n}")
        r = run(mpiexec, apfsim, int(n), config, d, extra)
        check(f"{n} ranks: exit 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
        if r.returncode != 0:
            continue
        files = sorted(os.path.basename(p) for p in glob.glob(os.path.join(d, "Robot*.dat")))
        ledger = summary(d)["safety"]
        if first is None:
            first = (d, files, ledger)
            check(f"{n} ranks: {len(files)} Robot files, the filter on and acting ({ledger})",
                  len(files) > 0 and ledger is not None and ledger["filtered_stages"] > 0)
            continue
        same = files == first[1] and all(filecmp.cmp(os.path.join(first[0], f), os.path.join(d, f), shallow=False)
                                         for f in files)
        check(f"{n} ranks: Robot*.dat byte-identical to {first[0]}", same)
        check(f"{n} ranks: the same safety ledger", ledger == first[2])


def cmd_restart(mpiexec, apfsim, out, args):
    config = os.path.join(ROOT, "configs/safety/antipodal_swap_filter.cfg")
    short = ["--set", "simulation.steps=300", "--set", "simulation.t_end=1.5", "--set", "simulation.output_every=1"]
    whole, part = os.path.join(out, "whole"), os.path.join(out, "restarted")
    r = run(mpiexec, apfsim, 2, config, whole, short)
    check(f"uninterrupted: exit 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
    r = run(mpiexec, apfsim, 2, config, part, short + ["--set", "simulation.checkpoint_every=140"])
    check(f"with checkpoints: exit 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
    again = subprocess.run([mpiexec, "-n", "3", apfsim, "-q", "--restart", os.path.join(part, "checkpoint.bin")],
                           capture_output=True, text=True, timeout=600)
    check(f"restart on 3 ranks: exit 0 ({again.stderr.strip()[:300]})", again.returncode == 0)
    if again.returncode != 0:
        return
    check("restart began at step 280", summary(part)["start_step"] == 280)
    files = sorted(os.path.basename(p) for p in glob.glob(os.path.join(whole, "Robot*.dat")))
    check(f"restart: {len(files)} Robot files byte-identical to the uninterrupted run's",
          len(files) == 8 and all(filecmp.cmp(os.path.join(whole, f), os.path.join(part, f), shallow=False)
                                  for f in files))
    t = np.loadtxt(os.path.join(part, "safety.dat"), comments="#", ndmin=2)[:, 0]
    check(f"safety.dat continued to t_end ({t[-1]:g}) with rows from the restart on", t[-1] == 1.5 and len(t) > 281)
    # the ledger is a checkpoint section: the file and the summary's figures are the whole run's
    check("restart: safety.dat byte-identical to the uninterrupted run's",
          filecmp.cmp(os.path.join(whole, "safety.dat"), os.path.join(part, "safety.dat"), shallow=False))
    a, b = summary(whole), summary(part)
    check(f"restart: summary.json's safety ledger the whole run's ({b['safety']} vs {a['safety']})",
          a["safety"] == b["safety"] and a["safety"]["filtered_stages"] > 0)
    check(f"restart: saturated_stages the whole run's ({b['saturated_stages']} vs {a['saturated_stages']})",
          a["saturated_stages"] == b["saturated_stages"] and a["saturated_stages"] > 0)


def cmd_sweep(mpiexec, apfsim, out, args):
    import csv
    command = [mpiexec, "-n", "2", apfsim, "-q", "--overwrite", "--sweep",
               os.path.join(ROOT, "configs/safety/sweep_gamma_alpha.sweep"), "-o", out,
               os.path.join(ROOT, "configs/safety/antipodal_swap_filter.cfg")]
    r = subprocess.run(command, capture_output=True, text=True, timeout=600)
    check(f"sweep: exit 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
    if r.returncode != 0:
        return
    with open(os.path.join(out, "sweep.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    check(f"sweep: 25 members, all completed ({len(rows)})", len(rows) == 25 and all(x["status"] == "completed"
                                                                                     for x in rows))
    feasible = [x for x in rows if int(x["safety_infeasible_stages"]) == 0]
    bad = [x["member"] for x in feasible if not float(x["min_robot_separation"]) >= 0]
    check(f"sweep: the {len(feasible)} members without an infeasible stage have min_robot_separation >= 0 "
          f"(not: {bad})", len(feasible) > 0 and not bad)
    check(f"sweep: {25 - len(feasible)} members with infeasible stages", len(feasible) < 25)


def swap_config(path, n, radius_circle, body, alpha, t_end, gamma=1.0, rng=2.0, rows=None):
    """A swap file: n robots on a circle to the antipodal points, or (rows = spacing) two
    rows of n / 2 head-on at x = -+radius_circle, each to the other side; the rule on."""
    robots, goals = [], []
    for i in range(n):
        if rows is None:
            angle = 2 * math.pi * i / n
            p = np.array([radius_circle * math.cos(angle), radius_circle * math.sin(angle)])
            g = -p
        else:
            y = (i // 2 - (n // 2 - 1) / 2) * rows
            p = np.array([radius_circle if i % 2 else -radius_circle, y])
            g = np.array([-p[0], y])
        robots.append('{ name = "R%d"; position = [%r, %r]; body_radius = %r; target = [%r, %r]; }'
                      % (i, float(p[0]), float(p[1]), body, float(g[0]), float(g[1])))
        goals.append(g)
    text = f"""simulation: {{ t_end = {float(t_end)!r}; dt = 0.005; output_every = 1; contact = "count"; }};
potential:  {{ type = "quadratic"; target = [0.0, 0.0]; }};
control:    {{ law = "gradient"; gain = 2.0; damping = 2.0; max_acceleration = {alpha!r};
              safety = {{ type = "barrier"; gamma = {gamma!r}; range = {rng!r}; deadlock = "right_hand"; }}; }};
formation:  {{ edges = (); }};
robots = ( {(", " + chr(10) + "           ").join(robots)} );
"""
    with open(path, "w") as f:
        f.write(text)
    return np.array(goals), 2 * body


def cmd_deadlock(mpiexec, apfsim, out, args):
    shipped = os.path.join(ROOT, "configs/safety/antipodal_swap_filter.cfg")
    # name: (robots, circle radius, body radius, alpha, t_end, gamma, range, rows)
    cases = {"circle4_r045_alpha8": (4, 4.0, 0.45, 8.0, 15, 1.0, 2.0, None),
             "circle6_alpha8": (6, 4.0, 0.3, 8.0, 15, 1.0, 2.0, None),
             "circle12_r02_alpha2": (12, 4.0, 0.2, 2.0, 20, 1.0, 2.0, None),
             "circle16_gamma3_range3": (16, 5.0, 0.3, 4.0, 30, 3.0, 3.0, None),
             "rows8": (8, 3.0, 0.3, 4.0, 20, 1.0, 2.0, 0.8),
             "shipped8": None}
    for name, case in cases.items():
        d = os.path.join(out, name)
        os.makedirs(d, exist_ok=True)
        if case is None:
            config = shipped
            q0, goals = swap_scene()
            distance = 2 * RADIUS
            extra = ["--set", "simulation.output_every=1"]
        else:
            config = os.path.join(d, "swap.cfg")
            goals, distance = swap_config(config, *case)
            extra = []
        r = run(mpiexec, apfsim, 2, config, os.path.join(d, "run"), extra)
        check(f"{name}: exit 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
        if r.returncode != 0:
            continue
        s = summary(os.path.join(d, "run"))
        _, states = trajectories(os.path.join(d, "run"))
        smallest = smallest_distance(states)
        far = float(np.max(np.linalg.norm(states[-1, :, :2] - goals, axis=1)))
        ledger = s["safety"]
        check(f"{name}: {states.shape[1]} robots, {len(states)} rows: smallest centre distance {smallest:.9g} >= "
              f"D_s - 1e-9 = {distance - 1e-9:.9g}, no contact ({s['robot_contact']['contacts']}), no infeasible "
              f"stage ({ledger['infeasible_stages']})",
              smallest >= distance - 1e-9 and s["robot_contact"]["contacts"] == 0 and ledger["infeasible_stages"] == 0)
        check(f"{name}: every robot within 0.05 of its goal at t = {s['t_reached']:g} "
              f"(largest {far:.3g}; summary {s['max_goal_distance']:.3g})", far <= 0.05)
    d = os.path.join(out, "shipped8_none")
    r = run(mpiexec, apfsim, 1, shipped, d, ["--set", 'control.safety.deadlock="none"'])
    far = summary(d)["max_goal_distance"] if r.returncode == 0 else 0.0
    check(f"shipped file with deadlock = \"none\": exit 0, the ring deadlock (largest goal distance {far:.3g} > 1)",
          r.returncode == 0 and far > 1.0)


def cmd_infeasible(mpiexec, apfsim, out, args):
    config = os.path.join(os.path.dirname(os.path.abspath(__file__)), "headon.cfg")
    r = run(mpiexec, apfsim, 2, config, out, [])
    check(f"head-on: exit 0 ({r.stderr.strip()[:300]})", r.returncode == 0)
    if r.returncode != 0:
        return
    ledger = summary(out)["safety"]
    check(f"head-on: infeasible stages counted ({ledger['infeasible_stages']}) and the smallest h negative "
          f"({ledger['min_h']:.4g})", ledger["infeasible_stages"] > 0 and ledger["min_h"] < 0)


def main():
    mpiexec, apfsim, out, mode = sys.argv[1:5]
    os.makedirs(out, exist_ok=True)
    {"loop": cmd_loop, "swap": cmd_swap, "triangles": cmd_triangles, "ranks": cmd_ranks,
     "restart": cmd_restart, "sweep": cmd_sweep, "infeasible": cmd_infeasible,
     "deadlock": cmd_deadlock}[mode](mpiexec, apfsim, out, sys.argv[5:])
    print(f"check_filter {mode}: {passed} passed, {failures} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
