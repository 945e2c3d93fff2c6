#!/usr/bin/env python3
"""tests/python: robot-level inputs (apfsim.Run.set_inputs, apf_set_inputs) against an
independent numpy RK4 of the same equations. Three robots of different masses, no edges,
the quadratic well (u = -k_f (q - target), the gradient law) and friction c; each rank sets
an external force F_i(t_n) = A (sin(0.3 n + i), cos(0.2 n + 2 i)) on its own robots before
step n (held over the step's four stages), from a step callback:
  - double integrators: m dv/dt = u + F - c v, every step's states within 1e-12 of numpy's;
  - single integrators (model = "single_integrator"): dq/dt = (u + F) / c, the same;
  - the energy budget (diagnostics.dat) closes with the inputs' work as input power: its
    max relative residual stays at RK4's level (< 1e-6), not the inputs' size;
  - set_inputs(None) gives the run without inputs again: the states after it follow the
    uninput equations (the same check against numpy with F = 0 from that step on);
  - with simulation.coupling = "step" set_inputs is refused (ERR_STATE), as a wrong shape is.
usage: mpirun -np N python inputs.py DIR"""
import json
import pathlib
import sys

import numpy as np
from mpi4py import MPI

import apfsim
from mpi_report import finish

STEPS, T_END, GAIN, FRICTION, A = 300, 3.0, 1.5, 0.7, 2.0
TARGET = np.array([1.0, -0.5])
START = np.array([[0.0, 0.0], [2.0, 1.0], [-1.0, 3.0]])
MASS = np.array([1.0, 2.0, 0.5])
CLEAR_AT = 200  # set_inputs(None) before this step


def config(model, directory):
    robots = ",\n".join(f'{{ name = "R{i}"; position = [{q[0]}, {q[1]}]; mass = {m}; model = "{model}"; }}'
                        for i, (q, m) in enumerate(zip(START, MASS)))
    return f"""simulation: {{ t_start = 0.0; t_end = {T_END}; steps = {STEPS}; output_dir = "{directory}";
              output_every = 10; diagnostics = true; }};
potential: {{ type = "quadratic"; target = [{TARGET[0]}, {TARGET[1]}]; }};
control: {{ law = "gradient"; gain = {GAIN}; damping = {FRICTION}; }};
formation: {{ edges = (); }};
robots = ( {robots} );
"""


def force(n, i):
    return A * np.array([np.sin(0.3 * n + i), np.cos(0.2 * n + 2 * i)]) if n < CLEAR_AT else np.zeros(2)


def reference(model):
    """numpy's RK4 of the same equations, F held over each step; states at every step"""
    h = T_END / STEPS
    q, v = START.copy(), np.zeros_like(START)
    out = [np.hstack([q, v])]
    for n in range(STEPS):
        F = np.array([force(n, i) for i in range(3)])
        if model == "double_integrator":
            def rate(q, v):
                return v, (-GAIN * (q - TARGET) + F - FRICTION * v) / MASS[:, None]
            k1 = rate(q, v)
            k2 = rate(q + h / 2 * k1[0], v + h / 2 * k1[1])
            k3 = rate(q + h / 2 * k2[0], v + h / 2 * k2[1])
            k4 = rate(q + h * k3[0], v + h * k3[1])
            q = q + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            v = v + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        else:
            def rate(q):
                return (-GAIN * (q - TARGET) + F) / FRICTION
            k1 = rate(q)
            k2 = rate(q + h / 2 * k1)
            k3 = rate(q + h / 2 * k2)
            k4 = rate(q + h * k3)
            q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(np.hstack([q, v]))
    return np.array(out)


def main():
    comm = MPI.COMM_WORLD
    directory = pathlib.Path(sys.argv[1])
    problems = []
    worst = {}
    for model in ("double_integrator", "single_integrator"):
        expected = reference(model)
        with apfsim.Run(config(model, directory / model), comm=comm, overwrite=True, quiet=True) as run:
            mine = run.global_indices

            def before(n):
                if n < CLEAR_AT:
                    run.set_inputs(np.array([force(n, int(i)) for i in mine]).reshape(len(mine), 2))
                elif n == CLEAR_AT:
                    run.set_inputs(None)

            before(0)
            error = 0.0
            for n in range(STEPS):
                run.step(1)
                before(n + 1)
                got = run.states[:, :2] if model == "single_integrator" else run.states
                want = expected[n + 1][mine][:, :got.shape[1]]
                error = max(error, float(np.max(np.abs(got - want))) if len(mine) else 0.0)
            worst[model] = comm.allreduce(error, op=MPI.MAX)
            run.finish()
        if worst[model] > 1e-12:
            problems.append(f"{model}: states {worst[model]:.3g} from numpy's")
        budget = json.loads((directory / model / "summary.json").read_text())["energy_budget"]
        worst[model + " budget"] = budget["max_relative_residual"]
        if not budget["max_relative_residual"] < 1e-6:
            problems.append(f"{model}: the budget's max relative residual {budget['max_relative_residual']:.3g}")
    # the step coupling evaluates u outside the pass: refused, with the reason
    with apfsim.Run(config("double_integrator", directory / "step"), ['simulation.coupling="step"'], comm=comm,
                    overwrite=True, quiet=True, no_files=True) as run:
        try:
            run.set_inputs(np.zeros((run.owned_count, 2)))
            problems.append("the step coupling: set_inputs not refused")
        except apfsim.Error as error:
            if error.code != apfsim.ERR_STATE or "stage coupling" not in str(error):
                problems.append(f"the step coupling: {error.name}: {error}")
        try:
            run.set_inputs(np.zeros((run.owned_count + 1, 2)))
            problems.append("a wrong shape: not refused")
        except ValueError:
            pass
    finish(comm, problems, "inputs: " + ", ".join(f"{k} {v:.3g}" for k, v in worst.items()))


if __name__ == "__main__":
    main()
