#!/usr/bin/env python3
"""MPI behind one door: only exchange.c calls MPI functions, and only it and the ARKode
adapter (which holds the communicator NVECTOR_PARALLEL needs) include <mpi.h>. No source
file found (a wrong path) is a failure, not a pass."""
import pathlib
import re
import sys

src = pathlib.Path(sys.argv[1])
calls = re.compile(r"\bMPI_[A-Z][A-Za-z_]*\s*\(")
failures = 0
paths = sorted(list(src.glob("*.c")) + list(src.glob("*/*.c")))
if not any(path.name == "exchange.c" for path in paths):
    print(f"FAIL: no exchange.c among the {len(paths)} .c files under {src}")
    failures += 1
for path in paths:
    text = path.read_text()
    if path.name != "exchange.c" and path.name != "integrator_arkode.c" and "<mpi.h>" in text:
        print(f"FAIL: {path} includes <mpi.h>")
        failures += 1
    found = calls.findall(text)
    if path.name == "exchange.c" and not found:
        print(f"FAIL: {path} calls no MPI function (is the pattern still right?)")
        failures += 1
    if path.name != "exchange.c" and found:
        print(f"FAIL: {path} calls {sorted(set(found))}")
        failures += 1
print(f"mpi_door: {len(paths)} files checked, {failures} failed")
sys.exit(1 if failures else 0)
