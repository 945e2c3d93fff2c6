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
    check_goals.py bad --apfsim EXE --out DIR
        a limit of 0, of -1, of a word, with coupling = "step", with ARKode IMEX: each
        refused before any step with exit status 1 and "FILE:LINE: control.max_acceleration"
        (or the key read) and what was expected.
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


def cmd_bad(args):
    out = Path(args.out)
    cases = [
        (["control.max_acceleration=0.0"], r"control\.max_acceleration.*> 0"),
        (["control.max_acceleration=-1.0"], r"control\.max_acceleration.*> 0"),
        (['control.max_acceleration="fast"'], r"control\.max_acceleration.*none"),
        (['simulation.coupling="step"'],
         r"limit_single\.cfg:9: control\.max_acceleration: .*step coupling.*expected"),
        (['simulation.integrator="arkode"', "arkode.imex=true"],
         r"limit_single\.cfg:9: control\.max_acceleration: .*IMEX.*expected"),
    ]
    for k, (sets, pattern) in enumerate(cases):
        d = out / f"bad{k}"
        done = run(args, 0, LIMIT_CFG, d, *sets, expect=1)
        text = done.stdout + done.stderr
        check(f"{sets}: message matches {pattern!r}", re.search(pattern, text) is not None, text)
        check(f"{sets}: no step was taken (no RobotA.dat)", not (d / "RobotA.dat").exists())


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=("limit", "bad"))
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", default="mpiexec")
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    {"limit": cmd_limit, "bad": cmd_bad}[args.mode](args)
    print(f"check_goals {args.mode}: {passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
