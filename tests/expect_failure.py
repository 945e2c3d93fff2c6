#!/usr/bin/env python3
"""Runs a command that must fail: checks its exit status is non-zero (or exactly
--status), that its output matches every --expect regex, and optionally that a data
file it wrote before failing is a valid prefix of a run (--kept FILE --min-rows N)."""
import argparse
import re
import subprocess
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--expect", action="append", default=[], help="regex the output must match")
    parser.add_argument("--status", type=int, help="the exact exit status expected")
    parser.add_argument("--kept", help="a data file that must survive the failure")
    parser.add_argument("--min-rows", type=int, default=1, help="rows --kept must hold")
    parser.add_argument("--timeout", type=float, default=120)
    parser.add_argument("command", nargs=argparse.REMAINDER)
    args = parser.parse_args()
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=args.timeout)
    except subprocess.TimeoutExpired:
        print(f"FAIL: the command hung (no exit within {args.timeout} s): {' '.join(command)}")
        return 1
    output = done.stdout + done.stderr
    print(output, end="")
    failures = []
    if done.returncode == 0:
        failures.append("exit status 0, expected a failure")
    elif args.status is not None and done.returncode != args.status:
        failures.append(f"exit status {done.returncode}, expected {args.status}")
    for pattern in args.expect:
        if not re.search(pattern, output, re.MULTILINE):
            failures.append(f"output does not match {pattern!r}")
    if args.kept:
        try:
            rows = []
            with open(args.kept) as handle:
                for line in handle:
                    if line.startswith("#"):
                        continue
                    values = [float(v) for v in line.split()]
                    if len(values) != 5:
                        raise ValueError(f"a row of {len(values)} values: {line!r}")
                    rows.append(values)
            times = [r[0] for r in rows]
            if len(rows) < args.min_rows:
                failures.append(f"{args.kept}: {len(rows)} rows kept, expected at least {args.min_rows}")
            if any(b <= a for a, b in zip(times, times[1:])):
                failures.append(f"{args.kept}: times do not increase")
            if not all(all(abs(v) < float("inf") for v in r) for r in rows):
                failures.append(f"{args.kept}: non-finite values were written")
            print(f"{args.kept}: {len(rows)} valid rows kept, last t = {times[-1] if times else None}")
        except (OSError, ValueError) as error:
            failures.append(f"{args.kept}: {error}")
    for failure in failures:
        print("FAIL:", failure)
    print(f"expect_failure: {1 if not failures else 0} passed, {1 if failures else 0} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
