#!/usr/bin/env python3
"""The stability advisor's Lanczos path on the distributed operator: the same advice on any
number of ranks, and the right advice.

Writes a grid of ROWS x COLS robots (default 40 x 50 = 2000: the Lanczos path, N > 64) that
exercises every term of the linearization: positions jittered off the grid (edge directions
vary), a fixed rest length 0.9 (g = k_s C != 0), initial velocities (the 2 k_d r s^T term),
unequal masses and one light robot (a fastest mode that stands apart), k_d > 0 and c > 0 (both
parts of the modal damping). Then, for each rank count of --ranks (default 1,2,4), with
simulation.exchange = "neighbor" (ghosts):
  - `apfsim --check`: its advisor lines ("# stability: ...", "# largest stable step: ...")
    must be the same text on every rank count;
  - a run of 1 step whose step exceeds the limit: its warning line must be the same text.
And against a reference that shares no code with apfsim: the mass-normalized stiffness
S = M^-1/2 sym(K - Ju) M^-1/2 assembled here (scipy.sparse), its top eigenpair by ARPACK
(eigsh), the modal damping d = x^T M^-1/2 (c I + D) M^-1/2 x and lambda = -d/2 + i
sqrt(omega^2 - d^2/4) (docs/model.md, "Stability of the time steppers"): apfsim's printed
omega_max within --tolerance-omega (relative, default 1e-5; measured 4e-7, the print's 6
digits), its Re lambda within --tolerance-damping (default 1e-4; measured 2e-6). The
velocities are large (|v| up to 10) so that the k_d terms of the product move omega_max by
1e-4 to 3e-3: dropping any one of them, g, the friction or the held damping fails here.

Prints "ok: ..." and exits 0, or "FAIL: ..." lines and exits 1.

    same_advice.py --apfsim BIN --mpiexec "mpiexec -n" --work DIR [--ranks 1,2,4] [--rows R --cols C]
"""
import argparse
import math
import os
import re
import subprocess
import sys

import numpy as np
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg

STIFFNESS, KD, FRICTION, GAIN, REST = 100.0, 0.5, 2.0, 1.0, 0.9
MASSES = [0.6, 0.8, 1.0, 1.2, 1.5]


def unit_hash(k, salt):
    """A number in [-1, 1) from k (deterministic, no random state)."""
    z = (k * 0x9E3779B97F4A7C15 + salt * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 30)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    z ^= z >> 31
    return (z >> 11) / 2.0 ** 52 - 1.0


def make_grid(rows, cols):
    robots, edges = [], []
    for r in range(rows):
        for c in range(cols):
            k = r * cols + c
            mass = MASSES[(3 * r + c) % len(MASSES)]
            if (r, c) == (rows // 2, cols // 2):
                mass = 0.25  # its mode is the fastest, apart from the rest
            x, y = c + 0.05 * unit_hash(k, 1), r + 0.05 * unit_hash(k, 2)
            robots.append((f"g{r}_{c}", x, y, 10.0 * unit_hash(k, 3), 10.0 * unit_hash(k, 4), mass, r, c))
    index = {(rb[6], rb[7]): k for k, rb in enumerate(robots)}
    for (r, c), a in index.items():  # the grid's sides and diagonals, each once
        for dr, dc in ((0, 1), (1, -1), (1, 0), (1, 1)):
            b = index.get((r + dr, c + dc))
            if b is not None:
                edges.append((a, b))
    return robots, edges


def write_config(path, robots, edges, outdir):
    with open(path, "w") as f:
        f.write("# written by tests/numerics/same_advice.py\n")
        f.write(f'simulation: {{ t_end = 1.0; steps = 1000; output_dir = "{outdir}"; output_format = "none"; '
                f'exchange = "neighbor"; }};\n')
        f.write('potential: { type = "quadratic"; target = [60.0, 20.0]; };\n')
        f.write(f'control: {{ law = "gradient"; gain = {GAIN}; damping = {FRICTION}; }};\n')
        f.write(f"formation: {{ stiffness = {STIFFNESS}; damping = {KD}; rest_length = {REST};\n  edges = (\n")
        f.write(",\n".join(f'    ["{robots[a][0]}", "{robots[b][0]}"]' for a, b in edges))
        f.write("\n  ); };\nrobots = (\n")
        f.write(",\n".join(f'  {{ name = "{n}"; position = [{x!r}, {y!r}]; velocity = [{vx!r}, {vy!r}]; mass = {m}; }}'
                           for n, x, y, vx, vy, m, _, _ in robots))
        f.write("\n);\n")


def reference(robots, edges):
    """omega_max and lambda of the fastest mode, from scipy alone."""
    n = len(robots)
    q = np.array([[rb[1], rb[2]] for rb in robots])
    v = np.array([[rb[3], rb[4]] for rb in robots])
    mass = np.array([rb[5] for rb in robots])
    rows, cols, vals, drows, dcols, dvals = [], [], [], [], [], []

    def add(target_r, target_c, target_v, i, j, block):
        for a in range(2):
            for b in range(2):
                target_r.append(2 * i + a)
                target_c.append(2 * j + b)
                target_v.append(block[a, b])

    for i in range(n):  # -Ju = k_f I
        add(rows, cols, vals, i, i, GAIN * np.eye(2))
    for i, j in edges:
        r, s = q[i] - q[j], v[i] - v[j]
        g = STIFFNESS * (r @ r - REST * REST) + KD * 2 * (r @ s)
        A = 2 * STIFFNESS * np.outer(r, r) + 2 * KD * np.outer(r, s) + g * np.eye(2)
        A = 0.5 * (A + A.T)
        D = 2 * KD * np.outer(r, r)
        for (a, b, sign) in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
            add(rows, cols, vals, a, b, sign * A)
            add(drows, dcols, dvals, a, b, sign * D)
    scale = sparse.diags(np.repeat(1 / np.sqrt(mass), 2))
    K = sparse.csr_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n))
    Dm = sparse.csr_matrix((dvals, (drows, dcols)), shape=(2 * n, 2 * n))
    S = scale @ K @ scale
    theta, x = sparse_linalg.eigsh(S, k=1, which="LA", tol=1e-12)
    theta, x = theta[0], x[:, 0] / np.linalg.norm(x[:, 0])
    d_stage = x @ (np.repeat(FRICTION / mass, 2) * x)
    d_held = x @ (scale @ Dm @ scale @ x)
    d = d_stage + d_held
    return math.sqrt(theta), -d / 2, math.sqrt(theta - d * d / 4)


