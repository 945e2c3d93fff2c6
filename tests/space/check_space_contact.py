#!/usr/bin/env python3
"""Bodies and robot-robot contact in 3-D (issue 24 with issue 23's bodies; docs/model.md,
"3-D"), checked against scipy's cKDTree and closed forms written in this file, never
against apfsim's output alone. Positions are the Robot*.dat columns x, y, z (t x vx y vy z vz).

    check_space_contact.py whole --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        six robots (bodies 0.25 and 0.3) crossing in R^3, no formation, contact "count", on
        1 to 4 ranks with the allgather and the neighbor exchange (no edges: only the
        contact ghosts see the other ranks' robots): cKDTree.query_pairs(r = 2 r_max) on
        every written step, kept where |q_a - q_b| < r_a + r_b, gives the entries into
        contact (a pair again only after it separated) and the smallest separation with
        its step and pair, which summary.json's robot_contact must match; the data files
        and robot_contact identical on every rank count. With contact "stop": exit 1,
        failure robot_collision, the reason names the first pair cKDTree finds at the first
        step with one, that step and both centres in R^3 (x, y, z); the rows end the step
        before.
    check_space_contact.py headon ...
        two robots in free flight (gain 0, c 0) along a diagonal of R^3, a skin of 1.5
        (rare builds of the candidate list: the contact comes between two): the first step
        in contact is the closed form's, t* = 1 - (r_a + r_b) / |q_a(0) - q_b(0)|, one entry,
        the smallest separation -(r_a + r_b) at t = 1; "stop" stops there with the closed
        form's centres (x, y, z) in its message, on 1 and 2 ranks.
    check_space_contact.py bodies ...
        a body in free flight past an obstacle ball whose centre is off its line only in z:
        the point would pass, the body (radius 0.5) hits at the closed form's step and the
        message names the body, the ball and the position (x, y, z); lifted 0.05 higher it
        passes, and summary.json's and diagnostics.dat's obstacle clearance are the body's
        (numpy: |q - c| - rho - r over the rows); a body leaving the workspace ball in z at the closed form's step.
    check_space_contact.py spread ...
        a 5 x 5 x 3 grid (75 robots: spread) of bodies 0.3 with radius edges whose rest
        lengths 0.45 pull them together: the files identical on 1 to 4 ranks (the halo's
        ghosts carry the contacts between ranks), robot_contact equal to cKDTree's on
        every rank count, and "stop" with the first pair.
    check_space_contact.py restart ...
        the crossing (contact "count") with checkpoints every 140 steps on 2 ranks, restarted
        from step 280 on 3: exit 0, Robot*.dat the uninterrupted run's byte for byte and the
        same robot_contact (the checkpoint's section "contact"; cKDTree finds pairs in contact
        at step 280, which are not counted twice).
    check_space_contact.py refusals ...
        bad input before any step, exit 1, with file, line and key: two listed bodies that
        overlap in R^3 (their x, y equal: a pair farther apart in z is accepted, so the
        distance has its z); a spread grid and a spread column (its layers in z) whose
        spacing is below 2 body_radius (both centres in R^3); a body that starts inside an obstacle ball; body_radius and
        simulation.contact are no longer refused as not yet 3-D.
Prints one line per check and "check_space_contact MODE: P passed, F failed"; exit 1 on a
failure.
"""
import argparse
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from check_harness import ROOT, check, run, same_files, summary_line  # noqa: E402

CROSSING = """simulation = { dimension = 3; t_end = 3.0; steps = 300; output_every = 1; contact = "count"; };
potential = { type = "quadratic"; target = [0.0, 0.0, 0.0]; };
control = { law = "gradient"; gain = 1.0; damping = 1.0; };
formation = { stiffness = 0.0; damping = 0.0; edges = (); rest_length = 1.0; };
robots = ( { name = "a0"; position = [-4.0, -1.0, 0.3]; body_radius = 0.25; },
           { name = "a1"; position = [-4.0, 0.1, -0.2]; body_radius = 0.25; },
           { name = "a2"; position = [-4.0, 1.2, 0.5]; body_radius = 0.25; },
           { name = "b0"; position = [4.0, -1.1, -0.4]; body_radius = 0.3; },
           { name = "b1"; position = [4.0, 0.0, 0.2]; body_radius = 0.3; },
           { name = "b2"; position = [1.05, 4.0, 0.1]; body_radius = 0.3; } );
"""
CROSSING_RADII = {"a0": 0.25, "a1": 0.25, "a2": 0.25, "b0": 0.3, "b1": 0.3, "b2": 0.3}

