#!/usr/bin/env python3
"""MPI behind one door: only exchange.c calls MPI functions or includes <mpi.h> (no header
does either). No source file found (a wrong path) is a failure, not a pass."""
import pathlib
import re
import sys

src = pathlib.Path(sys.argv[1])
calls = re.compile(r"\bMPI_[A-Z][A-Za-z_]*\s*\(")
failures = 0
paths = sorted(list(src.glob("*.[ch]")) + list(src.glob("*/*.[ch]")))
if not any(path.name == "exchange.c" for path in paths):
    print(f"FAIL: no exchange.c among the {len(paths)} .c files under {src}")
    failures += 1
for path in paths:
    text = path.read_text()
    if path.name != "exchange.c" and "<mpi.h>" in text:
        print(f"FAIL: {path} includes <mpi.h>")
        failures += 1
    found = calls.findall(text) if path.suffix == ".c" else []  # (headers' comments name calls)
    if path.name == "exchange.c" and not found:
        print(f"FAIL: {path} calls no MPI function (is the pattern still right?)")
        failures += 1
    if path.name != "exchange.c" and found:
        print(f"FAIL: {path} calls {sorted(set(found))}")
        failures += 1
print(f"mpi_door: {len(paths)} files checked, {failures} failed")
sys.exit(1 if failures else 0)
