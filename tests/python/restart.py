#!/usr/bin/env python3
"""tests/python: a restart from Python. CONFIG (steps cut to 2000) runs whole into DIR/whole;
another run into DIR/first writes a checkpoint at step 300 and is abandoned at step 420 (its
files then hold rows past the checkpoint); apfsim.Run(restart=DIR/first/checkpoint.bin) on
every rank of COMM_WORLD, with the checkpoint's own configuration, continues it in pieces to
the end. Every data file of DIR/first must then equal DIR/whole's byte for byte (run.cfg
names its own directory), summary.json's figures too but for those of the run's own piece
(START_ONLY: its start step, configuration path, timings, RHS count, directory), and the
restart must have begun at step 300.
usage: mpirun -np N python restart.py CONFIG DIR"""
import filecmp
import json
import pathlib
import sys

from mpi4py import MPI

import apfsim

START_ONLY = {"config", "start_step", "wall_seconds", "steps_per_second", "us_per_robot_step",
              "robot_stages_per_second", "rhs_evaluations", "timers", "integrator_stats", "output"}


def main():
    comm = MPI.COMM_WORLD
    config, directory = sys.argv[1], pathlib.Path(sys.argv[2])
    overrides = ["simulation.steps=2000", "simulation.t_end=1"]
    with apfsim.Run(config, overrides, comm=comm, output_dir=directory / "whole", overwrite=True, quiet=True) as run:
        run.step(run.last_step)
    with apfsim.Run(config, overrides, comm=comm, output_dir=directory / "first", overwrite=True, quiet=True) as run:
        run.step(300)
        run.write_checkpoint()
        run.step(120)
    problems = []
    with apfsim.Run(restart=directory / "first" / "checkpoint.bin", comm=comm, quiet=True) as run:
        if run.step_index != 300:
            problems.append(f"the restart began at step {run.step_index}, not 300")
        while run.step_index < run.last_step:
            run.step(333)
        run.finish()
    comm.Barrier()
    if comm.rank == 0:
        skip = {"checkpoint.bin", "run.cfg", "summary.json"}
        whole = sorted(p.name for p in (directory / "whole").iterdir() if p.name not in skip)
        first = sorted(p.name for p in (directory / "first").iterdir() if p.name not in skip)
        if whole != first:
            problems.append(f"files {first} after the restart, {whole} in the whole run")
        same = [n for n in whole if filecmp.cmp(directory / "whole" / n, directory / "first" / n, shallow=False)]
        problems += [f"{n} differs from the whole run's" for n in whole if n not in same]
        a, b = (json.loads((directory / d / "summary.json").read_text()) for d in ("whole", "first"))
        problems += [f"summary.json {k}: {b.get(k)!r} after the restart, {a[k]!r} whole"
                     for k in a if k not in START_ONLY and a[k] != b.get(k)]
        if b.get("start_step") != 300 or a.get("steps_done") != 2000:
            problems.append(f"summary.json start_step {b.get('start_step')}, steps_done {a.get('steps_done')}")
        print(f"restart: {len(same)} of {len(whole)} files identical to the whole run's, {len(problems)} problems")
        for p in problems:
            print("FAIL:", p)
    sys.exit(1 if comm.bcast(len(problems) if comm.rank == 0 else None) else 0)


if __name__ == "__main__":
    main()