def run(command, env):
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=600)
    return done.returncode, done.stdout, done.stderr


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", required=True, help="e.g. 'mpiexec -n' (split on spaces; the ranks follow)")
    parser.add_argument("--work", required=True)
    parser.add_argument("--ranks", default="1,2,4")
    parser.add_argument("--rows", type=int, default=40)
    parser.add_argument("--cols", type=int, default=50)
    parser.add_argument("--tolerance-omega", type=float, default=1e-5)
    parser.add_argument("--tolerance-damping", type=float, default=1e-4)
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    robots, edges = make_grid(args.rows, args.cols)
    config = os.path.join(args.work, "grid.cfg")
    write_config(config, robots, edges, os.path.join(args.work, "run"))
    failures = []
    checks, warnings = {}, {}
    # 1 step of h = 1.0 (far above any limit here): the advisor warns, the run goes on
    one_step = ["--set", "simulation.steps=1", "--set", "simulation.t_end=1.0"]
    for ranks in [int(r) for r in args.ranks.split(",")]:
        mpi = args.mpiexec.split() + [str(ranks)]
        status, out, err = run(mpi + [args.apfsim, "--check", config], os.environ)
        lines = [line for line in out.splitlines() if re.match(r"^# (stability|largest stable step)", line)]
        if status != 0 or len(lines) != 4:
            failures.append(f"--check on {ranks} ranks: status {status}, {len(lines)} advisor lines:\n{out[-1500:]}{err[-1500:]}")
            continue
        checks[ranks] = lines
        status, out, err = run(mpi + [args.apfsim, "-q", config, "--overwrite", "-o",
                                      os.path.join(args.work, f"run_np{ranks}")] + one_step, os.environ)
        lines = [line for line in err.splitlines() if line.startswith("apfsim: warning: ")]
        if status != 0 or len(lines) != 1 or "exceeds the largest stable step" not in lines[0]:
            failures.append(f"the 1-step run on {ranks} ranks: status {status}, warnings {lines}:\n{err[-1500:]}")
            continue
        warnings[ranks] = lines[0]
    for what, seen in (("--check's advisor lines", checks), ("the run's warning", warnings)):
        texts = {r: "\n".join(v) if isinstance(v, list) else v for r, v in seen.items()}
        if len(set(texts.values())) > 1:
            failures.append(f"{what} differ between rank counts:\n" +
                            "\n".join(f"  {r} ranks: {t}" for r, t in texts.items()))
    if checks:
        first = next(iter(checks.values()))
        m = re.match(r"^# stability: largest \|lambda\| = \S+ /s \(lambda = (\S+) ([+-]\S+)i\), omega_max = (\S+) rad/s$",
                     first[1])
        if not m or "fastest mode by Lanczos" not in first[0]:
            failures.append(f"not the Lanczos path's lines: {first[:2]}")
        else:
            re_a, im_a, omega_a = float(m.group(1)), float(m.group(2)), float(m.group(3))
            omega_r, re_r, im_r = reference(robots, edges)
            d_omega = abs(omega_a - omega_r) / omega_r
            d_re = abs(re_a - re_r) / abs(re_r)
            if d_omega > args.tolerance_omega:
                failures.append(f"omega_max {omega_a:.6g}, reference {omega_r:.6g}: relative {d_omega:.2g} > "
                                f"{args.tolerance_omega:g}")
            if d_re > args.tolerance_damping:
                failures.append(f"Re lambda {re_a:.6g}, reference {re_r:.6g}: relative {d_re:.2g} > "
                                f"{args.tolerance_damping:g}")
    if failures:
        for f in failures:
            print(f"FAIL: {f}")
        return 1
    ranks = ", ".join(str(r) for r in checks)
    print(f"ok: {len(robots)} robots, {len(edges)} edges, neighbor exchange: the same advice on {ranks} ranks "
          f"(--check and a 1-step run's warning); omega_max {omega_a:.6g} (reference {omega_r:.6g}, relative "
          f"{d_omega:.1e}), Re lambda {re_a:.6g} (reference {re_r:.6g}, relative {d_re:.1e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