# a and b meet at the origin at t = 1 (velocities +-(2, 1, 1.5)): |q_a - q_b| = |d0| (1 - t)
HEADON_A, HEADON_V, HEADON_R = np.array([-2.0, -1.0, -1.5]), np.array([2.0, 1.0, 1.5]), (0.25, 0.35)
HEADON_STEPS, HEADON_T = 400, 2.0
HEADON = f"""simulation = {{ dimension = 3; t_end = {HEADON_T}; steps = {HEADON_STEPS}; output_every = 1; contact = "count";
               contact_skin = 1.5; }};
potential = {{ type = "quadratic"; target = [0.0, 0.0, 0.0]; }};
control = {{ law = "gradient"; gain = 0.0; damping = 0.0; }};
formation = {{ edges = (); }};
robots = ( {{ name = "a"; position = [-2.0, -1.0, -1.5]; velocity = [2.0, 1.0, 1.5]; body_radius = 0.25; }},
           {{ name = "b"; position = [2.0, 1.0, 1.5]; velocity = [-2.0, -1.0, -1.5]; body_radius = 0.35; }} );
"""

# free flight along x at y = 0, z = 0; the ball's centre 0.65 above the line
BODY_STEPS, BODY_H = 400, 0.01
BODY = f"""simulation = {{ dimension = 3; t_end = 4.0; steps = {BODY_STEPS}; }};
potential = {{ type = "quadratic"; target = [0.0, 0.0, 0.0];
               workspace = {{ center = [0.0, 0.0, 0.0]; radius = 3.0; }};
               obstacles = ( {{ center = [0.0, 0.0, 0.65]; radius = 0.2; }} ); }};
control = {{ law = "gradient"; gain = 0.0; damping = 0.0; }};
formation = {{ edges = (); }};
robots = ( {{ name = "a"; position = [-2.0, 0.0, 0.0]; velocity = [1.0, 0.0, 0.0]; body_radius = 0.5; }} );
"""

GRID = """simulation = { dimension = 3; t_end = 2.0; steps = 200; output_every = 1; exchange = "neighbor"; contact = "count"; };
potential = { type = "quadratic"; target = [0.0, 0.0, 0.0]; };
control = { law = "gradient"; gain = 0.2; damping = 2.0; };
formation = { stiffness = 4.0; damping = 0.0; edges = { type = "radius"; radius = 1.5; }; rest_length = 0.45; };
robots = { layout = "grid"; rows = 5; cols = 5; layers = 3; spacing = 1.0; origin = [-2.0, -2.0, -1.0];
           body_radius = 0.3; };
"""


def write(out, name, text):
    cfg = Path(out) / name
    cfg.parent.mkdir(parents=True, exist_ok=True)
    cfg.write_text(text)
    return cfg


def trajectories(out):
    """names (index order) and positions [steps, robots, 3] of the Robot*.dat files."""
    robots = []
    for path in Path(out).glob("Robot*.dat"):
        head = path.read_text().splitlines()[:3]
        m = re.match(r"# robot: (\S+) \(index (\d+) of", head[2])
        data = np.loadtxt(path, comments="#", ndmin=2)
        robots.append((int(m.group(2)), m.group(1), data[:, [1, 3, 5]]))
    robots.sort()
    return [r[1] for r in robots], np.stack([r[2] for r in robots], axis=1)


def contacts_by_tree(q, r):
    """per step, {(a, b): separation} of the pairs a < b closer than r_a + r_b + slack,
    found by cKDTree.query_pairs(2 r_max + slack) (the separation with a's operands first)."""
    reach = 2 * r.max() + 0.5
    steps = []
    for x in q:
        found = {}
        for a, b in cKDTree(x).query_pairs(reach):
            a, b = min(a, b), max(a, b)
            d = x[a] - x[b]
            found[(a, b)] = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - (r[a] + r[b])
        steps.append(found)
    return steps


