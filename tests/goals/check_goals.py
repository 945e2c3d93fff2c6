#!/usr/bin/env python3
"""Per-robot goals and actuator limits (issue 23 items 2 and 4; docs/model.md, "Per-robot
goals" and "Actuator limits"), checked against independent computations.

    check_goals.py limit --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        tests/goals/limit_single.cfg (one robot, quadratic well, heavy gain, alpha = 1.5):
        RobotA.dat against scipy's solve_ivp (DOP853, rtol 1e-12) of the saturated ODE
            m dv/dt = m sat_alpha(-k_f (q - q_T) / m) - c v,
            sat_alpha(a) = a min(1, alpha / |a|)   (the Euclidean norm, not a box),
        for RK4 and ARKode's fixed RK4, to 2e-5 (RK4's error at h = 2e-3 with a derivative
        that is only continuous where the limit starts to let go); saturated_stages > 0 and
        below the stages of the run, the same in the text summary; the energy budget's
        residual (the limit's work counted as input) at rounding level.
        tests/configs/five_robots.cfg with a limit on 1, 2 and 3 ranks (allgather and
        neighbor): Robot*.dat byte-identical, saturated_stages equal and > 0, and the
        limited run differs from the unlimited one; a limit that never binds (1e9) gives
        Robot*.dat and diagnostics.dat byte-identical to no limit and saturated_stages 0.
        A sweep over alpha (1.5, 3, 1e9) on 2 ranks: sweep.csv's saturated_stages column
        equals each member's run alone.
    check_goals.py goals --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        configs/safety/antipodal_swap.cfg (8 robots, robots[i].target = -position, no edges,
        quadratic well): every Robot file against solve_ivp of the robot's own decoupled ODE
        m dv/dt = -k_f (q - q_T,i) - c v (to 1e-7, RK4 at h = 5e-3), on 1 and 3 ranks
        (byte-identical); summary.json: per_robot_goals, goal_centroid (the goals' mean),
        centroid_distance to it, max_goal_distance = max_i |q_i - q_T,i| from the files'
        last rows; diagnostics.dat's E(t_start) = k_f sum |q_i - q_T,i|^2 / 2 (phi of each
        robot's own goal: 512, not the 128 of one target) and a closed budget; a checkpoint
        at step 1300 restarted on 2 ranks gives the same Robot files byte for byte.
        The navigation function with a goal of a robot's own: two robots without edges, B
        with robots[1].target, each byte-identical to a run of that robot alone with
        potential.target its goal (gamma_i = |q - q_T,i|^2 in both potentials).
        tests/goals/polygon_goals.cfg (80 robots, a spread polygon, robots.target_offset,
        start.offset): the goals (10, -3) + 5 (cos, sin)(2 pi k / 80) from the robots' files
        against solve_ivp, on 1, 2 and 3 ranks byte-identical; a checkpoint of 3 ranks at step
        700 restarted on 2 ranks gives the same Robot files.
        Without per-robot goals, summary.json's per_robot_goals is false and goal_centroid
        is potential.target.
    check_goals.py bad --apfsim EXE --out DIR
        a limit of 0, of -1, of a word, with coupling = "step", with ARKode IMEX: each
        refused before any step with exit status 1 and "FILE:LINE: control.max_acceleration"
        (or the key read) and what was expected; robots.target_offset with start.rotation,
        a robot's goal outside the workspace, target_offset in a file layout: refused.
Prints one line per check and "check_goals MODE: P passed, F failed"; exit status 1 on a
failure.
"""
import argparse
import filecmp
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[2]
LIMIT_CFG = "tests/goals/limit_single.cfg"
FIVE_CFG = "tests/configs/five_robots.cfg"
passed = failed = 0


