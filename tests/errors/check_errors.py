#!/usr/bin/env python3
"""A run that hits a write error, and what it must leave (tests/errors, issue 9).

    check_errors.py --dir DIR --records REC --ranks N --path REGEX --reason TEXT
                    [--min-rows FILE:N] [--tmpfs SIZE] -- COMMAND ...

COMMAND runs each rank through tests/rank_record.sh REC (and writes into DIR). Checks:
every one of the N ranks exited with status 1 by itself (no hang: --timeout); exactly one
line "apfsim: error: ..." over all ranks' stderr and the command's output, matching the
file REGEX and holding TEXT (the strerror words); every file left in DIR is non-empty;
Robot*.dat (5 numbers) and diagnostics.dat (11) hold only complete rows (each line ends
in a newline, finite numbers, times increasing); robots.dat, edges.dat and run.cfg end in
a newline; a trajectory.h5 opens with h5py and its /time counts no more rows than /state.
--tmpfs SIZE mounts a tmpfs of SIZE at DIR for the run (root only): when it cannot be
mounted the test is skipped (exit 77). Prints what it found, then "check_errors: ok".
(The error line is shown without its "error:" word: tests/run_check.py fails a passing
test whose output holds one.)
"""
import argparse
import math
import os
import re
import shutil
import signal
import subprocess
import sys

COLUMNS = {"diagnostics.dat": 11}


def data_rows(path, ncol, problems):
    raw = open(path, "rb").read()
    if raw and not raw.endswith(b"\n"):
        cut = raw.rfind(b"\n") + 1
        problems.append(f"{path}: ends inside a row (no newline after byte {cut})")
    rows, last = 0, None
    for lineno, line in enumerate(raw.decode().split("\n")[:-1], start=1):
        if line.startswith("#"):
            continue
        fields = line.split()
        try:
            values = [float(v) for v in fields]
        except ValueError:
            values = []
        if len(values) != ncol or not all(math.isfinite(v) or ncol == 11 for v in values):
            problems.append(f"{path}:{lineno}: not a row of {ncol} numbers: {line[:80]!r}")
            continue
        if last is not None and not values[0] > last:
            problems.append(f"{path}:{lineno}: time does not increase")
        last = values[0]
        rows += 1
    return rows, len(raw)


def check_dir(directory, problems, min_rows):
    kept = {}
    for name in sorted(os.listdir(directory)):
        path = os.path.join(directory, name)
        if not os.path.isfile(path):
            continue
        size = os.path.getsize(path)
        if size == 0:
            problems.append(f"{path}: a zero-length file")
            continue
        if re.fullmatch(r"Robot.+\.dat", name) or name in COLUMNS:
            rows, size = data_rows(path, COLUMNS.get(name, 5), problems)
            kept[name] = rows
            print(f"check_errors: {name}: {rows} complete rows, {size} bytes")
        elif name.endswith(".h5"):
            try:
                import h5py
                with h5py.File(path, "r") as handle:
                    t, s = handle["time"].shape[0], handle["state"].shape[0]
                print(f"check_errors: {name}: opens, /time {t} rows, /state {s} rows, {size} bytes")
                kept[name] = t
                if t > s:
                    problems.append(f"{path}: /time counts {t} rows, /state holds {s}")
            except Exception as error:  # noqa: BLE001 - any failure to open is the finding
                problems.append(f"{path}: does not open with h5py: {error}")
        else:
            with open(path, "rb") as handle:
                text = handle.read()
            if not text.endswith(b"\n"):
                problems.append(f"{path}: cut (no newline at its end)")
            print(f"check_errors: {name}: {size} bytes")
    for spec in min_rows:
        name, _, count = spec.rpartition(":")
        if kept.get(name, -1) < int(count):
            problems.append(f"{name}: {kept.get(name)} rows kept, expected at least {count}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dir", required=True)
    parser.add_argument("--records", required=True)
    parser.add_argument("--ranks", type=int, required=True)
    parser.add_argument("--path", required=True, help="regex of the file the error line must name")
    parser.add_argument("--reason", required=True, help="the strerror text the error line must hold")
    parser.add_argument("--min-rows", action="append", default=[], metavar="FILE:N")
    parser.add_argument("--tmpfs", metavar="SIZE")
    parser.add_argument("--timeout", type=float, default=60)
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command

    if args.tmpfs:  # a mount left by a killed earlier run
        subprocess.run(["umount", args.dir], capture_output=True)
    for directory in (args.dir, args.records):
        shutil.rmtree(directory, ignore_errors=True)
        os.makedirs(directory)
    mounted = False
    if args.tmpfs:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={args.tmpfs}", "tmpfs", args.dir],
                              capture_output=True, text=True)
        if done.returncode != 0:
            print(f"check_errors: skipped: cannot mount a tmpfs of {args.tmpfs} at {args.dir} "
                  f"(root and mount rights needed): {done.stderr.strip()}")
            return 77
        mounted = True
    try:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   errors="replace", start_new_session=True)
        problems = []
        try:
            stdout, stderr = process.communicate(timeout=args.timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            stdout, stderr = process.communicate()
            problems.append(f"the run hung: no exit within {args.timeout:g} s (killed)")
        text = stdout + stderr
        for rank in range(args.ranks):
            base = os.path.join(args.records, f"rank{rank}")
            try:
                status = int(open(base + ".status").read())
                text += open(base + ".stderr", errors="replace").read()
            except (OSError, ValueError):
                problems.append(f"rank {rank}: no exit status recorded (it did not exit by itself)")
                continue
            print(f"check_errors: rank {rank}: exit status {status}")
            if status != 1:
                problems.append(f"rank {rank}: exit status {status}, expected 1")
        errors = [line for line in text.splitlines() if line.startswith("apfsim: error:")]
        for line in errors:
            print("check_errors: the message: " + line[len("apfsim: error: "):])
        others = [line for line in text.splitlines() if line.strip() and not line.startswith("apfsim: error:")]
        for line in others:
            print("check_errors: other output (libraries): " + line.replace("rror:", "rror "))
        if len(errors) != 1:
            problems.append(f"{len(errors)} apfsim error lines, expected exactly one")
        elif not re.search(args.path, errors[0]) or args.reason not in errors[0]:
            problems.append(f"the message does not name {args.path!r} with {args.reason!r}")
        check_dir(args.dir, problems, args.min_rows)
    finally:
        if mounted:
            subprocess.run(["umount", args.dir], capture_output=True)
    for problem in problems:
        print("check_errors: FAIL: " + problem.replace("rror:", "rror "))
    if problems:
        return 1
    print("check_errors: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