def reference(steps):
    """entries into contact, the smallest separation (step, pair), the first contact (step, pair)"""
    entries, before, smallest, first = 0, set(), (math.inf, -1, None), None
    for step, found in enumerate(steps):
        now = {p for p, s in found.items() if s < 0}
        entries += len(now - before)
        before = now
        for p, s in sorted(found.items()):
            if s < smallest[0]:
                smallest = (s, step, p)
        if now and first is None:
            first = (step, min(now))
    return entries, smallest, first


def data_files(out):
    return sorted(p.name for p in Path(out).glob("*.dat") if p.name != "diagnostics.dat")


def same_data(a, b):
    names = data_files(a)
    return len(names) > 0 and names == data_files(b) and all((Path(a) / n).read_bytes() == (Path(b) / n).read_bytes()
                                                              for n in names)


def centre_pattern(q):
    return r"\(" + r", ".join(f"{x:.10g}" for x in q).replace(".", r"\.").replace("(", r"\(") + r"\)"


def check_counts(label, out, radius_of):
    summary = json.loads((Path(out) / "summary.json").read_text())
    names, q = trajectories(out)
    r = np.array([radius_of(n) for n in names])
    entries, smallest, first = reference(contacts_by_tree(q, r))
    contact = summary["robot_contact"]
    check(f"{label}: cKDTree finds contacts (the case tests something): {entries} entries", entries > 0)
    check(f"{label}: contacts {contact['contacts']} == cKDTree's {entries}", contact["contacts"] == entries)
    low = contact["min_separation"]
    check(f"{label}: smallest separation {low['min']!r} == cKDTree's {smallest[0]!r}",
          abs(low["min"] - smallest[0]) <= 1e-12, json.dumps(low))
    check(f"{label}: at step {low['step']} pair {low['robot_indices']} (cKDTree: {smallest[1]}, {list(smallest[2])})",
          low["step"] == smallest[1] and low["robot_indices"] == list(smallest[2]), json.dumps(low))
    return names, q, r, first, summary


def check_stop(label, out, names, first, r):
    summary = json.loads((Path(out) / "summary.json").read_text())
    step, (a, b) = first
    check(f"{label}: failure robot_collision", summary["failure"] == "robot_collision", summary["failure"])
    _, q = trajectories(out)
    check(f"{label}: rows 0 .. {step - 1} kept (first contact at step {step})", q.shape[0] == step, str(q.shape))
    reason = summary["reason"] or ""
    check(f"{label}: the reason names {names[a]} and {names[b]}, step {step}, centres in R^3: {reason}",
          f"robots {names[a]} and {names[b]} collided" in reason and f"(step {step} of" in reason and
          re.search(r"positions \([-0-9.e+]+, [-0-9.e+]+, [-0-9.e+]+\) and \([-0-9.e+]+, [-0-9.e+]+, [-0-9.e+]+\)$",
                    reason) is not None, reason)
    return summary


def mode_whole(args):
    out = Path(args.out)
    cfg = write(out, "crossing.cfg", CROSSING)
    for exchange in ("allgather", "neighbor"):
        first_out, first = None, None
        for ranks in (1, 2, 3, 4):
            o = out / f"{exchange}_np{ranks}"
            run(args, ranks, cfg, o, f'simulation.exchange="{exchange}"')
            names, q, r, first, summary = check_counts(f"{exchange} np{ranks}", o, CROSSING_RADII.get)
            if first_out is None:
                first_out, first_summary = o, summary
            else:
                check(f"{exchange} np{ranks}: data files identical to np1's", same_data(first_out, o))
                check(f"{exchange} np{ranks}: robot_contact identical to np1's",
                      summary["robot_contact"] == first_summary["robot_contact"])
        stop_reason = None
        for ranks in (1, 3, 4):
            o = out / f"{exchange}_stop_np{ranks}"
            run(args, ranks, cfg, o, f'simulation.exchange="{exchange}"', 'simulation.contact="stop"', expect=1)
            summary = check_stop(f"{exchange} stop np{ranks}", o, names, first, r)
            if stop_reason is None:
                stop_reason = summary["reason"]
            check(f"{exchange} stop np{ranks}: the reason is np1's", summary["reason"] == stop_reason)