def check(what, ok, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print(f"ok    {what}")
    else:
        failed += 1
        print(f"FAIL  {what}{': ' + detail if detail else ''}")
    return ok


def run(args, ranks, cfg, out, *sets, expect=0):
    command = []
    if ranks:
        command = [args.mpiexec, args.np_flag, str(ranks)]
    command += [args.apfsim, "--overwrite", "-o", str(out)]
    for s in sets:
        command += ["--set", s]
    command.append(cfg)
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=240)
    check(f"{' '.join(command[-2 * len(sets) - 1:])} on {ranks or 1} rank(s): exit {expect}",
          done.returncode == expect, f"exit {done.returncode}\n{done.stdout}\n{done.stderr}")
    return done


def robot_rows(path):
    return np.loadtxt(path, comments="#", ndmin=2)


def summary(out):
    return json.loads((Path(out) / "summary.json").read_text())


def saturated_reference(t_eval, q0, v0, target, gain, mass, damping, alpha):
    def rhs(_t, y):
        q, v = y[:2], y[2:]
        a = -gain * (q - target) / mass
        norm = math.hypot(a[0], a[1])
        if norm > alpha:
            a = a * (alpha / norm)
        return np.concatenate([v, a - damping * v / mass])

    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), np.concatenate([q0, v0]), method="DOP853",
                    t_eval=t_eval, rtol=1e-12, atol=1e-12, max_step=0.01)
    return sol.y.T


def data_files(directory):
    return sorted(p.name for p in Path(directory).glob("Robot*.dat"))


def same_files(a, b, names):
    return all(filecmp.cmp(Path(a) / n, Path(b) / n, shallow=False) for n in names)


def rows_of(path):
    return [ln for ln in Path(path).read_text().splitlines() if not ln.startswith("#")]


