#!/usr/bin/env python3
"""Checks a run of configs/plugins/flocking.cfg (Olfati-Saber 2006, algorithm 1, through
examples/controllers/flocking.c) against an independent numpy integration of the same
equations, and the properties the law guarantees on double integrators (the paper's
Theorem 1 on a connected net): the mean velocity is conserved (u is pairwise
antisymmetric), the velocity disagreement sum |v_i - mean v|^2 decays to consensus, and
the energy H = kinetic + the pair potential never increases.

usage: flocking_check.py DIR   (DIR/Robot<name>.dat, robots.dat; the config's settings below)"""
import pathlib
import sys

import numpy as np

# configs/plugins/flocking.cfg
A, B, H_BUMP, EPS, RANGE = 5.0, 5.0, 0.2, 0.1, 1.2
T_START, T_END, STEPS, EVERY, RADIUS = 0.0, 20.0, 4000, 10, 1.5


def sigma_norm(z2):
    return (np.sqrt(1 + EPS * z2) - 1) / EPS


def bump(z):
    return np.where(z < H_BUMP, 1.0,
                    np.where(z <= 1, 0.5 * (1 + np.cos(np.pi * (z - H_BUMP) / (1 - H_BUMP))), 0.0))


C = abs(A - B) / np.sqrt(4 * A * B)


def controls(q, p, edges, rest):
    """eq. (23) of the paper on the edges, vectorized over them"""
    i, j = edges[:, 0], edges[:, 1]
    d = q[j] - q[i]
    z2 = (d ** 2).sum(axis=1)
    z = sigma_norm(z2)
    r_alpha, d_alpha = sigma_norm((RANGE * rest) ** 2), sigma_norm(rest ** 2)
    s = z - d_alpha + C
    phi = 0.5 * ((A + B) * s / np.sqrt(1 + s * s) + (A - B))
    rho = bump(z / r_alpha)
    term = (rho * phi / np.sqrt(1 + EPS * z2))[:, None] * d + rho[:, None] * (p[j] - p[i])
    u = np.zeros_like(q)
    np.add.at(u, i, term)
    np.add.at(u, j, -term)
    return u


def pair_potential(q, edges, rest):
    """V = sum over edges of psi_alpha(||q_j - q_i||_sigma), psi_alpha' = phi_alpha, by quadrature"""
    i, j = edges[:, 0], edges[:, 1]
    z = sigma_norm(((q[j] - q[i]) ** 2).sum(axis=1))
    r_alpha, d_alpha = sigma_norm((RANGE * rest) ** 2), sigma_norm(rest ** 2)
    total = 0.0
    for zk, ra, da in zip(z, r_alpha, d_alpha):
        x = np.linspace(da, zk, 401)
        s = x - da + C
        f = bump(x / ra) * 0.5 * ((A + B) * s / np.sqrt(1 + s * s) + (A - B))
        total += np.trapezoid(f, x)
    return total


def main():
    out = pathlib.Path(sys.argv[1])
    rows = [line.split() for line in (out / "robots.dat").read_text().splitlines() if not line.startswith("#")]
    names = [r[0] for r in rows]
    start = np.array([[float(v) for v in r[1:5]] for r in rows])  # x y vx vy
    q, p = start[:, 0:2].copy(), start[:, 2:4].copy()
    n = len(names)
    # the radius graph of the initial positions, its lengths the rest lengths ("initial")
    edges = np.array([(a, b) for a in range(n) for b in range(a + 1, n)
                      if np.hypot(*(q[a] - q[b])) < RADIUS])
    rest = np.hypot(*(q[edges[:, 0]] - q[edges[:, 1]]).T)
    # the run's files: t x vx y vy each row
    runs = [np.loadtxt(out / f"Robot{name}.dat") for name in names]
    files = np.stack(runs)  # robot, row, column
    h = (T_END - T_START) / STEPS
    reference = [np.column_stack([q[:, 0], p[:, 0], q[:, 1], p[:, 1]])]

    def f(q, p):
        return p, controls(q, p, edges, rest)

    for step in range(1, STEPS + 1):
        k1q, k1p = f(q, p)
        k2q, k2p = f(q + h / 2 * k1q, p + h / 2 * k1p)
        k3q, k3p = f(q + h / 2 * k2q, p + h / 2 * k2p)
        k4q, k4p = f(q + h * k3q, p + h * k3p)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        p = p + h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p)
        if step % EVERY == 0:
            reference.append(np.column_stack([q[:, 0], p[:, 0], q[:, 1], p[:, 1]]))
    reference = np.stack(reference, axis=1)  # robot, row, (x vx y vy)
    failures = 0
    if files.shape[:2] != reference.shape[:2]:
        print(f"FAIL: {files.shape[1]} rows per robot, expected {reference.shape[1]}")
        return 1
    worst = np.abs(files[:, :, 1:] - reference).max()
    print(f"largest difference to the numpy integration: {worst:.3g} over {n} robots x {files.shape[1]} rows")
    if not worst < 1e-9:
        print("FAIL: the run differs from the numpy integration of algorithm 1")
        failures += 1
    v = files[:, :, [2, 4]]  # robot, row, (vx, vy)
    mean = v.mean(axis=0)
    drift = np.abs(mean - mean[0]).max()
    disagreement = ((v - mean) ** 2).sum(axis=(0, 2))
    print(f"mean velocity ({mean[0][0]:.6g}, {mean[0][1]:.6g}) drifts by {drift:.3g}; "
          f"disagreement {disagreement[0]:.4g} -> {disagreement[-1]:.3g}")
    if not drift < 1e-13:
        print("FAIL: the mean velocity is not conserved")
        failures += 1
    if not disagreement[-1] < 1e-3 * disagreement[0]:
        print("FAIL: no velocity consensus")
        failures += 1
    # H at every 40th row (the pair potential by quadrature): non-increasing up to its error
    energies = []
    for row in range(0, files.shape[1], 40):
        qr = files[:, row, [1, 3]]
        energies.append(0.5 * (v[:, row] ** 2).sum() + pair_potential(qr, edges, rest))
    rises = max(b - a for a, b in zip(energies, energies[1:]))
    print(f"H {energies[0]:.6g} -> {energies[-1]:.6g}, largest rise between samples {rises:.3g}")
    if not rises < 1e-6:
        print("FAIL: H increased")
        failures += 1
    print(f"flocking_check: {failures} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