def mode_headon(args):
    out = Path(args.out)
    cfg = write(out, "headon.cfg", HEADON)
    h = HEADON_T / HEADON_STEPS
    gap0 = np.linalg.norm(2 * HEADON_A)
    t_star = 1 - sum(HEADON_R) / gap0  # |q_a - q_b| = gap0 (1 - t)
    step = math.floor(t_star / h) + 1  # the first step with a separation below 0
    check(f"closed form: contact at t* = {t_star:.6f}, step {step} (not on a step)", abs(t_star / h - round(t_star / h)) > 1e-3)
    radius = {"a": HEADON_R[0], "b": HEADON_R[1]}.get
    for ranks in (1, 2):
        o = out / f"np{ranks}"
        run(args, ranks, cfg, o)
        names, q, r, first, summary = check_counts(f"head-on np{ranks}", o, radius)
        contact = summary["robot_contact"]
        check(f"head-on np{ranks}: first contact at the closed form's step {step} (cKDTree: {first})",
              first is not None and first[0] == step)
        check(f"head-on np{ranks}: one entry", contact["contacts"] == 1, json.dumps(contact))
        low = contact["min_separation"]
        check(f"head-on np{ranks}: smallest separation -(r_a + r_b) at t = 1: {low['min']!r} at {low['t']}",
              abs(low["min"] + sum(HEADON_R)) < 1e-12 and low["step"] == round(1 / h), json.dumps(low))
        o = out / f"stop_np{ranks}"
        run(args, ranks, cfg, o, 'simulation.contact="stop"', expect=1)
        summary = check_stop(f"head-on stop np{ranks}", o, names, (step, (0, 1)), r)
        t = step * h
        qa, qb = HEADON_A + HEADON_V * t, -HEADON_A - HEADON_V * t
        reason = summary["reason"] or ""
        shown = re.search(r"positions \(([^)]*)\) and \(([^)]*)\)", reason)
        got = [np.array([float(x) for x in shown.group(k).split(",")]) for k in (1, 2)] if shown else None
        check(f"head-on stop np{ranks}: the message's centres are the closed form's at step {step}: {qa}, {qb}",
              got is not None and np.allclose(got[0], qa, atol=1e-9) and np.allclose(got[1], qb, atol=1e-9), reason)


def mode_bodies(args):
    out = Path(args.out)
    cfg = write(out, "body.cfg", BODY)
    centre, rho, body = np.array([0.0, 0.0, 0.65]), 0.2, 0.5
    # |(x, 0, 0) - c| <= rho + body from x = -sqrt((rho + body)^2 - 0.65^2), x = -2 + t
    x_hit = -math.sqrt((rho + body) ** 2 - centre[2] ** 2)
    step = math.ceil((x_hit + 2.0) / BODY_H)
    done = run(args, 1, cfg, out / "hit", expect=1)
    summary = json.loads((out / "hit" / "summary.json").read_text())
    check("the body hits the ball: failure collision", summary["failure"] == "collision", summary["failure"])
    x = -2.0 + step * BODY_H
    check(f"the body hits at the closed form's step {step} (x = {x:.4f}; in the plane, without z, x = -0.7)",
          f"robot a's body hit obstacle 1 (center (0, 0, 0.65), radius 0.2) at t = {step * BODY_H:.10g} "
          f"(step {step} of {BODY_STEPS}), position ({x:.10g}, 0, 0)" in summary["reason"], summary["reason"])
    check("the message on stderr", "robot a's body hit obstacle 1" in done.stderr, done.stderr[-500:])
    run(args, 1, cfg, out / "point", "robots[0].body_radius=0.0")
    # lifted: its centre 0.75 - 0.65 ... the line at z = -0.1 passes 0.75 from the centre
    run(args, 1, cfg, out / "passes", "robots[0].position=[-2.0, 0.0, -0.1]", "simulation.diagnostics=true")
    summary = json.loads((out / "passes" / "summary.json").read_text())
    _, q = trajectories(out / "passes")
    numpy_clear = (np.linalg.norm(q[:, 0, :] - centre, axis=1) - rho - body).min()
    got = summary["obstacle_clearance"]
    check(f"the body passes 0.75 from the centre: exit 0 and its clearance {got} == numpy's {numpy_clear!r}",
          summary["failure"] == "completed" and abs(got["min"] - numpy_clear) < 1e-12 and 0 < numpy_clear < 0.06,
          json.dumps(got))
    budget = np.loadtxt(out / "passes" / "diagnostics.dat", comments="#", ndmin=2)
    check(f"diagnostics.dat's min_obstacle_clearance is the body's: {budget[:, 5].min()!r}",
          abs(budget[:, 5].min() - numpy_clear) < 1e-12)
    # out of the workspace ball (radius 3) in z: |(1.5, 0, z)| >= 3 - 0.4 from z = sqrt(2.6^2 - 1.5^2)
    z_out = math.sqrt((3.0 - 0.4) ** 2 - 1.5 ** 2)
    step = math.ceil(z_out / BODY_H)
    run(args, 1, cfg, out / "leaves", "robots[0].position=[1.5, 0.0, 0.0]", "robots[0].velocity=[0.0, 0.0, 1.0]",
        "robots[0].body_radius=0.4", expect=1)
    summary = json.loads((out / "leaves" / "summary.json").read_text())
    check(f"the body leaves the workspace ball at the closed form's step {step}: {summary['reason']}",
          summary["failure"] == "left_workspace" and
          f"robot a's body left the workspace (center (0, 0, 0), radius 3) at t = {step * BODY_H:.10g} (step {step} of"
          in summary["reason"] and f"position (1.5, 0, {step * BODY_H:.10g})" in summary["reason"], summary["reason"])


