#!/usr/bin/env python3
"""tests/python: a bad configuration, as a file and as text, raises apfsim.Error on every
rank (code ERR_CONFIG, the text naming file, line and key), and the job goes on: the ranks
then agree over MPI (an allgather that would hang if a rank were stuck in the open) and a
good run opens after the failures.
usage: mpirun -np 3 python bad_config.py BAD_CFG GOOD_CFG DIR"""
import re
import sys

from mpi4py import MPI

import apfsim

TEXT = """simulation: { t_end = 1.0; steps = 10; };
potential: { type = "navigation"; target = [2.5, 2.5]; kappa = 1.6;
             workspace = { center = [0.0, 0.0]; radius = 5.2; }; obstacles = ( ); };
control: { law = "normalized"; gain = -5.0; damping = 3.0; };
robots = ( { name = "A"; position = [-2.0, -4.0]; } );
"""


def expect_error(what, expected, open_run):
    """None if open_run raised apfsim.Error ERR_CONFIG whose text matches expected, else why not"""
    try:
        open_run().close()
    except apfsim.Error as error:
        if error.code != apfsim.ERR_CONFIG or not re.search(expected, error.text, re.M):
            return f"{what}: {error.name} {error.text!r} does not match {expected!r}"
        return None
    return f"{what}: no apfsim.Error raised"


def main():
    comm = MPI.COMM_WORLD
    bad, good, directory = sys.argv[1:4]
    problems = [expect_error("file", r"^apfsim: error: " + re.escape(bad) + r":2: simulation\.steps: expected",
                             lambda: apfsim.Run(bad, comm=comm, quiet=True)),
                expect_error("text", r"^apfsim: error: inline\.cfg:4: control\.gain: expected",
                             lambda: apfsim.Run(TEXT, comm=comm, quiet=True, source_name="inline.cfg")),
                expect_error("override", r"simulation\.steps",
                             lambda: apfsim.Run(good, overrides=["simulation.steps=0"], comm=comm, quiet=True))]
    problems = [p for p in problems if p]
    with apfsim.Run(good, comm=comm, output_dir=directory, overwrite=True,
                    quiet=True) as run:
        run.step(40)
        reached = run.step_index
    if reached != 40:
        problems.append(f"the good run after the failures reached step {reached}")
    everyone = comm.allgather(problems)
    if comm.rank == 0:
        clean = sum(1 for p in everyone if not p)
        print(f"{clean} of {comm.size} ranks raised apfsim.Error with file:line: key for each bad input")
        for rank, rank_problems in enumerate(everyone):
            for problem in rank_problems:
                print(f"FAIL: rank {rank}: {problem}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
