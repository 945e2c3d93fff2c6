"""What the check scripts that launch apfsim themselves share (tests/models/check_models.py,
tests/space/check_space.py): the project root, Open MPI's environment as
tests/CMakeLists.txt sets it (root in containers, more ranks than cores), the counted
checks ("ok    WHAT" / "FAIL  WHAT: DETAIL", tallied in `tally`), one apfsim launch that is
itself a check of its exit status, a data file's rows, two runs' Robot*.dat compared."""
import filecmp
import os
import subprocess
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for _name, _value in (("OMPI_ALLOW_RUN_AS_ROOT", "1"), ("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1"),
                      ("OMPI_MCA_rmaps_base_oversubscribe", "1")):
    os.environ.setdefault(_name, _value)

tally = {"passed": 0, "failed": 0}


def check(what, ok, detail=""):
    if ok:
        tally["passed"] += 1
        print(f"ok    {what}")
    else:
        tally["failed"] += 1
        print(f"FAIL  {what}{': ' + detail if detail else ''}")
    return ok


def run(args, ranks, cfg, out, *sets, expect=0, quiet=True):
    """apfsim [-q] --overwrite -o OUT --set S... CFG on `ranks` ranks (0: without mpiexec),
    from the project root; the exit status checked against expect."""
    command = [args.mpiexec, args.np_flag, str(ranks)] if ranks else []
    command += [args.apfsim] + (["-q"] if quiet else []) + ["--overwrite", "-o", str(out)]
    for s in sets:
        command += ["--set", s]
    command.append(str(cfg))
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    check(f"{Path(cfg).name} {' '.join(sets)} on {ranks or 1} rank(s): exit {expect}",
          done.returncode == expect, f"exit {done.returncode}\n{done.stdout}\n{done.stderr}")
    return done


def rows(path):
    return np.loadtxt(path, comments="#", ndmin=2)


def same_files(a, b):
    """the Robot*.dat of directories a and b byte for byte (and a has some)"""
    names = sorted(p.name for p in Path(a).glob("Robot*.dat"))
    return len(names) > 0 and all(filecmp.cmp(Path(a) / n, Path(b) / n, shallow=False) for n in names)


def summary_line(name, mode):
    """the script's last line and its exit status"""
    print(f"{name} {mode}: {tally['passed']} passed, {tally['failed']} failed")
    return 1 if tally["failed"] else 0