def mode_spread(args):
    out = Path(args.out)
    cfg = write(out, "grid.cfg", GRID)
    first_out = None
    for ranks in (1, 2, 3, 4):
        o = out / f"np{ranks}"
        run(args, ranks, cfg, o)
        names, q, r, first, summary = check_counts(f"spread grid np{ranks}", o, lambda n: 0.3)
        check(f"spread grid np{ranks}: spread", summary["setup"]["swarm"] == "spread", summary["setup"]["swarm"])
        if first_out is None:
            first_out, first_summary = o, summary
        else:
            check(f"spread grid np{ranks}: data files identical to np1's ({len(data_files(o))})", same_data(first_out, o))
            check(f"spread grid np{ranks}: robot_contact identical to np1's",
                  summary["robot_contact"] == first_summary["robot_contact"])
    reason = None
    for ranks in (1, 3, 4):
        o = out / f"stop_np{ranks}"
        run(args, ranks, cfg, o, 'simulation.contact="stop"', expect=1)
        summary = check_stop(f"spread grid stop np{ranks}", o, names, first, r)
        reason = reason or summary["reason"]
        check(f"spread grid stop np{ranks}: the reason is np1's", summary["reason"] == reason)


def mode_restart(args):
    out = Path(args.out)
    cfg = write(out, "crossing.cfg", CROSSING)
    run(args, 2, cfg, out / "whole")
    run(args, 2, cfg, out / "part", "simulation.checkpoint_every=140")
    command = [args.mpiexec, args.np_flag, "3", args.apfsim, "-q", "--restart", str(out / "part" / "checkpoint.bin")]
    again = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    check("restart on 3 ranks: exit 0", again.returncode == 0, again.stderr[-800:])
    a = json.loads((out / "whole" / "summary.json").read_text())
    b = json.loads((out / "part" / "summary.json").read_text())
    check(f"the restart began at step 280 (start_step {b['start_step']})", b["start_step"] == 280)
    check(f"robot_contact the uninterrupted run's: {b['robot_contact']}", a["robot_contact"] == b["robot_contact"],
          json.dumps(a["robot_contact"]))
    check("Robot*.dat the uninterrupted run's byte for byte", same_files(out / "whole", out / "part"))
    names, q = trajectories(out / "whole")
    r = np.array([CROSSING_RADII[n] for n in names])
    at = contacts_by_tree(q[280:281], r)[0]
    check(f"cKDTree: {sum(s < 0 for s in at.values())} pairs in contact at step 280 (the repeat is tested)",
          any(s < 0 for s in at.values()))