def cmd_limit(args):
    out = Path(args.out)
    # the single robot against scipy, both integrators
    for integrator in ("rk4", "arkode"):
        d = out / f"single_{integrator}"
        done = run(args, 0, LIMIT_CFG, d, f'simulation.integrator="{integrator}"')
        rows = robot_rows(d / "RobotA.dat")
        ref = saturated_reference(rows[:, 0], np.array([-9.0, 4.0]), np.array([0.0, 1.0]),
                                  np.array([1.0, -2.0]), 40.0, 2.0, 3.0, 1.5)
        got = rows[:, [1, 3, 2, 4]]  # t x vx y vy -> x y vx vy
        error = float(np.max(np.abs(got - ref)))
        check(f"{integrator}: RobotA.dat against solve_ivp of the saturated ODE (max error {error:.2e} <= 2e-5)",
              error <= 2e-5)
        # the limit binds: the unlimited ODE is far away
        free = saturated_reference(rows[:, 0], np.array([-9.0, 4.0]), np.array([0.0, 1.0]),
                                   np.array([1.0, -2.0]), 40.0, 2.0, 3.0, math.inf)
        check(f"{integrator}: the unlimited trajectory differs (by {np.max(np.abs(got - free)):.3g})",
              np.max(np.abs(got - free)) > 1.0)
        s = summary(d)
        stages = s["rhs_evaluations"]
        check(f"{integrator}: 0 < saturated_stages {s['saturated_stages']} < {stages} stages",
              0 < s["saturated_stages"] < stages)
        check(f"{integrator}: summary.json's max_acceleration is 1.5", s["max_acceleration"] == 1.5)
        check(f"{integrator}: the text summary says it",
              f"|a| <= 1.5: saturated in {s['saturated_stages']} robot-stages" in done.stdout, done.stdout)
        # with the limit's work counted as input the budget closes
        residual = s["energy_budget"]["max_relative_residual"] if s.get("energy_budget") else None
        check(f"{integrator}: energy budget residual {residual} < 1e-10", residual is not None and residual < 1e-10)
        # the reference's own switch: the robot saturated until about where solve_ivp says
        a = 40.0 * np.hypot(ref[:, 0] - 1.0, ref[:, 1] + 2.0) / 2.0
        expected = int(np.sum(a > 1.5)) * 10 * 4  # output_every 10 steps, 4 stages a step
        check(f"{integrator}: saturated_stages {s['saturated_stages']} near the reference's {expected} "
              "(within 2 rows)", abs(s["saturated_stages"] - expected) <= 2 * 40)

    # five robots with springs (f_i in the limited acceleration) on 1, 2, 3 ranks
    limit = "control.max_acceleration=3.0"
    counts, dirs = [], []
    for ranks, exchange in ((1, "allgather"), (2, "neighbor"), (3, "allgather"), (3, "neighbor")):
        d = out / f"five_np{ranks}_{exchange}"
        run(args, ranks, FIVE_CFG, d, limit, f'simulation.exchange="{exchange}"', "simulation.t_end=4.0",
            "simulation.steps=2000")
        counts.append(summary(d)["saturated_stages"])
        dirs.append(d)
    names = data_files(dirs[0])
    check(f"five robots: {len(names)} Robot files", len(names) == 6)
    for d in dirs[1:]:
        check(f"five robots: {d.name} byte-identical to {dirs[0].name}", same_files(dirs[0], d, names))
    check(f"five robots: saturated_stages {counts} equal and > 0", len(set(counts)) == 1 and counts[0] > 0)
    free = out / "five_free"
    run(args, 1, FIVE_CFG, free, "simulation.t_end=4.0", "simulation.steps=2000")
    check("five robots: the limited run differs from the unlimited one", not same_files(dirs[0], free, names))
    check("five robots: no limit, saturated_stages 0 and max_acceleration null",
          summary(free)["saturated_stages"] == 0 and summary(free)["max_acceleration"] is None)
    never = out / "five_never"
    run(args, 1, FIVE_CFG, never, "control.max_acceleration=1e9", "simulation.t_end=4.0", "simulation.steps=2000")
    check("five robots: a limit that never binds is byte-identical to none (Robot*.dat)",
          same_files(never, free, names))
    check("five robots: ... and diagnostics.dat's rows (its header names the limit)",
          rows_of(never / "diagnostics.dat") == rows_of(free / "diagnostics.dat"))
    check("five robots: ... and saturated_stages 0", summary(never)["saturated_stages"] == 0)

    # a sweep over alpha on 2 ranks: sweep.csv's saturated_stages column is each member's count
    sweep_file = out / "alpha.sweep"
    sweep_file.write_text("""sweep = {
  axes = ( { key = "control.max_acceleration"; values = [1.5, 3.0, 1.0e9]; } );
  keep = "none";
  arrival_radius = 0.05;
};
""")
    sweep_dir = out / "sweep"
    command = [args.mpiexec, args.np_flag, "2", args.apfsim, "--overwrite", "--sweep", str(sweep_file), LIMIT_CFG,
               "-o", str(sweep_dir)]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=240)
    check("sweep over alpha on 2 ranks: exit 0", done.returncode == 0, done.stdout + done.stderr)
    lines = (sweep_dir / "sweep.csv").read_text().splitlines()
    header = lines[0].split(",")
    check("sweep.csv has a saturated_stages column", "saturated_stages" in header, lines[0])
    if "saturated_stages" in header:
        column = [int(line.split(",")[header.index("saturated_stages")]) for line in lines[1:]]
        single = summary(out / "single_rk4")["saturated_stages"]
        alpha3 = out / "single_alpha3"
        run(args, 0, LIMIT_CFG, alpha3, "control.max_acceleration=3.0")
        expected = [single, summary(alpha3)["saturated_stages"], 0]
        check(f"sweep.csv's saturated_stages {column} = the runs' own {expected}", column == expected)


ANTIPODAL_CFG = "configs/safety/antipodal_swap.cfg"
POLYGON_CFG = "tests/goals/polygon_goals.cfg"


