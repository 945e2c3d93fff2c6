#!/usr/bin/env python3
"""The test runner: runs a command and checks what the test claims.

    run_check.py [options] -- COMMAND [ARG ...]

Checks, all of which must hold (each failure is one "FAIL:" line; exit status 1):
  - the exit status is exactly --status (default 0; "any" when every rank's status is
    checked, see --ranks-dir). A sanitizer's own status (86
    AddressSanitizer / LeakSanitizer, 87 UndefinedBehaviorSanitizer, set in the test
    environment) is named as such;
  - no sanitizer report and, when --status is 0, no "error:" in the output;
  - every --expect REGEX matches stdout + stderr (--expect-stdout / --expect-stderr: that
    stream only), no --reject REGEX matches;
  - every --file PATH[:MIN_ROWS] exists after the run; a Robot*.dat file must hold at least
    MIN_ROWS valid rows (5 finite numbers, times increasing), any other file MIN_ROWS
    non-empty lines;
  - with --ranks-dir DIR --ranks N (the command runs tests/rank_record.sh, which records
    each rank's status and stderr in DIR): all N ranks recorded a status, each exactly
    --rank-status, and exactly one rank's stderr matches --one-rank-prints REGEX while the
    others print no "error"; the ranks' stderr is part of the output the regexes and the
    sanitizer check see.
With --log FILE, the output the checks see (stdout, then stderr, then the ranks' stderr)
is written to FILE after the run, whatever the verdict, for later checks of it (a summary
line another test reads).
Before the run, every --clean DIR is removed and created empty (a run that writes
nothing cannot pass on an earlier run's files), then every --mkdir DIR is created; so is
the test's own Open MPI session directory, OMPI_MCA_orte_tmpdir_base (tests/CMakeLists.txt),
of a killed run's leftovers.
A command still running after --timeout seconds is killed with its process group: a hang
fails the test (ctest's TIMEOUT is the outer guard).
"""
import argparse
import math
import os
import re
import shutil
import signal
import subprocess
import sys

SANITIZER_STATUS = {86: "AddressSanitizer or LeakSanitizer", 87: "UndefinedBehaviorSanitizer"}
SANITIZER_REPORT = re.compile(r"ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:|"
                              r"SUMMARY: (AddressSanitizer|UndefinedBehaviorSanitizer|LeakSanitizer)")


def read_rows(path):
    """valid data rows of a Robot*.dat file; raises ValueError naming the first bad line"""
    rows = []
    with open(path) as handle:
        for lineno, line in enumerate(handle, start=1):
            if line.startswith("#"):
                continue
            fields = line.split()
            if len(fields) != 5:
                raise ValueError(f"{path}:{lineno}: a row of {len(fields)} values, expected 5: {line!r}")
            values = [float(v) for v in fields]
            if not all(math.isfinite(v) for v in values):
                raise ValueError(f"{path}:{lineno}: a non-finite value: {line!r}")
            if rows and not values[0] > rows[-1][0]:
                raise ValueError(f"{path}:{lineno}: time {values[0]!r} after {rows[-1][0]!r}")
            rows.append(values)
    return rows


def check_file(spec, failures):
    path, _, count = spec.rpartition(":")
    if not path or not count.isdigit():
        path, count = spec, "1"
    minimum = int(count)
    if not os.path.isfile(path):
        failures.append(f"{path}: missing after the run")
        return
    try:
        if re.fullmatch(r"Robot.+\.dat", os.path.basename(path)):
            rows = read_rows(path)
            what = f"{len(rows)} valid rows" + (f", last t = {rows[-1][0]!r}" if rows else "")
            n = len(rows)
        else:
            with open(path) as handle:
                n = sum(1 for line in handle if line.strip())
            what = f"{n} non-empty lines"
    except (OSError, ValueError, UnicodeDecodeError) as error:
        failures.append(str(error))
        return
    print(f"run_check: {path}: {what}")
    if n < minimum:
        failures.append(f"{path}: {n} rows, expected at least {minimum}")


