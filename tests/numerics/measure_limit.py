#!/usr/bin/env python3
"""Measures the largest stable fixed step of an apfsim run by bisection on the number of
steps, and compares it with the stability advisor's prediction (apfsim --check).

Blow-up criterion (a run at step h is "unstable" when any of these holds):
  1. apfsim fails: a non-finite state, a robot leaving the workspace or hitting an
     obstacle (exit status 1);
  2. the formation lost its shape: the largest edge error | |r_ij| - d_ij | of
     DIR/diagnostics.dat exceeds --max-error (default 0.05, in the config's length unit);
  3. the formation's fastest mode grew: the largest edge error over the last 10 % of the
     rows exceeds its largest value over the rows from 20 % to 30 % of the run. With
     friction c > 0 every mode of a stable run decays, so the run is given a small kick
     (--kick: an initial velocity of one robot; --kick-all: of every robot) that excites the fast modes well above what
     the control input causes, but stays in the linear regime (an unstable mode saturated
     by the springs' nonlinearity would no longer grow: criterion 2 catches it).
Each run uses simulation.stability = "ignore" (the advisor must not refuse it), rows of
diagnostics.dat every step (output_format "none": no Robot files), and the given --set
overrides. The step is h = (t_end - t_start) / steps, so the
bisection is on steps; it stops when the stable and unstable steps differ by < 0.5 %.

Prints "predicted P measured M (stable at h_s, unstable at h_u)" and exits 1 when
|P - M| > tolerance * M, or when the prediction cannot be read.
"""
import argparse
import math
import pathlib
import re
import subprocess
import sys
import tempfile


def run(args, steps, out):
    command = [args.apfsim, "-q", args.config, "-o", str(out), "--set", f"simulation.steps={steps}",
               "--set", "simulation.stability=ignore",
               "--set", "simulation.output_every=1",
               # diagnostics.dat alone: the Robot files (at every step, 36 of them for the
               # grid) are not read, and writing them was most of each run
               "--set", 'simulation.output_format="none"']
    for item in args.set:
        command += ["--set", item]
    for item in kicks(args):
        command += ["--set", item]
    return subprocess.run(command, capture_output=True, text=True)


def kicks(args):
    """--kick, or with --kick-all V every robot's initial velocity of magnitude V at the
    golden angle times its index (excites every mode, also one localized away from robot 0)."""
    items = [args.kick] if args.kick else []
    if args.kick_all:
        items += [f"robots[{i}].velocity=[{args.kick_all * math.cos(2.399963 * i):.6f},"
                  f"{args.kick_all * math.sin(2.399963 * i):.6f}]" for i in range(args.n_robots)]
    return items


