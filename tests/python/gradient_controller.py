#!/usr/bin/env python3
"""tests/python: CONFIG run into DIR with a Python controller reimplementing the built-in
gradient law, u = -k_f grad phi(q) (apfsim.Run(controller=...)); the next test compares its
files with the executable's built-in law.
usage: mpirun -np 3 python gradient_controller.py CONFIG DIR OVERRIDES..."""
import sys

from mpi4py import MPI

import apfsim


def gradient_law(state):
    return -state.gain * state.gradient()


def main():
    comm = MPI.COMM_WORLD
    config, directory, overrides = sys.argv[1], sys.argv[2], sys.argv[3:]
    with apfsim.Run(config, overrides=overrides, comm=comm, output_dir=directory, overwrite=True, quiet=True,
                    controller=gradient_law) as run:
        run.step(run.last_step)
        owned, robots = run.owned_count, run.robot_count
    total = comm.allreduce(owned)
    if comm.rank == 0:
        print(f"gradient_controller: {total} of {robots} robots driven by the Python law on {comm.size} ranks",
              flush=True)


if __name__ == "__main__":
    main()
