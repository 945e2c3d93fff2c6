#!/usr/bin/env python3
"""Tests that run at once share no directory: each has its Open MPI session directory and
its output directories.

    private_sessions.py CTEST BUILD_DIR SCRIPTS_DIR

Concurrent jobs in one /tmp/ompi.<host>.<uid> race (open-mpi/ompi#8510: one ending
removes the directory another starting creates its own below, "orte_session_dir failed"),
and two tests emptying one output directory (tests/run_check.py empties every -o DIR)
race for it. Checks, from `ctest --show-only=json-v1` of BUILD_DIR, that every test's
environment sets OMPI_MCA_orte_tmpdir_base exactly once, each test to a directory of its
own (a test's own launches run one after another), that no two tests write to one -o
directory, and that every shell script in SCRIPTS_DIR that starts mpiexec or mpirun sets
OMPI_MCA_orte_tmpdir_base. Prints one "FAIL:" line per problem.
"""
import json
import pathlib
import re
import subprocess
import sys

VARIABLE = "OMPI_MCA_orte_tmpdir_base"


def environment(test):
    for prop in test.get("properties", []):
        if prop["name"] == "ENVIRONMENT":
            return prop["value"]
    return []


def main():
    ctest, build, scripts = sys.argv[1:4]
    listing = subprocess.run([ctest, "--show-only=json-v1", "--test-dir", build], capture_output=True, text=True,
                             check=True)
    tests = json.loads(listing.stdout)["tests"]
    failures, owner, writer = [], {}, {}
    for test in tests:
        values = [entry.split("=", 1)[1] for entry in environment(test) if entry.startswith(VARIABLE + "=")]
        if len(values) != 1:
            failures.append(f"test {test['name']}: {len(values)} {VARIABLE} in its environment, expected 1")
            continue
        if values[0] in owner:
            failures.append(f"tests {owner[values[0]]} and {test['name']} share the session directory {values[0]}")
        owner[values[0]] = test["name"]
        command = test.get("command", [])
        for flag, directory in zip(command, command[1:]):
            if flag in ("-o", "--output"):
                if directory in writer:
                    failures.append(f"tests {writer[directory]} and {test['name']} both write to {directory}")
                writer[directory] = test["name"]
    shells = sorted(pathlib.Path(scripts).glob("*.sh"))
    for script in shells:
        text = script.read_text()
        if re.search(r"^[^#\n]*\bmpi(exec|run)\b", text, re.MULTILINE) and VARIABLE not in text:
            failures.append(f"{script}: starts mpiexec without a {VARIABLE} of its own")
    for failure in failures:
        print("private_sessions: FAIL:", failure)
    print(f"private_sessions: {len(tests)} tests and {len(shells)} scripts checked, {len(failures)} failed")
    return 1 if failures or not tests else 0


if __name__ == "__main__":
    sys.exit(main())
