#!/usr/bin/env python3
"""Runs one apfsim command for a reference test, from an empty output directory.

    run_case.py --clean DIR [--status N] [--expect REGEX ...] [--log FILE] [--timeout S] -- COMMAND...

Removes DIR first (so a run that writes nothing cannot be compared with an older run's
files), runs COMMAND, prints its output and writes it to FILE (for checks of apfsim's
summary), and passes only if the exit status is exactly N (default 0) and the output
matches every --expect regex. A hang (no exit within --timeout s) fails.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clean", required=True, help="output directory, removed before the run")
    ap.add_argument("--status", type=int, default=0, help="the exact exit status expected")
    ap.add_argument("--expect", action="append", default=[], help="regex the output must match")
    ap.add_argument("--log", help="write the command's output (stdout, then stderr) here")
    ap.add_argument("--timeout", type=float, default=240)
    ap.add_argument("command", nargs=argparse.REMAINDER)
    a = ap.parse_args()
    command = a.command[1:] if a.command[:1] == ["--"] else a.command
    if not command:
        ap.error("no COMMAND")
    shutil.rmtree(a.clean, ignore_errors=True)
    if os.path.exists(a.clean):
        print(f"FAIL: cannot remove {a.clean}")
        return 1
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=a.timeout)
    except subprocess.TimeoutExpired:
        print(f"FAIL: the command hung (no exit within {a.timeout} s): {' '.join(command)}")
        return 1
    output = done.stdout + done.stderr
    print(output, end="")
    if a.log:
        os.makedirs(os.path.dirname(os.path.abspath(a.log)), exist_ok=True)
        with open(a.log, "w") as fh:
            fh.write(output)
    failures = []
    if done.returncode != a.status:
        failures.append(f"exit status {done.returncode}, expected {a.status}")
    for pattern in a.expect:
        if not re.search(pattern, output, re.MULTILINE):
            failures.append(f"output does not match {pattern!r}")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
