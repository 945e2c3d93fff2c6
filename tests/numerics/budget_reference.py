#!/usr/bin/env python3
"""The energy budget of apfsim against an independent augmented RK4, and its order.

The reference is written from the equations of docs/model.md alone (numpy; it shares no
code with apfsim): the robots' equations
    dq_i/dt = v_i,  m_i dv_i/dt = u_i - c v_i - f_i,
    f_i = sum over edges (k_s C_ij + k_d Cd_ij) r_ij,  C = |r|^2 - d^2,  Cd = 2 r . (v_i - v_j),
with u from the quadratic or the Koditschek-Rimon potential (gradient or normalized law),
and three extra states, the integrals of the dissipated power D = c sum |v|^2 + (k_d/2) sum
Cd^2, of the input power P = sum u . v (normalized law; 0 with the gradient law) and of
D + |P|, all advanced by classic RK4 with the same stages. Its residual
    R = E - E(t_start) + integral D - integral P,
    E = sum m |v|^2 / 2 + (k_s/4) sum C^2 (+ k_f sum phi with the gradient law),
max |R| over the output rows relative to |E(t_start)| + integral (D + |P|) over the run is
the number apfsim's summary.json reports as energy_budget.max_relative_residual.

Modes:
  compare: runs apfsim at --steps S and 2 S, reads summary.json's figure and the resolved
    run.cfg (the parameters only), runs the reference at the same steps and rows, and
    checks that apfsim's figure is within --within (1.5x) of the reference's at both steps
    and that the ratio S -> 2 S lies in [--ratio-min, --ratio-max], for apfsim and the reference;
  order: runs apfsim at S, 2 S and 4 S and checks that diagnostics.dat's budget_residual
    column converges at order 4 at every common row: |R_h(t) - 16 R_h/2(t)| <= --richardson
    max|R_h| at every row, for both pairs, and the first rows' pointwise order (the rows
    where the old quadrature was of lower order) is 4 to within --order-tolerance.
"""
import argparse
import json
import math
import pathlib
import subprocess
import sys
import tempfile

import libconf
import numpy as np


# ------------------------------------------------------------------------------------------
# The model (docs/model.md)
# ------------------------------------------------------------------------------------------
class Model:
    def __init__(self, cfg):
        sim, pot, ctl, form = cfg["simulation"], cfg["potential"], cfg["control"], cfg["formation"]
        robots = cfg["robots"]
        self.names = [r["name"] for r in robots]
        self.q0 = np.array([list(r["position"]) for r in robots], dtype=float)
        self.v0 = np.array([list(r["velocity"]) for r in robots], dtype=float)
        self.m = np.array([r["mass"] for r in robots], dtype=float)
        n = len(robots)
        edges = form["edges"]
        if edges == "complete":
            self.edges = [(i, j) for i in range(n) for j in range(i + 1, n)]
        else:
            index = {name: k for k, name in enumerate(self.names)}
            self.edges = [(index[a], index[b]) for a, b in edges]
        self.ei = np.array([e[0] for e in self.edges], dtype=int)
        self.ej = np.array([e[1] for e in self.edges], dtype=int)
        if form["rest_length"] == "initial":
            self.d = np.linalg.norm(self.q0[self.ei] - self.q0[self.ej], axis=1)
        else:
            self.d = np.full(len(self.edges), float(form["rest_length"]))
        self.ks, self.kd = float(form["stiffness"]), float(form["damping"])
        self.kf, self.c = float(ctl["gain"]), float(ctl["damping"])
        self.normalized = ctl["law"] == "normalized"
        self.target = np.array(list(pot["target"]), dtype=float)
        self.navigation = pot["type"] == "navigation"
        self.kappa = float(pot["kappa"])
        self.discs = []  # (center, radius, sign): beta = sign (|q - c|^2 - rho^2)
        if "workspace" in pot:
            w = pot["workspace"]
            self.discs.append((np.array(list(w["center"]), dtype=float), float(w["radius"]), -1.0))
        for o in pot["obstacles"]:
            self.discs.append((np.array(list(o["center"]), dtype=float), float(o["radius"]), 1.0))
        self.t0, self.t1 = float(sim["t_start"]), float(sim["t_end"])

    def phi_grad(self, q):
        """phi and grad phi per robot (q: N x 2)"""
        dq = q - self.target
        gamma = np.sum(dq * dq, axis=1)
        if not self.navigation:
            return 0.5 * gamma, dq
        grad_gamma = 2 * dq
        beta = np.ones(len(q))
        dlog_beta = np.zeros_like(q)  # grad beta / beta = sum grad beta_k / beta_k
        for center, radius, sign in self.discs:
            r = q - center
            b = sign * (np.sum(r * r, axis=1) - radius * radius)
            beta *= b
            dlog_beta += (sign * 2 * r) / b[:, None]
        grad_beta = beta[:, None] * dlog_beta
        k = self.kappa
        base = gamma**k + beta
        phi = gamma / base ** (1 / k)
        grad = (beta[:, None] * grad_gamma - (gamma / k)[:, None] * grad_beta) / (base ** (1 + 1 / k))[:, None]
        return phi, grad

    def control(self, q):
        phi, grad = self.phi_grad(q)
        if not self.normalized:
            return -self.kf * grad
        norm = np.linalg.norm(grad, axis=1)
        u = np.zeros_like(grad)
        nz = norm > 0
        u[nz] = -self.kf * grad[nz] / norm[nz, None]
        return u

    def edge_terms(self, q, v):
        r = q[self.ei] - q[self.ej]
        C = np.sum(r * r, axis=1) - self.d**2
        Cd = 2 * np.sum(r * (v[self.ei] - v[self.ej]), axis=1)
        return r, C, Cd

    def rhs(self, q, v):
        """dq/dt, dv/dt and the powers D, P"""
        r, C, Cd = self.edge_terms(q, v)
        mag = self.ks * C + self.kd * Cd
        f = np.zeros_like(q)
        np.add.at(f, self.ei, mag[:, None] * r)
        np.add.at(f, self.ej, -mag[:, None] * r)
        u = self.control(q)
        a = (u - self.c * v - f) / self.m[:, None]
        D = self.c * np.sum(v * v) + 0.5 * self.kd * np.sum(Cd * Cd)
        P = np.sum(u * v) if self.normalized else 0.0
        return v, a, np.array([D, P, D + abs(P)])

    def energy(self, q, v):
        _, C, _ = self.edge_terms(q, v)
        E = 0.5 * np.sum(self.m * np.sum(v * v, axis=1)) + 0.25 * self.ks * np.sum(C * C)
        if not self.normalized:
            E += self.kf * np.sum(self.phi_grad(q)[0])
        return E


