#!/usr/bin/env python3
"""The overwrite rule (docs/output.md): --overwrite replaces an earlier run's files and
nothing else; an empty directory, or one with other files only, takes a run; --check
into an earlier run's directory is fine (it writes nothing).

    overwrite.py APFSIM MPIRUN_PREFIX... -- WORKDIR

Prints one line per check, then "overwrite: N checks, 0 failed".
"""
import os
import shutil
import subprocess
import sys


def main():
    args = sys.argv[1:]
    split = args.index("--")
    apfsim, mpirun, work = args[0], args[1:split], args[split + 1]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    failed, checks = 0, 0

    def check(what, ok):
        nonlocal failed, checks
        checks += 1
        failed += not ok
        print(f"overwrite: {'ok' if ok else 'FAIL'}: {what}")

    def run(ranks, config, directory, *extra):
        command = [*mpirun, str(ranks), apfsim, "-q", config, "--set", "simulation.t_end=0.05",
                   "--set", "simulation.steps=100", "-o", directory, *extra]
        done = subprocess.run(command, capture_output=True, text=True, timeout=120)
        return done.returncode, done.stdout + done.stderr

    run_dir = os.path.join(work, "run")
    status, _ = run(2, "tests/configs/five_robots.cfg", run_dir)
    check("a 6-robot run into a new directory: status 0", status == 0)
    check("it wrote RobotD.dat", os.path.isfile(os.path.join(run_dir, "RobotD.dat")))
    with open(os.path.join(run_dir, "notes.txt"), "w") as handle:
        handle.write("mine\n")
    before = sorted(os.listdir(run_dir))
    status, output = run(3, "configs/case2_navigation.cfg", run_dir)
    check("a 3-robot run into it without --overwrite: status 1", status == 1)
    check("refused naming --overwrite", "holds an earlier run (run.cfg, 6 Robot*.dat); pass --overwrite" in output)
    check("nothing changed in the directory", sorted(os.listdir(run_dir)) == before)
    status, _ = run(3, "configs/case2_navigation.cfg", run_dir, "--overwrite")
    check("the same with --overwrite: status 0", status == 0)
    names = set(os.listdir(run_dir))
    check("RobotD.dat, RobotE.dat, RobotF.dat of the earlier run are gone",
          not names & {"RobotD.dat", "RobotE.dat", "RobotF.dat"})
    check("RobotA.dat is the new run's (index 0 of 3)",
          "index 0 of 3" in open(os.path.join(run_dir, "RobotA.dat")).read())
    check("notes.txt (not a run's file) stays", open(os.path.join(run_dir, "notes.txt")).read() == "mine\n")
    done = subprocess.run([apfsim, "--check", "configs/case2_navigation.cfg", "-o", run_dir],
                          capture_output=True, text=True, timeout=60)
    check("--check into a directory holding a run: status 0", done.returncode == 0)

    empty = os.path.join(work, "empty")
    os.makedirs(empty)
    status, _ = run(1, "configs/case2_navigation.cfg", empty)
    check("an empty existing directory takes a run", status == 0)
    other = os.path.join(work, "other")
    os.makedirs(os.path.join(other, "RobotZ.dat"))  # a directory of a run file's name is no run
    for name in ("notes.txt", "run.cfg.orig", "Robot.dat"):
        with open(os.path.join(other, name), "w") as handle:
            handle.write("x\n")
    status, _ = run(1, "configs/case2_navigation.cfg", other)
    check("a directory holding other files only takes a run", status == 0)
    check("and keeps them", all(os.path.exists(os.path.join(other, n))
                                for n in ("notes.txt", "run.cfg.orig", "Robot.dat", "RobotZ.dat")))
    print(f"overwrite: {checks} checks, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
