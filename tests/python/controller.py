#!/usr/bin/env python3
"""tests/python: a Python controller (apfsim.Run(..., controller=fn), through the controller
plugin ABI) that reimplements the built-in gradient law, u = -k_f grad phi(q), runs case 2
into DIR/gradient (its files are compared with the executable's run of the built-in law by
the next test); the controller sees each rank's own robots only, at increasing stage times;
a controller that raises stops the run with apfsim.Error ERR_RUN carrying its text on every
rank; one that returns the wrong shape too.
usage: mpirun -np 3 python controller.py CONFIG DIR OVERRIDES..."""
import pathlib
import sys

import numpy as np
from mpi4py import MPI

import apfsim


def main():
    comm = MPI.COMM_WORLD
    config, directory, overrides = sys.argv[1], pathlib.Path(sys.argv[2]), sys.argv[3:]
    problems = []
    seen = {"calls": 0, "indices": set(), "times": []}

    def gradient_law(state):
        seen["calls"] += 1
        seen["indices"].update(int(k) for k in state.indices)
        if not seen["times"] or seen["times"][-1] != state.time:
            seen["times"].append(state.time)
        return -state.gain * state.gradient()

    with apfsim.Run(config, overrides=overrides, comm=comm, output_dir=directory / "gradient", overwrite=True,
                    quiet=True, controller=gradient_law) as run:
        run.step(run.last_step)
        owned = set(int(k) for k in run.global_indices)
        steps, robots = run.last_step, run.robot_count
    # RK4: 4 evaluations a step (stage times t_n, t_n + h/2 twice, t_n + h), and one for the
    # energy budget's last row (diagnostics.dat's input power at t_end: no step follows it)
    if seen["calls"] != 4 * steps + 1:
        problems.append(f"{seen['calls']} controller calls for {steps} steps, expected {4 * steps + 1}")
    if seen["indices"] != owned:
        problems.append(f"the controller saw robots {sorted(seen['indices'])}, the rank owns {sorted(owned)}")
    # (t_n + h, a last stage, and t_{n+1} of the next step's first may differ in the last bit)
    if any(b < a - 1e-12 for a, b in zip(seen["times"], seen["times"][1:])):
        problems.append("the controller's times decrease")
    all_seen = comm.allgather(sorted(seen["indices"]))
    if sorted(k for part in all_seen for k in part) != list(range(robots)):
        problems.append(f"the ranks' robots {all_seen} are not each robot once")

    def failing(state):
        if state.time >= 0.01:
            raise RuntimeError("the test controller gives up")
        return np.zeros((len(state.indices), state.dimension))

    def wrong_shape(state):
        return np.zeros(3)

    for name, law, text in (("raises", failing, "RuntimeError: the test controller gives up"),
                            ("shape", wrong_shape, "returned u of shape (3,), expected")):
        try:
            with apfsim.Run(config, overrides=overrides, comm=comm, output_dir=directory / name, overwrite=True,
                            quiet=True, controller=law) as run:
                run.step(run.last_step)
            problems.append(f"{name}: the run did not fail")
        except apfsim.Error as error:
            if error.code != apfsim.ERR_RUN or text not in error.text:
                problems.append(f"{name}: raised {error.name} with {error.text!r}")
    counts = comm.allgather(len(problems))
    for rank, count in enumerate(counts):
        if rank == comm.rank and problems:
            print(f"rank {rank}: " + "; ".join(problems), flush=True)
    if comm.rank == 0:
        print(f"python controller: {sum(counts)} problems on {comm.size} ranks", flush=True)


if __name__ == "__main__":
    main()
