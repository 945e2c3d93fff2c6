#!/usr/bin/env python3
"""tests/python: the contact figures through run.metrics and run.outcome. CONFIG (the
antipodal swap: 8 bodies meeting in the middle, contact "count"; robot 0's goal moved up
by 1, so the goals' centroid is not potential.target) runs into DIR/count: run.metrics'
robot_contacts, min_robot_separation and centroid_distance at the end must be
summary.json's robot_contact.contacts, min_separation.min and centroid_distance (the file
is written from the same figures, 17 digits), with contacts > 0 and the separation < 0;
outcome "running", then "completed".
The same with --set simulation.contact="stop" into DIR/stop: a step raises apfsim.Error
ERR_RUN, outcome "ended", and after finish "robot_collision" on every rank.
usage: mpirun -np N python contact_metrics.py CONFIG DIR"""
import json
import pathlib
import sys

from mpi4py import MPI

import apfsim
from mpi_report import finish


def main():
    comm = MPI.COMM_WORLD
    config, directory = sys.argv[1], pathlib.Path(sys.argv[2])
    problems = []
    with apfsim.Run(config, ["robots[0].target=[-4.0, 1.0]"], comm=comm, output_dir=directory / "count",
                    overwrite=True, quiet=True) as run:
        while run.step_index < run.last_step:
            run.step(250)
        metrics = run.metrics
        if run.outcome != "running":
            problems.append(f"outcome {run.outcome!r} before finish")
        run.finish()
        if run.outcome != "completed":
            problems.append(f"outcome {run.outcome!r} after finish")
    whole = json.loads((directory / "count" / "summary.json").read_text())
    summary = whole["robot_contact"]
    if metrics["centroid_distance"] != whole["centroid_distance"]:
        problems.append(f"centroid_distance {metrics['centroid_distance']!r}, summary.json {whole['centroid_distance']!r}")
    if metrics["robot_contacts"] != summary["contacts"] or metrics["robot_contacts"] <= 0:
        problems.append(f"robot_contacts {metrics['robot_contacts']}, summary.json {summary['contacts']}")
    if metrics["min_robot_separation"] != summary["min_separation"]["min"] or metrics["min_robot_separation"] >= 0:
        problems.append(f"min_robot_separation {metrics['min_robot_separation']!r}, "
                        f"summary.json {summary['min_separation']['min']!r}")
    with apfsim.Run(config, ['simulation.contact="stop"'], comm=comm, output_dir=directory / "stop", overwrite=True,
                    quiet=True) as run:
        try:
            run.step(run.last_step)
            problems.append("contact stop: the steps did not raise")
        except apfsim.Error as error:
            if error.code != apfsim.ERR_RUN:
                problems.append(f"contact stop raised {error.name}")
        if run.outcome != "ended":
            problems.append(f"contact stop: outcome {run.outcome!r} before finish")
        try:
            run.finish()
        except apfsim.Error:
            pass
        if run.outcome != "robot_collision":
            problems.append(f"contact stop: outcome {run.outcome!r} after finish")
    finish(comm, problems, f"contact metrics: {metrics['robot_contacts']} contacts, "
                           f"separation {metrics['min_robot_separation']:.6g}")


if __name__ == "__main__":
    main()