def oscillator(t_eval, q0, v0, goal, gain, mass, damping):
    def rhs(_t, y):
        return np.concatenate([y[2:], (-gain * (y[:2] - goal) - damping * y[2:]) / mass])

    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), np.concatenate([q0, v0]), method="DOP853",
                    t_eval=t_eval, rtol=1e-12, atol=1e-12)
    return sol.y.T


def robots_dat(directory):
    """name -> (x, y, vx, vy, mass) at t_start, from robots.dat."""
    out = {}
    for line in (Path(directory) / "robots.dat").read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        f = line.split()
        out[f[0]] = np.array([float(v) for v in f[1:6]])
    return out


def compare_oscillators(label, directory, goals, gain, damping, tolerance):
    start = robots_dat(directory)
    worst = 0.0
    for name, goal in goals.items():
        rows = robot_rows(Path(directory) / f"Robot{name}.dat")
        r = start[name]
        ref = oscillator(rows[:, 0], r[:2], r[2:4], goal, gain, r[4], damping)
        worst = max(worst, float(np.max(np.abs(rows[:, [1, 3, 2, 4]] - ref))))
    check(f"{label}: {len(goals)} Robot files against solve_ivp to their own goals (max error {worst:.2e})",
          worst <= tolerance)


def final_goal_distance(directory, goals):
    worst = 0.0
    for name, goal in goals.items():
        last = robot_rows(Path(directory) / f"Robot{name}.dat")[-1]
        worst = max(worst, math.hypot(last[1] - goal[0], last[3] - goal[1]))
    return worst


