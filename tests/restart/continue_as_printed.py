#!/usr/bin/env python3
"""The stop message's "continue with" command works as printed: a run started with -o and
--set (apfsim_wait, waiting at a step, so the signal cannot come after its end) is stopped
by SIGTERM to one rank; the command the message prints (apfsim --restart CHECKPOINT, no
CONFIG: the checkpoint's own configuration) is run on another number of ranks; its
Robot*.dat equal, byte for byte, those of the same run never stopped.

usage: continue_as_printed.py APFSIM APFSIM_WAIT MPIEXEC NPFLAG OUT"""
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

apfsim, waiting, mpiexec, npflag, out = sys.argv[1:6]
out = Path(out)
config = "configs/case2_navigation.cfg"
sets = ["--set", "simulation.steps=4000", "--set", "control.gain=4.0", "--set", "simulation.checkpoint_every=1000"]
failures = []


def run(ranks, program, *args, env=None):
    return subprocess.run([mpiexec, npflag, str(ranks), program, "-q", *args], env=env, capture_output=True,
                          text=True, timeout=240)


subprocess.run(["rm", "-rf", str(out)], check=True)
whole = run(3, apfsim, "-o", str(out / "whole"), *sets, config)
if whole.returncode != 0:
    sys.exit(f"FAIL: the uninterrupted run exited {whole.returncode}: {whole.stderr}")

env = dict(os.environ, APFSIM_WAIT_AT_STEP="1500")
stopped_dir = out / "stopped"
proc = subprocess.Popen([mpiexec, npflag, "3", waiting, "-q", "-o", str(stopped_dir), *sets, config], env=env,
                        stderr=subprocess.PIPE, text=True)
deadline = time.monotonic() + 120
while not (stopped_dir / "waiting_at_step").exists():
    if proc.poll() is not None or time.monotonic() > deadline:
        proc.kill()
        sys.exit("FAIL: the run never reached its waiting step")
    time.sleep(0.05)
ranks = subprocess.run(["pgrep", "-f", f"apfsim_wait -q -o {stopped_dir}"], capture_output=True, text=True)
pids = [int(p) for p in ranks.stdout.split()]
if not pids:
    sys.exit("FAIL: no rank found to signal")
os.kill(pids[-1], signal.SIGTERM)
_, stderr = proc.communicate(timeout=120)
match = re.search(r"continue with: apfsim (.*)$", stderr, re.M)
print(f"continue_as_printed: the message: {match.group(0) if match else stderr.strip()}")
if not match:
    sys.exit("FAIL: no 'continue with' command in the stop message")
command = match.group(1).split()
if config in command:
    failures.append("the command names the original CONFIG, not the checkpoint's configuration")
again = run(2, apfsim, *command)
if again.returncode != 0:
    failures.append(f"the printed command exited {again.returncode}: {again.stderr.strip()}")
names = sorted(p.name for p in (out / "whole").glob("Robot*.dat"))
for name in names:
    if (stopped_dir / name).read_bytes() != (out / "whole" / name).read_bytes():
        failures.append(f"{name} differs from the uninterrupted run's")
if not names:
    failures.append("no Robot*.dat files")
for failure in failures:
    print(f"FAIL: {failure}")
print(f"continue_as_printed: {len(names)} files compared, {len(failures)} failed")
sys.exit(1 if failures else 0)
