#!/usr/bin/env python3
"""tests/python: the library in 3-D (simulation.dimension = 3; docs/api.md). Five robots in
R^3 with different masses, complete spring-damper edges, the quadratic well (gradient law)
and friction; each rank sets an external force F_i(t_n) in R^3 on its own robots before
step n (apf_set_inputs, held over the step's stages). Against an independent numpy RK4 of
m dv/dt = -k_f (q - q_T) + F - c v - f, f_i = sum_j (k_s (|r|^2 - d^2) + k_d 2 r.s) r:
  - Run.dimension is 3; states are owned x 6 (x, y, z, vx, vy, vz), positions and
    velocities owned x 3, and apf_owned_positions / apf_owned_velocities copy the same
    3 doubles a robot;
  - every step's states within 1e-12 of numpy's;
  - metrics: the centroid is a triple, the mean of every rank's positions, and
    centroid_distance its distance to the target in R^3;
  - a wrong input shape (owned x 2) is refused.
usage: mpirun -np N python space.py DIR"""
import ctypes
import itertools
import pathlib
import sys

import numpy as np
from mpi4py import MPI

import apfsim
from mpi_report import finish

STEPS, T_END, GAIN, FRICTION, KS, KD, REST, A = 200, 2.0, 1.5, 0.7, 20.0, 0.5, 1.0, 2.0
TARGET = np.array([1.0, -0.5, 0.75])
START = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.2], [0.4, 0.9, -0.1], [0.5, 0.3, 0.8], [-0.6, 0.2, 0.4]])
MASS = np.array([1.0, 2.0, 0.5, 1.5, 0.8])
EDGES = list(itertools.combinations(range(len(START)), 2))


def config(directory):
    robots = ",\n".join(f'{{ name = "R{i}"; position = [{q[0]}, {q[1]}, {q[2]}]; mass = {m}; }}'
                        for i, (q, m) in enumerate(zip(START, MASS)))
    return f"""simulation: {{ dimension = 3; t_end = {T_END}; steps = {STEPS}; output_dir = "{directory}";
              output_every = 10; stability = "ignore"; diagnostics = false; }};
potential: {{ type = "quadratic"; target = [{TARGET[0]}, {TARGET[1]}, {TARGET[2]}]; }};
control: {{ law = "gradient"; gain = {GAIN}; damping = {FRICTION}; }};
formation: {{ stiffness = {KS}; damping = {KD}; edges = "complete"; rest_length = {REST}; }};
robots = ( {robots} );
"""


def force(n, i):
    return A * np.array([np.sin(0.3 * n + i), np.cos(0.2 * n + 2 * i), np.sin(0.1 * n - i)])


def reference():
    """numpy's RK4 of the same equations, F held over each step; (q, v) at every step"""
    h = T_END / STEPS
    q, v = START.copy(), np.zeros_like(START)
    out = [np.hstack([q, v])]

    def rate(q, v, F):
        f = np.zeros_like(q)
        for i, j in EDGES:
            r, s = q[i] - q[j], v[i] - v[j]
            m = KS * (r @ r - REST ** 2) + KD * 2 * (r @ s)
            f[i] += m * r
            f[j] -= m * r
        return v, (-GAIN * (q - TARGET) + F - FRICTION * v - f) / MASS[:, None]

    for n in range(STEPS):
        F = np.array([force(n, i) for i in range(len(START))])
        k1 = rate(q, v, F)
        k2 = rate(q + h / 2 * k1[0], v + h / 2 * k1[1], F)
        k3 = rate(q + h / 2 * k2[0], v + h / 2 * k2[1], F)
        k4 = rate(q + h * k3[0], v + h * k3[1], F)
        q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out.append(np.hstack([q, v]))
    return np.array(out)


def copied(run, name):
    """apf_owned_positions / apf_owned_velocities into an owned x 3 array"""
    call = apfsim._declare(name, ctypes.c_int, apfsim._run_p, ctypes.POINTER(ctypes.c_double), ctypes.c_int)
    n = run.owned_count
    array = np.full((n, 3), np.nan)
    status = call(run._live(), array.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), n)
    return status, array


def main():
    comm = MPI.COMM_WORLD
    directory = pathlib.Path(sys.argv[1])
    problems = []
    expected = reference()
    error = 0.0
    with apfsim.Run(config(directory / "run"), comm=comm, overwrite=True, quiet=True) as run:
        mine = run.global_indices
        if run.dimension != 3:
            problems.append(f"Run.dimension {run.dimension}")
        if run.states.shape != (len(mine), 6) or run.positions.shape != (len(mine), 3):
            problems.append(f"shapes: states {run.states.shape}, positions {run.positions.shape}")
        try:
            run.set_inputs(np.zeros((len(mine), 2)))
            problems.append("an owned x 2 input in 3-D: not refused")
        except ValueError:
            pass
        for n in range(STEPS):
            run.set_inputs(np.array([force(n, int(i)) for i in mine]).reshape(len(mine), 3))
            run.step(1)
            error = max(error, float(np.max(np.abs(run.states - expected[n + 1][mine]))) if len(mine) else 0.0)
        for name, columns in (("apf_owned_positions", slice(0, 3)), ("apf_owned_velocities", slice(3, 6))):
            status, array = copied(run, name)
            if status != 0 or not np.array_equal(array, run.states[:, columns]):
                problems.append(f"{name}: status {status}, not the states' columns {columns}")
        metrics = run.metrics
        everyone = np.vstack([p for p in comm.allgather(run.positions.copy()) if len(p)])
        centroid = everyone.mean(axis=0)
        if len(metrics["centroid"]) != 3 or np.max(np.abs(np.array(metrics["centroid"]) - centroid)) > 1e-14:
            problems.append(f"metrics centroid {metrics['centroid']} against {centroid}")
        distance = float(np.linalg.norm(centroid - TARGET))
        if abs(metrics["centroid_distance"] - distance) > 1e-14:
            problems.append(f"centroid_distance {metrics['centroid_distance']} against {distance}")
        run.finish()
    worst = comm.allreduce(error, op=MPI.MAX)
    if not worst < 1e-12:
        problems.append(f"states {worst:.3g} from numpy's")
    moved = float(np.max(np.abs(expected[-1] - expected[0])))
    finish(comm, problems, f"space: 3-D states {worst:.3g} from numpy's RK4 (the robots moved {moved:.2f})")


if __name__ == "__main__":
    main()
