#!/usr/bin/env python3
"""A plane of R^3 (issue 24's check "a 2-D configuration embedded in a tilted plane"):
a 2-D run and the same run in 3-D with every vector turned by one fixed rotation R onto a
tilted plane (positions, velocities, the target, per-robot goals, the obstacles' and the
workspace's centres) must give the 2-D trajectories turned by R, to round-off.

    check_space_tilt.py --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR

The navigation function's balls have their centres in the plane, so on the plane they cut
the 2-D discs (|q - c|^2 is the same in the plane and in R^3) and phi and its gradient
there are the plane's; the springs' forces lie in the plane. Nothing is taken from
apfsim's 3-D output but the rows compared: the reference is the 2-D run turned by R in
numpy. Cases: both potentials, both laws, RK4 and ARKode (fixed RK4 and adaptive), k_d > 0,
unequal masses, initial velocities and a robot's own goal; 3 ranks for the 3-D run.
A run that leaves the plane (z' = n . q != 0) or turns the wrong way fails the difference.
Prints one line per check and "check_space_tilt: P passed, F failed"; exit 1 on a failure.
"""
import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from check_harness import check, rows, run, tally  # noqa: E402


def rotation(axis, angle):
    """Rodrigues' rotation about the unit axis"""
    k = np.array(axis, float) / np.linalg.norm(axis)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * cross + (1 - math.cos(angle)) * cross @ cross


R = rotation([1.0, -2.0, 0.7], 0.9)   # a tilt with no special direction
SHIFT = np.array([0.3, -0.2, 0.45])    # and the plane moved off the origin


def lift(p):
    """a point of the plane into R^3"""
    return R @ np.array([p[0], p[1], 0.0]) + SHIFT


def turn(v):
    """a vector of the plane into R^3"""
    return R @ np.array([v[0], v[1], 0.0])


def vec(v):
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


ROBOTS = [("A", (-2.0, -4.0), (0.2, 0.0), 1.0, None),
          ("B", (-2.0, -3.0), (0.0, -0.1), 1.3, None),
          ("C", (-2.866025, -3.5), (0.0, 0.0), 0.8, (2.0, 3.0))]


def config(dimension, potential, law, integrator, kd):
    """case 2's triangle (the navigation function around one obstacle, or the quadratic
    well) with velocities, masses and one robot's goal, in the plane or lifted by R"""
    point = (lambda p: vec(p)) if dimension == 2 else (lambda p: vec(lift(p)))
    direction = (lambda v: vec(v)) if dimension == 2 else (lambda v: vec(turn(v)))
    robots = []
    for name, q, v, m, goal in ROBOTS:
        text = f'{{ name = "{name}"; position = {point(q)}; velocity = {direction(v)}; mass = {m!r};'
        if goal is not None:
            text += f" target = {point(goal)};"
        robots.append(text + " }")
    arkode = ""
    if integrator == "arkode-fixed":
        arkode = 'arkode: { method = "rk4"; adaptive = false; };'
    elif integrator == "arkode-adaptive":
        arkode = 'arkode: { method = "ARKODE_DORMAND_PRINCE_7_4_5"; adaptive = true; rtol = 1e-10; atol = 1e-12; };'
    # the quadratic well ignores obstacles (the robots would cross the ball): none; the
    # gradient law's pull is weak far from the target: a larger gain moves the robots
    obstacles = f"{{ center = {point((0.0, 0.0))}; radius = 1.5; }}" if potential == "navigation" else ""
    gain = 40.0 if (law, potential) == ("gradient", "navigation") else 5.0
    return f"""simulation: {{ dimension = {dimension}; t_end = 1.5; steps = 3000; output_every = 10;
  integrator = "{'rk4' if integrator == 'rk4' else 'arkode'}"; stability = "ignore"; diagnostics = false; }};
{arkode}
potential: {{ type = "{potential}"; target = {point((2.5, 2.5))}; kappa = 1.6;
  workspace = {{ center = {point((0.0, 0.0))}; radius = 5.2; }};
  obstacles = ( {obstacles} ); gradient = "analytic"; }};
control: {{ law = "{law}"; gain = {gain!r}; damping = 3.0; }};
formation: {{ stiffness = 3000.0; damping = {kd!r}; edges = "complete"; rest_length = 1.0; }};
robots = ( {", ".join(robots)} );
"""


def trajectories(out, dimension):
    """(time, q, v) of every robot from Robot*.dat: 2-D t x vx y vy, 3-D t x vx y vy z vz"""
    data = [rows(Path(out) / f"Robot{name}.dat") for name, *_ in ROBOTS]
    t = data[0][:, 0]
    cols_q, cols_v = ([1, 3], [2, 4]) if dimension == 2 else ([1, 3, 5], [2, 4, 6])
    return t, np.stack([d[:, cols_q] for d in data], 1), np.stack([d[:, cols_v] for d in data], 1)


def main():
    parser = argparse.ArgumentParser()
    for name in ("--apfsim", "--mpiexec", "--np-flag", "--out"):
        parser.add_argument(name, required=True)
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cases = [("navigation", "normalized", "rk4", 0.0), ("navigation", "gradient", "rk4", 2.0),
             ("quadratic", "gradient", "rk4", 0.0), ("quadratic", "normalized", "rk4", 2.0),
             ("navigation", "normalized", "arkode-fixed", 0.0), ("quadratic", "gradient", "arkode-fixed", 2.0),
             ("navigation", "gradient", "arkode-adaptive", 0.0)]
    for potential, law, integrator, kd in cases:
        tag = f"{potential}-{law}-{integrator}-kd{kd:g}"
        plane, space = out / f"{tag}.2d.cfg", out / f"{tag}.3d.cfg"
        plane.write_text(config(2, potential, law, integrator, kd))
        space.write_text(config(3, potential, law, integrator, kd))
        run(args, 0, plane, out / f"{tag}-2d")
        run(args, 3, space, out / f"{tag}-3d")
        t2, q2, v2 = trajectories(out / f"{tag}-2d", 2)
        t3, q3, v3 = trajectories(out / f"{tag}-3d", 3)
        lifted_q = np.einsum("ij,tnj->tni", R, np.concatenate([q2, np.zeros(q2.shape[:2] + (1,))], 2)) + SHIFT
        lifted_v = np.einsum("ij,tnj->tni", R, np.concatenate([v2, np.zeros(v2.shape[:2] + (1,))], 2))
        same_rows = t2.shape == t3.shape and np.array_equal(t2, t3)
        check(f"{tag}: the same output times ({len(t2)} rows)", same_rows, f"{t2.shape} vs {t3.shape}")
        if not same_rows:
            continue
        moved = np.max(np.linalg.norm(q2[-1] - q2[0], axis=1))
        dq = np.max(np.abs(q3 - lifted_q))
        dv = np.max(np.abs(v3 - lifted_v))
        # round-off of a few thousand steps: ~1e-12 of values of order 5 (adaptive: the
        # step controller sees different rounding, its tolerance bounds the difference)
        bound = 1e-6 if integrator == "arkode-adaptive" else 1e-10
        check(f"{tag}: 3-D = 2-D turned onto the plane (positions {dq:.1e}, velocities {dv:.1e} < {bound:g};"
              f" robots moved up to {moved:.2f})", dq < bound and dv < bound and moved > 0.5)
    return _summary()


def _summary():
    print(f"check_space_tilt: {tally['passed']} passed, {tally['failed']} failed")
    return 1 if tally["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