def reference(model, steps, every):
    """[(t, R)] at the rows (every `every` steps and the last) of augmented RK4, and the scale
    |E(t_start)| + integral (D + |P|) at the end"""
    h = (model.t1 - model.t0) / steps
    q, v, w = model.q0.copy(), model.v0.copy(), np.zeros(3)
    e0 = model.energy(q, v)
    rows = [(model.t0, 0.0)]
    for n in range(1, steps + 1):
        k1q, k1v, k1w = model.rhs(q, v)
        k2q, k2v, k2w = model.rhs(q + h / 2 * k1q, v + h / 2 * k1v)
        k3q, k3v, k3w = model.rhs(q + h / 2 * k2q, v + h / 2 * k2v)
        k4q, k4v, k4w = model.rhs(q + h * k3q, v + h * k3v)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        w = w + h / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
        if n % every == 0 or n == steps:
            rows.append((model.t0 + n * h, model.energy(q, v) - e0 + w[0] - w[1]))
    return rows, abs(e0) + w[2]


# ------------------------------------------------------------------------------------------
# apfsim
# ------------------------------------------------------------------------------------------
def run_apfsim(args, steps, out):
    command = args.mpirun + [args.apfsim, "-q", args.config, "-o", str(out), "--set", f"simulation.steps={steps}",
                             "--set", 'simulation.output_format="none"']  # diagnostics.dat, run.cfg, summary.json
    command += sum((["--set", s] for s in args.set), [])
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"budget_reference: {' '.join(command)} failed:\n{result.stderr}")
    summary = json.loads((out / "summary.json").read_text())
    with open(out / "run.cfg") as handle:
        cfg = libconf.load(handle)
    rows = [[float(x) for x in line.split()] for line in (out / "diagnostics.dat").read_text().splitlines()
            if line and not line.startswith("#")]
    return summary["energy_budget"]["max_relative_residual"], cfg, rows