def mode_refusals(args):
    out = Path(args.out)
    # two bodies at the same x, y: 0.4 apart in z overlap (0.25 + 0.25), 0.6 apart do not
    text = HEADON.replace('position = [2.0, 1.0, 1.5]; velocity = [-2.0, -1.0, -1.5]; body_radius = 0.35;',
                          'position = [-2.0, -1.0, -1.1]; body_radius = 0.25;')
    cfg = write(out, "overlap.cfg", text)
    line = next(k + 1 for k, l in enumerate(text.splitlines()) if 'name = "b"' in l)
    done = run(args, 2, cfg, out / "overlap", expect=1)
    check("bodies overlapping in R^3 at the start refused with file, line, key and both centres",
          re.search(rf"overlap\.cfg:{line}: robots\[1\]\.position: robots a and b overlap at the start: positions "
                    r"\(-2, -1, -1\.5\) and \(-2, -1, -1\.1\), distance 0\.4 < body radii 0\.25 \+ 0\.25", done.stderr)
          is not None, done.stderr[-1500:])
    check("no step ran (no Robot file)", not any((out / "overlap").glob("Robot*.dat")))
    run(args, 1, cfg, out / "apart", "robots[1].position=[-2.0, -1.0, -0.9]", "simulation.steps=4",
        "simulation.t_end=0.02")
    # a spread grid packed tighter than its bodies
    text = GRID.replace("spacing = 1.0;", "spacing = 0.5;")
    cfg = write(out, "grid.cfg", text)
    line = next(k + 1 for k, l in enumerate(text.splitlines()) if "spacing = 0.5" in l)
    done = run(args, 3, cfg, out / "grid_overlap", expect=1)
    check("a spread 3-D grid with spacing < 2 body_radius refused with file, line, key and the centres in R^3",
          re.search(rf"grid\.cfg:{line}: robots\.spacing: robots r0 and r1 overlap at the start: positions "
                    r"\(-2, -2, -1\) and \(-1\.5, -2, -1\)", done.stderr) is not None, done.stderr[-1500:])
    check("the spread grid: no step ran", "collided" not in done.stderr and
          not any((out / "grid_overlap").glob("Robot*.dat")), done.stderr[-800:])
    # a spread column (1 x 1 x 70): r0 and r1 are a layer apart, in z only
    text = GRID.replace("spacing = 1.0;", "spacing = 0.5;").replace("rows = 5; cols = 5; layers = 3;",
                                                                    "rows = 1; cols = 1; layers = 70;")
    cfg = write(out, "column.cfg", text)
    done = run(args, 2, cfg, out / "column_overlap", expect=1)
    check("a spread 3-D column with spacing < 2 body_radius refused with file, line, key (r1 above r0 in z)",
          re.search(rf"column\.cfg:{line}: robots\.spacing: robots r0 and r1 overlap at the start: positions "
                    r"\(-2, -2, -1\) and \(-2, -2, -0\.5\)", done.stderr) is not None, done.stderr[-1500:])
    # a body inside an obstacle ball at the start (its centre outside)
    text = BODY.replace("position = [-2.0, 0.0, 0.0]", "position = [0.0, 0.0, 0.1]")
    cfg = write(out, "body.cfg", text)
    line = next(k + 1 for k, l in enumerate(text.splitlines()) if 'name = "a"' in l)
    done = run(args, 2, cfg, out / "inside", expect=1)
    check("a body starting inside an obstacle ball refused with file, line, key",
          re.search(rf"body\.cfg:{line}: robots\[0\]\.position: robot \"a\" \(body_radius 0\.5\) starts at \(0, 0, 0\.1\), "
                    r"its body inside obstacle 1", done.stderr) is not None, done.stderr[-1500:])
    done = run(args, 1, cfg, out / "clear", "robots[0].position=[0.0, 0.0, -0.1]", "simulation.steps=4",
               "simulation.t_end=0.04")
    check("body_radius and simulation.contact no longer refused as not yet 3-D",
          "not yet available in 3-D" not in done.stderr, done.stderr[-800:])


def main():
    parser = argparse.ArgumentParser()
    modes = {"whole": mode_whole, "headon": mode_headon, "bodies": mode_bodies, "spread": mode_spread,
             "restart": mode_restart, "refusals": mode_refusals}
    parser.add_argument("mode", choices=list(modes))
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", required=True)
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    modes[args.mode](args)
    return summary_line("check_space_contact", args.mode)


if __name__ == "__main__":
    sys.exit(main())
