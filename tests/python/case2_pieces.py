#!/usr/bin/env python3
"""tests/python: case 2 through the Python package on the job's ranks (mpi4py), stepped in
pieces of several sizes and by time. At the end of each piece the owned robots' states read
through run.positions / run.velocities (no-copy views) are kept; after the run, rank 0
parses the Robot*.dat files independently (the header's "index I of N", row k = step k,
%.17g: exact doubles) and compares every kept state with its row.
usage: mpirun -np 3 python case2_pieces.py CONFIG DIR"""
import pathlib
import re
import sys

import numpy as np
from mpi4py import MPI

import apfsim


def robot_rows(directory):
    """{global index: array of rows t x vx y vy}, parsed from the Robot*.dat files"""
    rows = {}
    for path in sorted(pathlib.Path(directory).glob("Robot*.dat")):
        text = path.read_text()
        index = int(re.search(r"^# robot: .* \(index (\d+) of \d+\)$", text, re.M).group(1))
        rows[index] = np.array([[float(v) for v in line.split()] for line in text.splitlines()
                                if line and not line.startswith("#")])
    return rows


def main():
    comm = MPI.COMM_WORLD
    config, directory = sys.argv[1], sys.argv[2]
    failures = []
    kept = []  # (step, time, indices, positions, velocities)
    with apfsim.Run(config, comm=comm, output_dir=directory, overwrite=True, quiet=True) as run:
        views = run.positions, run.velocities
        if views[0].flags.writeable or views[1].flags.writeable or not np.shares_memory(views[0], run.states):
            failures.append("positions/velocities are not read-only views of the run's states")
        pieces = [("step", 1), ("step", 999), ("time", 2.0), ("step", 3001), ("time", 5.25), ("step", 7)]
        while run.step_index < run.last_step:
            kind, amount = pieces.pop(0) if pieces else ("step", 2500)
            run.step(amount) if kind == "step" else run.step_to_time(amount)
            kept.append((run.step_index, run.time, run.global_indices, run.positions.copy(),
                         run.velocities.copy()))
            if run.metrics["step"] != run.step_index:
                failures.append(f"metrics step {run.metrics['step']} at step {run.step_index}")
        run.finish()
    everything = comm.gather((kept, failures), root=0)
    if comm.rank != 0:
        return 0
    rows = robot_rows(directory)
    compared = 0
    for rank, (rank_kept, rank_failures) in enumerate(everything):
        failures += [f"rank {rank}: {f}" for f in rank_failures]
        for step, time, indices, positions, velocities in rank_kept:
            for k, index in enumerate(indices):
                row = rows[int(index)][step]
                if abs(row[0] - time) > 1e-12:
                    failures.append(f"robot {index} step {step}: row time {row[0]!r}, run.time {time!r}")
                state = np.array([positions[k, 0], velocities[k, 0], positions[k, 1], velocities[k, 1]])
                if not np.array_equal(state, row[1:]):
                    failures.append(f"robot {index} step {step}: read {state}, file row {row[1:]}")
                compared += 1
    owned = sorted(int(i) for rank_kept, _ in everything for i in rank_kept[0][2])
    if owned != sorted(rows):  # each robot owned by exactly one rank
        failures.append(f"global indices over the ranks {owned}, files {sorted(rows)}")
    steps = sorted({step for step, *_ in everything[0][0]})
    print(f"{compared} robot states compared at steps {steps}, {len(failures)} failures")
    for failure in failures[:20]:
        print("FAIL:", failure)
    return 1 if failures or not compared else 0


if __name__ == "__main__":
    sys.exit(main())
