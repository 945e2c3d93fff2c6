#!/usr/bin/env python3
"""The energy budget of an apfsim run closes, and converges at a given order with the step
(tests/numerics uses it for the 2005 scheme's first order; the fourth order of RK4 and
ARKode is budget_reference.py's).

Runs apfsim at steps S and 2 S (h and h/2) with the given --set overrides and reads the
budget residual R(t) = E(t) - E(t_start) + dissipated - input_work, the last column of
DIR/diagnostics.dat, on the rows common to both runs from t_start + 4 h on. Checks that
  - max |R| relative to |E(t_start)| + the integral of dissipation + |input| is below
    --tolerance at h,
  - the observed order log2(max |R(h)| / max |R(h/2)|) is at least --min-order,
and prints both residuals and the order.
"""
import argparse
import math
import pathlib
import subprocess
import sys
import tempfile


def run(args, steps, out):
    command = [args.apfsim, "-q", args.config, "-o", str(out), "--set", f"simulation.steps={steps}",
               "--set", "simulation.output_every=1", "--set", 'simulation.output_format="none"'  # diagnostics.dat alone
               ] + sum((["--set", s] for s in args.set), [])
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"budget_order: {' '.join(command)} failed:\n{result.stderr}")
    rows = [[float(x) for x in line.split()] for line in (out / "diagnostics.dat").read_text().splitlines()
            if line and not line.startswith("#")]
    return rows


def residuals(rows, stride, skip):
    """{row index on the coarse grid: (residual, scale)} from the fourth sample on."""
    e0 = rows[0][1]
    out = {}
    for k in range(0, len(rows), stride):
        if k < skip:
            continue
        t, energy, _, dissipated, *_, input_work, residual = rows[k][:11]
        gross = dissipated + abs(input_work)  # bounded by the integral of dissipation + |input|
        out[k // stride] = (residual, abs(e0) + gross)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--config", required=True)
    parser.add_argument("--steps", type=int, required=True, help="S: the coarse run's steps")
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--tolerance", type=float, default=1e-6)
    parser.add_argument("--min-order", type=float, default=3.5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        coarse = run(args, args.steps, pathlib.Path(work) / "coarse")
        fine = run(args, 2 * args.steps, pathlib.Path(work) / "fine")
    rc, rf = residuals(coarse, 1, 4), residuals(fine, 2, 8)
    common = sorted(set(rc) & set(rf))
    if not common:
        sys.exit("budget_order: no common rows")
    worst_c = max(abs(rc[k][0]) for k in common)
    worst_f = max(abs(rf[k][0]) for k in common)
    relative = max(abs(rc[k][0]) / rc[k][1] for k in common if rc[k][1] > 0)
    order = math.log2(worst_c / worst_f) if worst_f > 0 and worst_c > 0 else float("nan")
    ok = relative <= args.tolerance and order >= args.min_order
    print(f"{'ok' if ok else 'FAIL'}: {args.config} {' '.join(args.set)}: max |R| = {worst_c:.3e} at "
          f"{args.steps} steps, {worst_f:.3e} at {2 * args.steps} steps: order {order:.2f} (need "
          f">= {args.min_order}); relative {relative:.2e} (need <= {args.tolerance:g})")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
