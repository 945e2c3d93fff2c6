#!/usr/bin/env python3
"""apfsim --check on every config prints the resolved configuration; reading that back
must resolve to the very same text (run.cfg reruns the run), and libconf must read it.
No configuration found is a failure."""
import pathlib
import shutil
import subprocess
import sys

import libconf

apfsim, configs, work = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
shutil.rmtree(work, ignore_errors=True)  # no resolved file of an earlier run is read back
work.mkdir(parents=True)
failures = passed = 0
for config in sorted(configs.rglob("*.cfg")):
    first = subprocess.run([apfsim, "--check", str(config)], capture_output=True, text=True)
    if first.returncode != 0:
        print(f"FAIL: apfsim --check {config}: {first.stderr.strip()}")
        failures += 1
        continue
    resolved = work / config.name
    resolved.write_text(first.stdout)
    second = subprocess.run([apfsim, "--check", str(resolved)], capture_output=True, text=True)
    body = lambda text: text.split("\n", 1)[1]  # the first line names the source file
    if second.returncode != 0 or body(second.stdout) != body(first.stdout):
        print(f"FAIL: {config}: the resolved configuration does not resolve to itself")
        failures += 1
        continue
    with open(resolved) as handle:
        parsed = libconf.load(handle)
    if "simulation" not in parsed or "steps" not in parsed["simulation"]:
        print(f"FAIL: {resolved}: libconf read no simulation.steps")
        failures += 1
        continue
    print(f"ok: {config} (steps = {parsed['simulation']['steps']}, {len(parsed['robots'])} robots)")
    passed += 1
if passed + failures == 0:
    print(f"FAIL: no *.cfg under {configs}")
    failures = 1
print(f"check_roundtrip: {passed} passed, {failures} failed")
sys.exit(1 if failures else 0)
