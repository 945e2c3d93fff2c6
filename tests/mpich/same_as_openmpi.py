#!/usr/bin/env python3
"""The MPICH build writes the Open MPI build's files, byte for byte (issue 15).

    same_as_openmpi.py --mpich "LAUNCHER -n" APFSIM --openmpi "LAUNCHER -n" APFSIM
                       --ranks P --out DIR -- ARG...

runs apfsim ARG... -o DIR/run on P ranks with each binary under its own launcher (one after
the other, into the same directory, which trajectory.h5 names; then moved to DIR/mpich and
DIR/openmpi), then
compares every data file of the two output directories with cmp's rule (Robot*.dat,
robots.dat, edges.dat, diagnostics.dat, trajectory.h5; run.cfg and summary.json name the
binary and the times). Fails on a run's non-zero status, on a file one side lacks, on a
difference (the first differing byte is named), and when there are no data files or a
Robot*.dat has no rows. Prints "same_as_openmpi: N files identical" on success."""
import argparse
import os
import pathlib
import shlex
import shutil
import subprocess
import sys

DATA = ("Robot*.dat", "robots.dat", "edges.dat", "diagnostics.dat", "trajectory.h5")


def run(name, launcher, apfsim, ranks, args, out):
    """apfsim into out/../run, then renamed to out"""
    work = out.parent / "run"
    shutil.rmtree(work, ignore_errors=True)
    shutil.rmtree(out, ignore_errors=True)
    command = shlex.split(launcher) + [str(ranks), apfsim, "-q", *args, "-o", str(work)]
    if not os.access(apfsim, os.X_OK):
        print(f"FAIL: {name}: no program {apfsim} (the {name} build must be built first)")
        return False
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        print(f"FAIL: {name}: {shlex.join(command)} exited {done.returncode}:\n{done.stderr}")
        return False
    work.rename(out)
    return True


def first_difference(a: bytes, b: bytes) -> int:
    for i, (x, y) in enumerate(zip(a, b)):
        if x != y:
            return i
    return min(len(a), len(b))


def compare(mpich: pathlib.Path, openmpi: pathlib.Path) -> int:
    names = sorted({p.name for pattern in DATA for d in (mpich, openmpi) for p in d.glob(pattern)})
    failures = 0
    for name in names:
        a, b = mpich / name, openmpi / name
        if not (a.exists() and b.exists()):
            print(f"FAIL: {name} only in {a.parent if a.exists() else b.parent}")
            failures += 1
            continue
        da, db = a.read_bytes(), b.read_bytes()
        if da != db:
            print(f"FAIL: {name} differs at byte {first_difference(da, db)} "
                  f"({len(da)} bytes with MPICH, {len(db)} with Open MPI)")
            failures += 1
        elif name.startswith("Robot") and not any(line and not line.startswith(b"#") for line in da.splitlines()):
            print(f"FAIL: {a}: no data rows")
            failures += 1
    if not names:
        print(f"FAIL: no data files in {mpich} or {openmpi}")
        failures += 1
    return 0 if failures else len(names)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--mpich", nargs=2, metavar=("LAUNCHER", "APFSIM"), required=True)
    parser.add_argument("--openmpi", nargs=2, metavar=("LAUNCHER", "APFSIM"), required=True)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("args", nargs="+", help="apfsim's arguments (after --)")
    args = parser.parse_args()
    dirs = {"MPICH": args.out / "mpich", "Open MPI": args.out / "openmpi"}
    ok = all([run(name, *pair, args.ranks, args.args, dirs[name])
              for name, pair in (("MPICH", args.mpich), ("Open MPI", args.openmpi))])
    if not ok:
        return 1
    identical = compare(dirs["MPICH"], dirs["Open MPI"])
    if not identical:
        return 1
    print(f"same_as_openmpi: {identical} files identical")
    return 0


if __name__ == "__main__":
    sys.exit(main())