def cmd_goals(args):
    out = Path(args.out)
    # the antipodal swap: each robot to the antipodal point
    goals = {f"R{k}": -4.0 * np.array([math.cos(2 * math.pi * k / 8), math.sin(2 * math.pi * k / 8)])
             for k in range(8)}
    dirs = []
    for ranks in (1, 3):
        d = out / f"antipodal_np{ranks}"
        run(args, ranks, ANTIPODAL_CFG, d, "simulation.checkpoint_every=1300")
        dirs.append(d)
    compare_oscillators("antipodal swap", dirs[0], goals, 2.0, 2.0, 1e-7)
    names = data_files(dirs[0])
    check("antipodal swap: 3 ranks byte-identical to 1", len(names) == 8 and same_files(dirs[0], dirs[1], names))
    s = summary(dirs[0])
    check("antipodal swap: per_robot_goals true", s["per_robot_goals"] is True)
    check(f"antipodal swap: goal_centroid {s['goal_centroid']} is the goals' mean (0, 0)",
          max(abs(c) for c in s["goal_centroid"]) < 1e-12)
    c = s["centroid"]
    check("antipodal swap: centroid_distance to the goals' centroid",
          abs(s["centroid_distance"] - math.hypot(c[0] - s["goal_centroid"][0], c[1] - s["goal_centroid"][1])) < 1e-15)
    expected = final_goal_distance(dirs[0], goals)
    check(f"antipodal swap: max_goal_distance {s['max_goal_distance']:.6g} = the files' {expected:.6g}",
          abs(s["max_goal_distance"] - expected) <= 1e-12 * max(1.0, expected) and expected > 0)
    first = [float(v) for v in rows_of(dirs[0] / "diagnostics.dat")[0].split()]
    check(f"antipodal swap: E(t_start) = {first[1]} = k_f sum |q_i - q_T,i|^2 / 2 = 512", abs(first[1] - 512.0) < 1e-9)
    residual = s["energy_budget"]["max_relative_residual"]
    check(f"antipodal swap: energy budget residual {residual:.2e} < 1e-9", residual < 1e-9)
    # restart from the checkpoint at step 1300 on 2 ranks: the same files
    restarted = out / "antipodal_restart"
    subprocess.run(["rm", "-rf", str(restarted)], check=True)
    subprocess.run(["cp", "-r", str(dirs[0]), str(restarted)], check=True)
    command = [args.mpiexec, args.np_flag, "2", args.apfsim, "-q", "--restart", str(restarted / "checkpoint.bin"),
               "-o", str(restarted)]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=240)
    check("antipodal swap: restart from step 1300 on 2 ranks: exit 0", done.returncode == 0, done.stderr)
    check("antipodal swap: ... from step 1300", summary(restarted)["start_step"] == 1300)
    check("antipodal swap: ... Robot files byte-identical to the uninterrupted run", same_files(dirs[0], restarted, names))

    # the navigation function with a goal of a robot's own
    def nav_cfg(name, target, robots):
        path = out / f"{name}.cfg"
        path.write_text(f"""simulation: {{ t_start = 0.0; t_end = 20.0; steps = 10000; output_every = 20; }};
potential:  {{ type = "navigation"; target = {target}; kappa = 2.0;
              workspace = {{ center = [0.0, 0.0]; radius = 6.0; }};
              obstacles = ( {{ center = [0.0, 0.0]; radius = 1.0; }} ); }};
control:    {{ law = "normalized"; gain = 3.0; damping = 3.0; }};
formation:  {{ edges = (); }};
robots = ( {robots} );
""")
        return str(path)

    a = '{ name = "A"; position = [-3.0, -2.0]; }'
    b = '{ name = "B"; position = [-2.0, -3.5]; target = [-1.0, 3.0]; }'
    b_plain = '{ name = "B"; position = [-2.0, -3.5]; }'
    both, alone_a, alone_b = out / "nav_both", out / "nav_A", out / "nav_B"
    run(args, 2, nav_cfg("nav_both", "[2.5, 2.5]", a + ",\n" + b), both)
    run(args, 1, nav_cfg("nav_A", "[2.5, 2.5]", a), alone_a)
    run(args, 1, nav_cfg("nav_B", "[-1.0, 3.0]", b_plain), alone_b)
    check("navigation: A's rows (potential.target) identical to A alone",
          rows_of(both / "RobotA.dat") == rows_of(alone_a / "RobotA.dat"))
    check("navigation: B's rows (its own goal) identical to B alone with potential.target = its goal",
          rows_of(both / "RobotB.dat") == rows_of(alone_b / "RobotB.dat"))
    b_last = robot_rows(both / "RobotB.dat")[-1]
    check(f"navigation: B ends near its own goal (distance {math.hypot(b_last[1] + 1, b_last[3] - 3):.3g} < 0.1)",
          math.hypot(b_last[1] + 1.0, b_last[3] - 3.0) < 0.1)
    a_last = robot_rows(both / "RobotA.dat")[-1]
    check(f"navigation: A ends near potential.target (distance {math.hypot(a_last[1] - 2.5, a_last[3] - 2.5):.3g})",
          math.hypot(a_last[1] - 2.5, a_last[3] - 2.5) < 0.1)

    # a spread polygon with robots.target_offset
    goals = {f"r{k}": np.array([10.0, -3.0]) + 5.0 * np.array([math.cos(2 * math.pi * k / 80),
                                                              math.sin(2 * math.pi * k / 80)]) for k in range(80)}
    dirs = []
    for ranks in (1, 2, 3):
        d = out / f"polygon_np{ranks}"
        run(args, ranks, POLYGON_CFG, d)
        dirs.append(d)
    check("polygon: a spread swarm", summary(dirs[1])["setup"]["swarm"] == "spread", json.dumps(summary(dirs[1])["setup"]))
    compare_oscillators("polygon, target_offset", dirs[0], goals, 1.0, 1.5, 1e-7)
    names = data_files(dirs[0])
    for d in dirs[1:]:
        check(f"polygon: {d.name} byte-identical to {dirs[0].name}", len(names) == 80 and same_files(dirs[0], d, names))
    # a spread swarm's restart: the goals again from the layout, not from the checkpoint's states
    first = out / "polygon_checkpoint"
    run(args, 3, POLYGON_CFG, first, "simulation.checkpoint_every=700")
    restarted = out / "polygon_restart"
    subprocess.run(["rm", "-rf", str(restarted)], check=True)
    subprocess.run(["cp", "-r", str(first), str(restarted)], check=True)
    command = [args.mpiexec, args.np_flag, "2", args.apfsim, "-q", "--restart", str(restarted / "checkpoint.bin"),
               "-o", str(restarted)]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=240)
    check("polygon: restart from step 700 (3 ranks) on 2 ranks: exit 0", done.returncode == 0, done.stderr)
    check("polygon: ... Robot files byte-identical to the uninterrupted run", same_files(first, restarted, names))
    s = summary(dirs[2])
    check(f"polygon: goal_centroid {s['goal_centroid']} = potential.target", np.allclose(s["goal_centroid"], [10, -3],
                                                                                          atol=1e-12))
    expected = final_goal_distance(dirs[2], goals)
    check(f"polygon: max_goal_distance {s['max_goal_distance']:.6g} = the files' {expected:.6g}",
          abs(s["max_goal_distance"] - expected) <= 1e-12 * max(1.0, expected))

    # without goals of their own
    plain = out / "plain"
    run(args, 1, POLYGON_CFG, plain, "robots.target_offset=false")
    s = summary(plain)
    check("no per-robot goals: per_robot_goals false, goal_centroid = potential.target",
          s["per_robot_goals"] is False and s["goal_centroid"] == [10.0, -3.0])
    compare_oscillators("no per-robot goals: every robot to potential.target", plain,
                        {name: np.array([10.0, -3.0]) for name in goals}, 1.0, 1.5, 1e-7)


