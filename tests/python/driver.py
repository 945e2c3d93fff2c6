#!/usr/bin/env python3
"""tests/python: what a driver of many runs takes from apfsim.Run (a sweep's members).
CONFIG (the antipodal swap with the safety filter) runs into DIR/files, stepped with a
callback: it is called once a step, in order, reads run.metrics at each step, and its true
return at step 100 ends run.step there; at the end, run.metrics' safety ledger
(safety_on, safety_filtered_stages, safety_saturated_stages, safety_infeasible_stages,
safety_min_h) and time_done must be summary.json's (safety, t_reached), end_reason its
"reason". The same run with no_files=True makes no directory DIR/none and ends with the
same metrics; a callback that raises ends the stepping and raises on every rank.
usage: mpirun -np N python driver.py CONFIG DIR"""
import json
import math
import pathlib
import sys

from mpi4py import MPI

import apfsim
from mpi_report import finish

STEPS = 400


def main():
    comm = MPI.COMM_WORLD
    config, directory = sys.argv[1], pathlib.Path(sys.argv[2])
    problems = []
    seen = []

    def after_step(step):
        seen.append((step, run.metrics["centroid_distance"]))
        return step == 100

    with apfsim.Run(config, [f"simulation.steps={STEPS}"], comm=comm, output_dir=directory / "files",
                    overwrite=True, quiet=True) as run:
        run.step(STEPS, callback=after_step)
        if run.step_index != 100 or [s for s, _ in seen] != list(range(1, 101)):
            problems.append(f"callback: stopped at {run.step_index}, saw {len(seen)} steps")
        run.step(STEPS, callback=after_step)
        if run.step_index != STEPS or [s for s, _ in seen] != list(range(1, STEPS + 1)):
            problems.append(f"callback: ended at {run.step_index}, saw {len(seen)} steps")
        with_files = run.metrics
        if seen[-1][1] != with_files["centroid_distance"]:
            problems.append("callback: the last step's metrics differ from the end's")
        run.finish()
        reason = run.end_reason
    whole = json.loads((directory / "files" / "summary.json").read_text())
    safety = whole["safety"]
    expected = {"safety_on": True, "safety_filtered_stages": safety["filtered_stages"],
                "safety_saturated_stages": safety["saturated_stages"],
                "safety_infeasible_stages": safety["infeasible_stages"], "safety_min_h": safety["min_h"],
                "time_done": whole["t_reached"]}
    for key, value in expected.items():
        if with_files[key] != value:
            problems.append(f"{key}: metrics {with_files[key]!r}, summary.json {value!r}")
    if safety["filtered_stages"] <= 0:
        problems.append("the filter changed no stage")
    if reason != whole["reason"] or reason != "completed":
        problems.append(f"end_reason {reason!r}, summary.json {whole['reason']!r}")

    with apfsim.Run(config, [f"simulation.steps={STEPS}"], comm=comm, output_dir=directory / "none",
                    overwrite=True, quiet=True, no_files=True) as run:
        run.step(STEPS)
        without = run.metrics
    comm.Barrier()
    if (directory / "none").exists():
        problems.append("no_files: the directory was made")
    for key, value in with_files.items():
        same = value == without[key] or (isinstance(value, float) and math.isnan(value) and math.isnan(without[key]))
        if not same:
            problems.append(f"no_files: {key} {without[key]!r}, with files {value!r}")

    def raises(step):
        if step == 7:
            raise ValueError("on purpose")
        return False

    with apfsim.Run(config, [f"simulation.steps={STEPS}"], comm=comm, quiet=True, no_files=True) as run:
        try:
            run.step(STEPS, callback=raises)
            problems.append("a raising callback: no exception")
        except ValueError:
            if run.step_index != 7:
                problems.append(f"a raising callback: stepping went on to {run.step_index}")
    finish(comm, problems, f"driver: {len(seen)} callbacks, filtered {with_files['safety_filtered_stages']} stages")


if __name__ == "__main__":
    main()
