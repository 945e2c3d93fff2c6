#!/usr/bin/env python3
"""tests/python: `with apfsim.Run(...) as run:` destroys the run when the block ends, normally
or by an exception: the run is closed (a further step raises apfsim.Error ERR_STATE), its end
is settled (summary.json records the steps made), and a checkpoint written inside is there.
usage: mpirun -np 3 python context.py CONFIG DIR"""
import json
import pathlib
import sys

from mpi4py import MPI

import apfsim


def summary(directory):
    path = pathlib.Path(directory) / "summary.json"
    return json.loads(path.read_text()) if path.is_file() else {"steps_done": None, "status": "no summary.json"}


def main():
    comm = MPI.COMM_WORLD
    config, directory = sys.argv[1], pathlib.Path(sys.argv[2])
    problems = []
    with apfsim.Run(config, comm=comm, output_dir=directory / "normal", overwrite=True, quiet=True) as run:
        run.step(300)
        run.write_checkpoint()
        run.step(200)
    if not run.closed:
        problems.append("the run is open after the with block")
    try:
        run.step(1)
        problems.append("a step after the with block did not raise")
    except apfsim.Error as error:
        if error.code != apfsim.ERR_STATE:
            problems.append(f"a step after the with block raised {error.name}")

    class Interrupt(Exception):
        pass
    try:
        with apfsim.Run(config, comm=comm, output_dir=directory / "raised", overwrite=True, quiet=True) as raised:
            raised.step(120)
            raise Interrupt()
    except Interrupt:
        pass
    if not raised.closed:
        problems.append("the run is open after an exception left the with block")
    comm.Barrier()  # every rank's close is done before rank 0 reads the files
    if comm.rank == 0:
        for name, steps in (("normal", 500), ("raised", 120)):
            record = summary(directory / name)
            if record["steps_done"] != steps or record["status"] != "completed":
                problems.append(f"{name}: summary.json has steps_done {record['steps_done']}, "
                                f"status {record['status']}; expected {steps}, completed")
        if not (directory / "normal" / "checkpoint.bin").is_file():
            problems.append("no checkpoint.bin from write_checkpoint")
    everyone = comm.gather(problems, root=0)
    if comm.rank == 0:
        print(f"context manager: {sum(len(p) for p in everyone)} problems on {comm.size} ranks")
        for rank, rank_problems in enumerate(everyone):
            for problem in rank_problems:
                print(f"FAIL: rank {rank}: {problem}")
        return 1 if any(everyone) else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