def compare(args, work):
    results = []
    for steps in (args.steps, 2 * args.steps):
        figure, cfg, _ = run_apfsim(args, steps, work / f"s{steps}")
        every = int(cfg["simulation"]["output_every"])
        rows, scale = reference(Model(cfg), steps, every)
        ref = max(abs(r[1]) for r in rows) / scale
        results.append((steps, figure, ref))
    problems = []
    for steps, figure, ref in results:
        if not (ref / args.within <= figure <= ref * args.within):
            problems.append(f"{steps} steps: apfsim {figure:.3e} not within {args.within}x of the reference {ref:.3e}")
    ratio_apfsim = results[0][1] / results[1][1]
    ratio_ref = results[0][2] / results[1][2]
    for who, ratio in (("apfsim", ratio_apfsim), ("reference", ratio_ref)):
        if not (args.ratio_min <= ratio <= args.ratio_max):
            problems.append(f"{who}'s ratio {ratio:.2f} not in [{args.ratio_min}, {args.ratio_max}]")
    text = "; ".join(f"{s} steps: apfsim {f:.3e}, reference {r:.3e} (x{f / r:.2f})" for s, f, r in results)
    verdict = "FAIL" if problems else "ok"
    print(f"{verdict}: {args.config} {' '.join(args.set)}: {text}; ratio apfsim {ratio_apfsim:.2f}, reference "
          f"{ratio_ref:.2f} (need {args.ratio_min} .. {args.ratio_max})" + (": " + "; ".join(problems) if problems else ""))
    return not problems


def order(args, work):
    runs = [run_apfsim(args, s, work / f"s{s}")[2] for s in (args.steps, 2 * args.steps, 4 * args.steps)]
    # rows common to the three runs: every row of the coarse one (the same output_every in steps
    # would put the finer runs' rows at other times: rows every step are asked for)
    series = [np.array([row[-1] for row in rows[:: 2**k]]) for k, rows in enumerate(runs)]
    times = [np.array([row[0] for row in rows[:: 2**k]]) for k, rows in enumerate(runs)]
    n = min(len(s) for s in series)
    if not all(np.allclose(t[:n], times[0][:n], rtol=0, atol=1e-9) for t in times):
        sys.exit("budget_reference: the rows of the three runs are not at the same times")
    problems, worst = [], []
    for k in range(2):
        coarse, fine = series[k][:n], series[k + 1][:n]
        scale = np.max(np.abs(coarse))
        worst.append(np.max(np.abs(coarse - 16 * fine)) / scale)
    # R_h(t) = C(t) h^4 + O(h^5) at every row: the misfit is small and shrinks with h
    if not worst[0] <= args.richardson:
        problems.append(f"|R_h - 16 R_h/2| / max|R_h| = {worst[0]:.3f} > {args.richardson}")
    if not worst[1] <= 0.75 * worst[0]:
        problems.append(f"the misfit does not shrink with h ({worst[0]:.3f}, then {worst[1]:.3f})")
    # the first rows after t_start, where a lower-order start would show
    first = []
    for i in range(1, min(n, args.first_rows + 1)):
        a, b = abs(series[1][i]), abs(series[2][i])
        if a > 0 and b > 0:
            first.append(math.log2(a / b))
    if not first or any(abs(p - 4) > args.order_tolerance for p in first):
        problems.append(f"pointwise orders of the first rows {[round(p, 2) for p in first]} not 4 +- {args.order_tolerance}")
    verdict = "FAIL" if problems else "ok"
    print(f"{verdict}: {args.config} {' '.join(args.set)}: {n} rows at {args.steps}, {2 * args.steps}, "
          f"{4 * args.steps} steps: max |R_h - 16 R_h/2| / max |R_h| = {worst[0]:.3f}, {worst[1]:.3f} (need <= "
          f"{args.richardson}); first {len(first)} rows' orders {min(first):.2f} .. {max(first):.2f} (need 4 +- "
          f"{args.order_tolerance})" + (": " + "; ".join(problems) if problems else ""))
    return not problems


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("mode", choices=["compare", "order"])
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpirun", default="", help="e.g. 'mpirun -np 2' (split on spaces)")
    parser.add_argument("--config", required=True)
    parser.add_argument("--steps", type=int, required=True)
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--within", type=float, default=1.5)
    parser.add_argument("--ratio-min", type=float, default=14)
    parser.add_argument("--ratio-max", type=float, default=20)
    parser.add_argument("--richardson", type=float, default=0.25)
    parser.add_argument("--first-rows", type=int, default=10)
    parser.add_argument("--order-tolerance", type=float, default=0.3)
    args = parser.parse_args()
    args.mpirun = args.mpirun.split()
    with tempfile.TemporaryDirectory() as work:
        ok = (compare if args.mode == "compare" else order)(args, pathlib.Path(work))
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