def unstable(args, steps, work):
    out = work / f"steps{steps}"
    result = run(args, steps, out)
    if result.returncode != 0:
        if not re.search(r"non-finite state|left the workspace|hit obstacle", result.stderr):
            sys.exit(f"measure_limit: apfsim failed for another reason:\n{result.stderr}")
        return True, "failed"
    rows = [line.split() for line in (out / "diagnostics.dat").read_text().splitlines()
            if line and not line.startswith("#")]
    errors = [float(row[4]) for row in rows]
    if not all(math.isfinite(e) for e in errors):
        return True, "non-finite"
    count = len(errors)
    middle = max(errors[int(0.2 * count):max(int(0.3 * count), int(0.2 * count) + 1)])
    last = max(errors[-max(1, count // 10):])
    if max(errors) > args.max_error:
        return True, f"edge error {max(errors):.3g} > {args.max_error}"
    return last > middle, f"edge error {middle:.3g} -> {last:.3g}"


def predicted(args):
    command = [args.apfsim, "--check", args.config]
    for item in args.set + kicks(args):
        command += ["--set", item]
    result = subprocess.run(command, capture_output=True, text=True)
    match = re.search(r"# stability: this run: h = \S+ (?:is within|EXCEEDS) the limit (\S+) \(([^)]*)\)",
                      result.stdout)
    if result.returncode != 0 or not match:
        sys.exit(f"measure_limit: no prediction from {' '.join(command)}:\n{result.stdout}{result.stderr}")
    return float(match.group(1)), match.group(2)


def span_of(args):
    command = [args.apfsim, "--check", args.config] + sum((["--set", s] for s in args.set), [])
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"measure_limit: {' '.join(command)} exited {done.returncode}:\n{done.stdout}{done.stderr}")
    text = done.stdout
    t0 = float(re.search(r"t_start = ([^;]+);", text).group(1))
    t1 = float(re.search(r"t_end = ([^;]+);", text).group(1))
    return t1 - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--config", required=True)
    parser.add_argument("--set", action="append", default=[], help="KEY=VALUE for every run (repeatable)")
    parser.add_argument("--kick", help="ROBOT velocity override, e.g. robots[0].velocity=[0.0,2.0]")
    parser.add_argument("--kick-all", type=float, help="V: every robot gets an initial velocity of magnitude V")
    parser.add_argument("--tolerance", type=float, default=0.10)
    parser.add_argument("--max-error", type=float, default=0.05, help="edge error that counts as a blow-up")
    parser.add_argument("--work", help="directory for the runs (default: a temporary one)")
    args = parser.parse_args()
    if args.kick and "=" not in args.kick:
        parser.error("--kick expects KEY=VALUE")

    args.n_robots = 0
    if args.kick_all:
        check = subprocess.run([args.apfsim, "--check", args.config], capture_output=True, text=True)
        args.n_robots = len(re.findall(r"\bname = ", check.stdout))
        if check.returncode != 0 or args.n_robots == 0:  # a kick of no robot would measure the unkicked limit
            sys.exit(f"measure_limit: apfsim --check {args.config} exited {check.returncode} naming "
                     f"{args.n_robots} robots:\n{check.stdout}{check.stderr}")
    prediction, scheme = predicted(args)
    span = span_of(args)
    with tempfile.TemporaryDirectory() as temporary:
        work = pathlib.Path(args.work or temporary)
        work.mkdir(parents=True, exist_ok=True)
        # bracket: steps_hi (small h, stable) and steps_lo (large h, unstable)
        stable_steps = math.ceil(span / (0.5 * prediction))
        unstable_steps = max(1, math.floor(span / (2.0 * prediction)))
        bad, why = unstable(args, stable_steps, work)
        if bad:
            sys.exit(f"measure_limit: unstable already at h = {span / stable_steps:.4g} (half the prediction): {why}")
        bad, why = unstable(args, unstable_steps, work)
        if not bad:
            sys.exit(f"measure_limit: still stable at h = {span / unstable_steps:.4g} (twice the prediction): {why}")
        while stable_steps - unstable_steps > 1 and stable_steps > 1.005 * unstable_steps:
            middle = (stable_steps + unstable_steps) // 2
            bad, why = unstable(args, middle, work)
            print(f"  h = {span / middle:.6g} ({middle} steps): {'unstable' if bad else 'stable'} ({why})")
            if bad:
                unstable_steps = middle
            else:
                stable_steps = middle
    h_stable, h_unstable = span / stable_steps, span / unstable_steps
    measured = 0.5 * (h_stable + h_unstable)
    error = abs(prediction - measured) / measured
    verdict = "ok" if error <= args.tolerance else "FAIL"
    print(f"{verdict}: {args.config} {' '.join(args.set)} ({scheme}): predicted {prediction:.6g} measured "
          f"{measured:.6g} (stable at h = {h_stable:.6g}, unstable at h = {h_unstable:.6g}); "
          f"difference {100 * error:.2f} % (tolerance {100 * args.tolerance:.0f} %)")
    sys.exit(0 if error <= args.tolerance else 1)


if __name__ == "__main__":
    main()
