#!/usr/bin/env python3
"""tests/python: a 10^4-robot swarm (tests/configs/swarm_10k.cfg) through apfsim.Run on
every rank of COMM_WORLD, stepped in pieces of 7 steps into DIR; at the end each rank's
run.positions / run.velocities (its owned robots, global index order) must equal the last
row of DIR/trajectory.h5 at run.global_indices, and the owned sets of the ranks must
partition 0 .. N-1. (The test after this one compares DIR's files with the executable's.)
usage: mpirun -np N python swarm.py CONFIG DIR"""
import sys

import h5py
import numpy as np
from mpi4py import MPI

import apfsim


def main():
    comm = MPI.COMM_WORLD
    config, directory = sys.argv[1], sys.argv[2]
    with apfsim.Run(config, comm=comm, output_dir=directory, overwrite=True, quiet=True) as run:
        while run.step_index < run.last_step:
            run.step(7)
        indices = run.global_indices
        states = run.states.copy()
        n = run.robot_count
        run.finish()
    comm.Barrier()
    with h5py.File(f"{directory}/trajectory.h5", "r") as f:
        last = f["/state"][-1]  # robots x (x, vx, y, vy)
    expected = last[indices][:, [0, 2, 1, 3]]  # as the run holds them: x, y, vx, vy
    problems = 0 if np.array_equal(states, expected) else 1
    every = np.sort(np.concatenate(comm.allgather(indices)))
    partition = np.array_equal(every, np.arange(n))
    problems = comm.allreduce(problems)
    if comm.rank == 0:
        print(f"library: {apfsim.library_path}")
        print(f"swarm: {n} robots on {comm.size} ranks, owned sets a partition: {partition}, "
              f"{problems} ranks whose final states differ from trajectory.h5")
    sys.exit(0 if problems == 0 and partition else 1)


if __name__ == "__main__":
    main()