def cmd_bad(args):
    out = Path(args.out)
    (out / "outside.cfg").write_text("""simulation: { t_end = 1.0; steps = 10; };
potential:  { type = "quadratic"; workspace = { center = [0.0, 0.0]; radius = 3.0; }; };
robots = ( { name = "A"; position = [1.0, 0.0]; },
           { name = "B"; position = [0.0, 1.0]; target = [-4.0, 0.0]; } );
""")
    cases = [
        (["control.max_acceleration=0.0"], r"control\.max_acceleration.*> 0"),
        (["control.max_acceleration=-1.0"], r"control\.max_acceleration.*> 0"),
        (['control.max_acceleration="fast"'], r"control\.max_acceleration.*none"),
        (['simulation.coupling="step"'],
         r"limit_single\.cfg:9: control\.max_acceleration: .*step coupling.*expected"),
        (['simulation.integrator="arkode"', "arkode.imex=true"],
         r"limit_single\.cfg:9: control\.max_acceleration: .*IMEX.*expected"),
    ]
    goal_cases = [
        (POLYGON_CFG, ["start.rotation=0.5"], r"start\.rotation: robots\.target_offset .*expected start\.rotation = 0"),
        (str(Path(args.out) / "outside.cfg"), [],
         r"outside\.cfg:4: robots\[1\]\.target: robot \"B\"'s goal \(-4, 0\) is outside the workspace.*"
         r"expected a point in free space"),
    ]
    cases = [(LIMIT_CFG, sets, pattern) for sets, pattern in cases] + goal_cases
    for k, (cfg, sets, pattern) in enumerate(cases):
        d = out / f"bad{k}"
        done = run(args, 0, cfg, d, *sets, expect=1)
        text = done.stdout + done.stderr
        check(f"{sets}: message matches {pattern!r}", re.search(pattern, text) is not None, text)
        check(f"{sets}: no step was taken (no Robot file)", not list(d.glob("Robot*.dat")))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=("limit", "goals", "bad"))
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", default="mpiexec")
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    {"limit": cmd_limit, "goals": cmd_goals, "bad": cmd_bad}[args.mode](args)
    print(f"check_goals {args.mode}: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