def check_ranks(args, failures):
    """checks the records of tests/rank_record.sh; returns every rank's stderr, joined"""
    statuses, printing, texts = {}, [], []
    for rank in range(args.ranks):
        base = os.path.join(args.ranks_dir, f"rank{rank}")
        try:
            with open(base + ".status") as handle:
                statuses[rank] = int(handle.read().strip())
            with open(base + ".stderr", errors="replace") as handle:
                stderr = handle.read()
            texts.append(stderr)
        except (OSError, ValueError) as error:
            failures.append(f"rank {rank}: no recorded exit status ({error}): it did not exit by itself")
            continue
        print(f"run_check: rank {rank}: exit status {statuses[rank]}, stderr {len(stderr)} bytes")
        sys.stdout.write("".join(f"    rank {rank}: {line}\n" for line in stderr.splitlines()))
        if args.rank_status is not None and statuses[rank] != args.rank_status:
            failures.append(f"rank {rank}: exit status {statuses[rank]}, expected {args.rank_status}")
        if args.one_rank_prints and re.search(args.one_rank_prints, stderr, re.MULTILINE):
            printing.append(rank)
        elif re.search(r"(?i)error", stderr):
            failures.append(f"rank {rank} printed an error that is not the expected one: {stderr.strip()[:300]!r}")
    extra = sorted(set(os.listdir(args.ranks_dir)) -
                   {f"rank{r}.{kind}" for r in range(args.ranks) for kind in ("status", "stderr", "stdout", "ended")})
    if extra:
        failures.append(f"{args.ranks_dir}: unexpected records {extra} (more ranks than {args.ranks}?)")
    if args.one_rank_prints and len(printing) != 1:
        failures.append(f"{len(printing)} ranks printed {args.one_rank_prints!r} (ranks {printing}), expected "
                        f"exactly one")
    elif printing:
        print(f"run_check: rank {printing[0]} alone printed the error")
    return "".join(texts)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--status", default="0",
                        help="the exact exit status expected (default 0); \"any\" with --ranks-dir only")
    parser.add_argument("--expect", action="append", default=[], help="regex stdout + stderr must match")
    parser.add_argument("--expect-stdout", action="append", default=[], help="regex stdout must match")
    parser.add_argument("--expect-stderr", action="append", default=[], help="regex stderr must match")
    parser.add_argument("--reject", action="append", default=[], help="regex stdout + stderr must not match")
    parser.add_argument("--file", action="append", default=[], metavar="PATH[:MIN_ROWS]",
                        help="a file that must exist after the run, with at least MIN_ROWS rows")
    parser.add_argument("--clean", action="append", default=[], metavar="DIR",
                        help="remove and recreate this directory empty before the run")
    parser.add_argument("--mkdir", action="append", default=[], metavar="DIR",
                        help="create this directory after the cleaning")
    parser.add_argument("--ranks-dir", help="where tests/rank_record.sh records each rank")
    parser.add_argument("--ranks", type=int, help="how many ranks must have recorded")
    parser.add_argument("--rank-status", type=int, help="the exact exit status of every rank")
    parser.add_argument("--one-rank-prints", help="regex exactly one rank's stderr matches")
    parser.add_argument("--log", metavar="FILE", help="write the output (stdout, stderr, the ranks' stderr) here")
    parser.add_argument("--timeout", type=float, default=280)
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command")
    if (args.ranks_dir is None) != (args.ranks is None):
        parser.error("--ranks-dir and --ranks go together")
    if args.status == "any":
        if args.ranks_dir is None or args.rank_status is None:
            parser.error("--status any needs --ranks-dir and --rank-status (every rank's status is checked)")
        args.status = None
    else:
        args.status = int(args.status)

    # LeakSanitizer's own tracer sometimes crashes at exit while MPI's threads run ("Tracer
    # caught signal 11 ... LeakSanitizer has encountered a fatal error": no leak check was
    # made). Such a run, and only such a run, is made once more; a leak report never is.
    session = os.environ.get("OMPI_MCA_orte_tmpdir_base")
    for attempt in (1, 2):
        for directory in args.clean + ([args.ranks_dir] if args.ranks_dir else []) + ([session] if session else []):
            shutil.rmtree(directory, ignore_errors=True)
            if os.path.exists(directory):
                print(f"run_check: FAIL: cannot remove {directory}")
                return 1
            os.makedirs(directory)
        for directory in args.mkdir:
            os.makedirs(directory, exist_ok=True)

        print("run_check: running " + " ".join(command), flush=True)
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                   errors="replace", start_new_session=True)
        failures = []
        try:
            stdout, stderr = process.communicate(timeout=args.timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            stdout, stderr = process.communicate()
            failures.append(f"the command hung: no exit within {args.timeout:g} s (killed)")
        tracer_crash = ("LeakSanitizer has encountered a fatal error" in stdout + stderr
                        and "detected memory leaks" not in stdout + stderr)
        if attempt == 1 and tracer_crash and not failures:
            sys.stdout.write(stdout + stderr)
            print("run_check: LeakSanitizer's tracer crashed (no leak check made): running once more", flush=True)
            continue
        break
    sys.stdout.write(stdout)
    sys.stdout.write(stderr)
    output = stdout + stderr
    if args.ranks_dir:
        # the ranks' own stderr counts as output: --expect, --reject, sanitizer reports
        output += check_ranks(args, failures)
    if args.log:
        try:
            os.makedirs(os.path.dirname(os.path.abspath(args.log)), exist_ok=True)
            with open(args.log, "w") as handle:
                handle.write(output)
        except OSError as error:
            failures.append(f"cannot write the log {args.log}: {error}")

    status = process.returncode
    if not failures and args.status is not None and status != args.status:
        meaning = SANITIZER_STATUS.get(status)
        failures.append(f"exit status {status}" + (f" ({meaning})" if meaning else "") +
                        f", expected {args.status}")
    report = SANITIZER_REPORT.search(output)
    if report:
        failures.append(f"a sanitizer report: {report.group(0)!r}")
    if args.status == 0:
        error = re.search(r"(?i)^.*\berror:.*$", output, re.MULTILINE)
        if error:
            failures.append(f"an error in the output of a run expected to succeed: {error.group(0)!r}")
    for stream, text, patterns in (("output", output, args.expect), ("stdout", stdout, args.expect_stdout),
                                   ("stderr", stderr, args.expect_stderr)):
        for pattern in patterns:
            if not re.search(pattern, text, re.MULTILINE):
                failures.append(f"{stream} does not match {pattern!r}")
    for pattern in args.reject:
        found = re.search(pattern, output, re.MULTILINE)
        if found:
            failures.append(f"output matches {pattern!r}: {found.group(0)!r}")
    for spec in args.file:
        check_file(spec, failures)

    for failure in failures:
        print("run_check: FAIL:", failure)
    print(f"run_check: {'FAILED' if failures else 'passed'} ({len(failures)} problems)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
