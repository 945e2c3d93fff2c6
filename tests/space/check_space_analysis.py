#!/usr/bin/env python3
"""The analyses in 3-D (issue 24, "analysis"; docs/model.md, "3-D"): rigidity, the stability
advisor and the energy budget of 3-D runs, checked against numpy written from the formulas
in this file, never from apfsim's output.

    check_space_analysis.py rigidity --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        apfsim --check's rigidity rank and verdict against numpy's matrix_rank of the E x 3N
        rigidity matrix built here (row of edge (i, j): r_ij in i's columns, -r_ij in j's):
        the regular tetrahedron (rigid, rank 6), the octahedron's 12 edges (rigid, rank 12),
        a 3 x 3 x 3 grid with axis neighbours only (flexible) and with its face and body
        diagonals (rigid), two robots (rank 1 = N(N-1)/2, rigid), three collinear robots
        (rank 2 < 3: flexible); a 5 x 5 x 5 grid (125 robots) reported as not checked; a
        run of the flexible grid warns "not rigid" with numpy's rank.
    check_space_analysis.py stability ...
        the advisor's largest |lambda| and RK4 limit against numpy's eigenvalues of the 3-D
        right-hand side's Jacobian by central differences (the model written here: springs,
        dampers, both potentials, both laws) and the RK4 region's ray limits, on the
        tetrahedron (moving, k_d > 0) for the quadratic well and the navigation function
        with the gradient and the normalized law, and on a 2 x 2 x 2 grid (exact path), single
        integrators' (J_u - K) / c on the tetrahedron; a
        5 x 4 x 4 grid (80 robots: the Lanczos path) against numpy's omega_max^2, the
        largest eigenvalue of sym(K - J_u), the same lines on 1 and 3 ranks; a step above the
        limit refused with simulation.stability = "refuse" (exit 1, no rows), warned with
        "warn".
    check_space_analysis.py budget ...
        diagnostics.dat of 3-D runs (the tetrahedron, k_d > 0, both laws; RK4 on 1 and 3
        ranks, adaptive ARKode): E, the dissipation and the input power of each row against
        numpy's from Robot*.dat, the dissipated energy and the input work against numpy's
        integrals of the powers, the edge error, clearances and centroid distance; the
        budget residual max |R| / (|E(t_start)| + dissipated + |work|) small, and large when
        one term is left out (numpy's E without the springs, the residual without the
        dissipated energy); the residual small with the actuator limit, IMEX and single
        integrators, first-order with the step coupling; a checkpoint restarted on 2 ranks (diagnostics.dat the same bytes)
        and on 3 (the same rows to rounding); `apfsim_plot energy` on the 3-D run draws its
        figure.
Prints one line per check and "check_space_analysis MODE: P passed, F failed"; exit 1 on a failure.
"""
import argparse
import itertools
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from check_harness import ROOT, check, rows, run, summary_line  # noqa: E402

# the case's sphere world (configs/3d/case2_tetrahedron.cfg)
TARGET = np.array([2.5, 2.5, 1.0])
WORKSPACE = (np.zeros(3), 5.2)
OBSTACLE = (np.zeros(3), 1.5)
KAPPA = 1.6
TETRA = np.array([[-2.5, -4.0, -1.0], [-1.5, -4.0, -1.0], [-2.0, -3.1339745962155614, -1.0],
                  [-2.0, -3.7113248654051871, -0.18350341907227397]])


def vec(v):
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


def write_cfg(path, q0, edges, v0=None, potential="navigation", law="normalized", kd=0.0, ks=3000.0,
              rest="1.0", t_end=0.4, steps=800, stability="warn", diagnostics=False, every=1,
              integrator="rk4", extra=""):
    """A 3-D configuration: robots R0.. at q0 (velocities v0) with the given edges."""
    n = len(q0)
    v0 = np.zeros((n, 3)) if v0 is None else v0
    robots = ",\n".join(f'  {{ name = "R{k}"; position = {vec(q0[k])}; velocity = {vec(v0[k])}; mass = {1.0 + 0.25 * (k % 3)}; }}'
                        for k in range(n))
    edge_list = ", ".join(f'["R{i}", "R{j}"]' for i, j in edges)
    obstacles = f"obstacles = ( {{ center = {vec(OBSTACLE[0])}; radius = {OBSTACLE[1]}; }} );" \
        if potential == "navigation" else ""
    text = f"""simulation: {{ dimension = 3; t_end = {t_end}; steps = {steps}; integrator = "{integrator}";
  output_every = {every}; stability = "{stability}"; diagnostics = {str(diagnostics).lower()}; }};
potential: {{ type = "{potential}"; target = {vec(TARGET)}; kappa = {KAPPA};
  workspace = {{ center = {vec(WORKSPACE[0])}; radius = {WORKSPACE[1]}; }};
  {obstacles} }};
control: {{ law = "{law}"; gain = 5.0; damping = 3.0; }};
formation: {{ stiffness = {ks}; damping = {kd}; edges = ( {edge_list} ); rest_length = {'"initial"' if rest == "initial" else rest}; }};
{extra}
robots = (
{robots} );
"""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text)
    return path


def masses(n):
    return np.array([1.0 + 0.25 * (k % 3) for k in range(n)])


def grid(cols, rows_, layers, spacing=1.0, origin=(0.0, 0.0, 0.0)):
    """robot k = (layer rows + row) cols + col at origin + (col, row, layer) spacing"""
    return np.array([[origin[0] + c * spacing, origin[1] + r * spacing, origin[2] + l * spacing]
                     for l in range(layers) for r in range(rows_) for c in range(cols)])


def pairs_within(q, radius):
    return [(i, j) for i, j in itertools.combinations(range(len(q)), 2) if np.linalg.norm(q[i] - q[j]) < radius]


def apfsim_check(args, ranks, cfg):
    """apfsim --check CFG (on `ranks` ranks; 0: without mpiexec): its stdout, exit checked"""
    command = [args.mpiexec, args.np_flag, str(ranks)] if ranks else []
    command += [args.apfsim, "--check", str(cfg)]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    check(f"--check {Path(cfg).name} on {ranks or 1} rank(s): exit 0", done.returncode == 0,
          f"exit {done.returncode}\n{done.stderr[-1500:]}")
    return done.stdout


# ---- the model in numpy -------------------------------------------------------------------

def grad_phi(q, potential):
    """grad phi at q (one robot), phi the quadratic well or the Koditschek-Rimon function"""
    g = q - TARGET
    if potential == "quadratic":
        return g
    gamma = g @ g
    c0, r0 = WORKSPACE
    c1, r1 = OBSTACLE
    b0, b1 = r0 ** 2 - (q - c0) @ (q - c0), (q - c1) @ (q - c1) - r1 ** 2
    beta = b0 * b1
    grad_beta = -2 * (q - c0) * b1 + 2 * (q - c1) * b0
    s = gamma ** KAPPA + beta
    return 2 * g * s ** (-1 / KAPPA) - gamma / KAPPA * s ** (-1 / KAPPA - 1) * (2 * KAPPA * gamma ** (KAPPA - 1) * g + grad_beta)


def phi(q, potential):
    g = q - TARGET
    gamma = g @ g
    if potential == "quadratic":
        return 0.5 * gamma
    c0, r0 = WORKSPACE
    c1, r1 = OBSTACLE
    beta = (r0 ** 2 - (q - c0) @ (q - c0)) * ((q - c1) @ (q - c1) - r1 ** 2)
    return gamma / (gamma ** KAPPA + beta) ** (1 / KAPPA)


def control(q, potential, law, gain=5.0):
    w = grad_phi(q, potential)
    return gain * (-w / np.linalg.norm(w)) if law == "normalized" else -gain * w


def rhs(y, model):
    """dy/dt of the 3-D double integrators, y = (x, y, z, vx, vy, vz) per robot"""
    n = len(model["m"])
    s = y.reshape(n, 6)
    q, v = s[:, :3], s[:, 3:]
    f = np.zeros((n, 3))
    for (i, j), d in zip(model["edges"], model["rest"]):
        r = q[i] - q[j]
        mag = model["ks"] * (r @ r - d * d) + model["kd"] * 2 * r @ (v[i] - v[j])
        f[i] += mag * r
        f[j] -= mag * r
    u = np.array([control(q[k], model["potential"], model["law"]) for k in range(n)])
    a = (u - 3.0 * v - f) / model["m"][:, None]
    return np.concatenate([v, a], axis=1).reshape(-1)


def jacobian(y, model):
    """the right-hand side's Jacobian by central differences"""
    J = np.zeros((len(y), len(y)))
    for c in range(len(y)):
        h = 1e-6 * (1 + abs(y[c]))
        plus, minus = y.copy(), y.copy()
        plus[c] += h
        minus[c] -= h
        J[:, c] = (rhs(plus, model) - rhs(minus, model)) / (2 * h)
    return J


def rk4_ray_limit(lam):
    """the largest h with |R(h lambda)| <= 1 from 0 on, R = 1 + z + z^2/2 + z^3/6 + z^4/24 (a
    growing mode's real part taken as 0)"""
    re, im = min(lam.real, 0.0), lam.imag
    mag = abs(complex(re, im))
    if mag < 1e-9:
        return np.inf
    u = complex(re, im) / mag
    t = np.arange(1, 30001) * 0.002
    z = t * u
    R = np.abs(1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24) ** 2
    out = np.flatnonzero(R > 1 + 1e-12)
    if len(out) == 0:
        return np.inf
    lo, hi = (t[out[0] - 1] if out[0] > 0 else 0.0), t[out[0]]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        z = mid * u
        if abs(1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24) ** 2 > 1 + 1e-12:
            hi = mid
        else:
            lo = mid
    return lo / mag


def model_of(q0, edges, potential, law, kd=0.0, ks=3000.0, rest=None):
    n = len(q0)
    rest = [np.linalg.norm(q0[i] - q0[j]) for i, j in edges] if rest is None else [rest] * len(edges)
    return dict(m=masses(n), edges=edges, rest=rest, ks=ks, kd=kd, potential=potential, law=law)


def number(pattern, text):
    found = re.search(pattern, text)
    return float(found.group(1)) if found else float("nan")


# ---- modes ----------------------------------------------------------------------------------

def rigidity_matrix(q, edges):
    R = np.zeros((len(edges), 3 * len(q)))
    for e, (i, j) in enumerate(edges):
        R[e, 3 * i:3 * i + 3] = q[i] - q[j]
        R[e, 3 * j:3 * j + 3] = q[j] - q[i]
    return R


def mode_rigidity(args):
    out = Path(args.out)
    octahedron = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float) + [0, 0, 0.5]
    octa_edges = [(i, j) for i, j in itertools.combinations(range(6), 2) if i // 2 != j // 2]
    cube = grid(3, 3, 3, origin=(-1.0, -1.0, -1.0))
    cases = [("tetrahedron", TETRA, list(itertools.combinations(range(4), 2)), True),
             ("octahedron", octahedron, octa_edges, True),
             ("grid_axis", cube, pairs_within(cube, 1.1), False),
             ("grid_diagonals", cube, pairs_within(cube, 1.8), True),
             ("two", TETRA[:2], [(0, 1)], True),
             ("collinear", np.array([[0.0, 0.0, 0.5], [1.0, 0.0, 0.5], [2.0, 0.0, 0.5]]), [(0, 1), (1, 2), (0, 2)], False)]
    for name, q, edges, rigid in cases:
        n = len(q)
        rank = int(np.linalg.matrix_rank(rigidity_matrix(q, edges)))
        full = 3 * n - 6 if n >= 3 else n * (n - 1) // 2
        check(f"{name}: numpy's rank {rank} vs the full {full}: {'rigid' if rigid else 'flexible'} as expected",
              (rank == full) == rigid)
        text = apfsim_check(args, 0, write_cfg(out / f"{name}.cfg", q, edges, potential="quadratic", rest="initial"))
        line = next((l for l in text.splitlines() if l.startswith("# rigidity:")), "")
        got = number(r"rank (\d+)", line)
        verdict = "infinitesimally rigid" in line if rigid else "NOT rigid" in line
        check(f"{name}: apfsim's rank {got:g} = numpy's {rank}, verdict {'rigid' if rigid else 'not rigid'}",
              got == rank and verdict, line)
        formula = "3N - 6" if n >= 3 else "N(N-1)/2"
        check(f"{name}: the full rank named {formula} = {full}", formula in line and (rigid or f"= {full}" in line), line)
    # above the SVD's size: not checked in 3-D (no counting test)
    big = grid(5, 5, 5, spacing=0.8, origin=(-1.6, -1.6, -1.6))
    text = apfsim_check(args, 0, write_cfg(out / "big.cfg", big, pairs_within(big, 0.9), potential="quadratic",
                                           rest="initial"))
    check("125 robots: rigidity not checked in 3-D", "rigidity: not checked in 3-D above 100 robots" in text,
          text[-800:])
    # a run of the flexible grid warns, with the rank
    cfg = write_cfg(out / "warn.cfg", cube, pairs_within(cube, 1.1), potential="quadratic", rest="initial",
                    t_end=0.01, steps=10)
    done = run(args, 2, cfg, out / "warn")
    rank = int(np.linalg.matrix_rank(rigidity_matrix(cube, pairs_within(cube, 1.1))))
    check("a run of the flexible grid warns with numpy's rank",
          f"not rigid (rank {rank} of its rigidity matrix < 3N - 6 = 75)" in done.stderr, done.stderr[-800:])


def advisor_case(args, out, name, q0, edges, v0, potential, law, kd, ranks=0, ks=3000.0):
    """the exact path's |lambda|_max and RK4 limit against numpy's"""
    cfg = write_cfg(out / f"{name}.cfg", q0, edges, v0=v0, potential=potential, law=law, kd=kd, ks=ks, rest="initial")
    text = apfsim_check(args, ranks, cfg)
    model = model_of(q0, edges, potential, law, kd=kd, ks=ks)
    y0 = np.concatenate([q0, v0], axis=1).reshape(-1)
    lam = np.linalg.eigvals(jacobian(y0, model))
    rho = np.abs(lam).max()
    h_rk4 = min(rk4_ray_limit(x) for x in lam)
    got_rho = number(r"largest \|lambda\| = (\S+) /s", text)
    got_h = number(r"the limit (\S+) \(rk4, stage\)", text)
    check(f"{name} ({potential}, {law}, k_d = {kd}): |lambda|_max {got_rho:.6g} vs numpy's {rho:.6g}",
          abs(got_rho - rho) <= 2e-5 * rho, text[-600:])
    check(f"{name}: RK4 limit {got_h:.6g} vs numpy's ray limits' {h_rk4:.6g}", abs(got_h - h_rk4) <= 1e-4 * h_rk4,
          text[-600:])
    check(f"{name}: the exact spectrum of {6 * len(q0)} x {6 * len(q0)}",
          f"exact spectrum (LAPACK dgeev, {6 * len(q0)} x {6 * len(q0)})" in text, text[-600:])
    return rho, h_rk4


def mode_stability(args):
    out = Path(args.out)
    rng = np.random.default_rng(24)
    tetra_edges = list(itertools.combinations(range(4), 2))
    v0 = rng.normal(scale=0.3, size=(4, 3))
    for potential, law in (("quadratic", "gradient"), ("quadratic", "normalized"), ("navigation", "gradient"),
                           ("navigation", "normalized")):
        advisor_case(args, out, f"tetra_{potential}_{law}", TETRA, tetra_edges, v0, potential, law, kd=20.0)
        # soft springs: the potential's Hessian and the law's Jacobian set the spectrum
        advisor_case(args, out, f"soft_{potential}_{law}", TETRA, tetra_edges, v0, potential, law, kd=0.5, ks=0.5)
    small = grid(2, 2, 2, spacing=0.8, origin=(-3.0, -3.0, -0.5))
    advisor_case(args, out, "grid_2x2x2", small, pairs_within(small, 1.2), rng.normal(scale=0.2, size=(8, 3)),
                 "navigation", "gradient", kd=5.0)
    single_case(args, out, tetra_edges)
    lanczos_case(args, out, "lanczos", 3000.0)
    lanczos_case(args, out, "lanczos_soft", 1.0)   # where J_u counts
    refuse_and_warn(args, out, tetra_edges, v0)


def single_case(args, out, edges):
    """single integrators dq/dt = (u - f) / c: the exact path's (J_u - K) / c, 3N x 3N, against
    numpy's eigenvalues of the central-difference Jacobian of that right-hand side"""
    sets = [f'robots[{k}].model="single_integrator"' for k in range(4)]
    cfg = write_cfg(out / "single.cfg", TETRA, edges, potential="navigation", law="normalized", ks=30.0,
                    rest="initial")
    command = [args.apfsim, "--check"] + [x for s in sets for x in ("--set", s)] + [str(cfg)]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    text = done.stdout
    model = model_of(TETRA, edges, "navigation", "normalized", ks=30.0)

    def single_rhs(q):
        y = np.concatenate([q.reshape(4, 3), np.zeros((4, 3))], axis=1).reshape(-1)
        a = rhs(y, model).reshape(4, 6)[:, 3:]          # (u - f) / m at v = 0
        return (a * model["m"][:, None] / 3.0).reshape(-1)  # (u - f) / c
    q0 = TETRA.reshape(-1)
    J = np.zeros((12, 12))
    for c in range(12):
        h = 1e-6 * (1 + abs(q0[c]))
        plus, minus = q0.copy(), q0.copy()
        plus[c] += h
        minus[c] -= h
        J[:, c] = (single_rhs(plus) - single_rhs(minus)) / (2 * h)
    lam = np.linalg.eigvals(J)
    rho, h_rk4 = np.abs(lam).max(), min(rk4_ray_limit(x) for x in lam)
    got_rho = number(r"largest \|lambda\| = (\S+) /s", text)
    got_h = number(r"the limit (\S+) \(rk4, stage\)", text)
    check(f"single integrators in 3-D: (J_u - K) / c of 12 x 12, |lambda|_max {got_rho:.6g} vs numpy's {rho:.6g}, "
          f"RK4 limit {got_h:.6g} vs {h_rk4:.6g}",
          done.returncode == 0 and "(J_u - K) / c (LAPACK dgeev, 12 x 12)" in text
          and abs(got_rho - rho) <= 2e-5 * rho and abs(got_h - h_rk4) <= 1e-4 * h_rk4, text[-600:] + done.stderr[-600:])


def lanczos_case(args, out, name, ks):
    """the Lanczos path: 80 robots, quadratic well and normalized law (J_u = -k_f (I - n n^T) / |q - q_T|)"""
    q = grid(5, 4, 4, spacing=0.9, origin=(-3.0, -2.0, -1.0))
    edges = pairs_within(q, 1.3)
    cfg = write_cfg(out / f"{name}.cfg", q, edges, potential="quadratic", law="normalized", ks=ks, rest="initial")
    text1 = apfsim_check(args, 0, cfg)
    text3 = apfsim_check(args, 3, cfg)
    model = model_of(q, edges, "quadratic", "normalized", ks=ks)
    J = jacobian(np.concatenate([q, np.zeros_like(q)], axis=1).reshape(-1), model)
    n = len(q)
    pos = np.array([6 * k + c for k in range(n) for c in range(3)])
    B = J[np.ix_(pos + 3, pos)]              # dv/dq = M^-1 (J_u - K)
    m3 = np.repeat(masses(n), 3)
    S = -(m3[:, None] * B)                    # K - J_u
    S = 0.5 * (S + S.T) / np.sqrt(np.outer(m3, m3))
    omega = np.sqrt(np.linalg.eigvalsh(S).max())
    got = number(r"omega_max = (\S+) rad/s", text1)
    check(f"{name} (80 robots, k_s = {ks:g}): omega_max {got:.6g} vs numpy's sqrt(max eig sym(K - J_u)) {omega:.6g}",
          abs(got - omega) <= 1e-5 * omega, text1[-800:])
    check(f"{name}: Lanczos on the 240 x 240 stiffness", "Lanczos" in text1 and "240 x 240" in text1, text1[-800:])
    pick = lambda t: [l for l in t.splitlines() if l.startswith(("# stability", "# largest"))]  # noqa: E731
    check(f"{name}: the same report on 1 and 3 ranks", pick(text1) == pick(text3) and len(pick(text1)) >= 3,
          "\n".join(pick(text1) + pick(text3)))


def refuse_and_warn(args, out, tetra_edges, v0):
    # a step above the limit: refused, or warned
    _, h_rk4 = advisor_case(args, out, "tetra_refuse_ref", TETRA, tetra_edges, v0, "navigation", "normalized", kd=20.0)
    steps = int(0.4 / (1.25 * h_rk4))
    cfg = write_cfg(out / "refuse.cfg", TETRA, tetra_edges, v0=v0, kd=20.0, rest="initial", steps=steps,
                    stability="refuse")
    done = run(args, 2, cfg, out / "refuse", expect=1)
    check(f"h = {0.4 / steps:.4g} > {h_rk4:.4g} refused",
          "exceeds the largest stable step" in done.stderr and 'simulation.stability = "refuse"' in done.stderr,
          done.stderr[-800:])
    check("refused: no rows written", not any((out / "refuse").glob("Robot*.dat")))
    cfg = write_cfg(out / "warned.cfg", TETRA, tetra_edges, v0=v0, kd=20.0, rest="initial", steps=steps,
                    stability="warn", t_end=0.4)
    command = [args.apfsim, "-q", "--overwrite", "-o", str(out / "warned"), "--set", "simulation.t_end=0.02",
               "--set", f"simulation.steps={max(1, int(0.02 / (1.25 * h_rk4)))}", str(cfg)]
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
    check("warn: the run warns of the step", "warning:" in done.stderr and "exceeds the largest stable step" in done.stderr,
          done.stderr[-800:])


def robot_states(directory, n):
    data = [rows(Path(directory) / f"RobotR{k}.dat") for k in range(n)]
    t = data[0][:, 0]
    q = np.stack([d[:, [1, 3, 5]] for d in data], axis=1)
    v = np.stack([d[:, [2, 4, 6]] for d in data], axis=1)
    return t, q, v


DIAG = ["t", "E", "dissipation", "dissipated", "max_edge_error", "min_obstacle_clearance",
        "min_workspace_clearance", "centroid_distance", "input_power", "input_work", "budget_residual"]


def budget_case(args, out, name, law, ranks=1, integrator="rk4", extra="", tolerance=1e-8):
    rng = np.random.default_rng(7)
    edges = list(itertools.combinations(range(4), 2))
    v0 = rng.normal(scale=0.3, size=(4, 3))
    kd = 20.0
    cfg = write_cfg(out / f"{name}.cfg", TETRA, edges, v0=v0, potential="navigation", law=law, kd=kd, rest="1.0",
                    t_end=1.0, steps=2000, stability="ignore", diagnostics=True, every=1, integrator=integrator,
                    extra=extra)
    run(args, ranks, cfg, out / name)
    d = dict(zip(DIAG, rows(out / name / "diagnostics.dat").T))
    t, q, v = robot_states(out / name, 4)
    check(f"{name}: diagnostics.dat's rows at the trajectory's", len(d["t"]) == len(t) and np.allclose(d["t"], t))
    m = masses(4)
    kinetic = 0.5 * (m[None, :] * (v ** 2).sum(axis=2)).sum(axis=1)
    C = np.stack([((q[:, i] - q[:, j]) ** 2).sum(axis=1) - 1.0 for i, j in edges], axis=1)
    Cd = np.stack([2 * ((q[:, i] - q[:, j]) * (v[:, i] - v[:, j])).sum(axis=1) for i, j in edges], axis=1)
    springs = 0.25 * 3000.0 * (C ** 2).sum(axis=1)
    potential = 5.0 * np.array([[phi(x, "navigation") for x in row] for row in q]).sum(axis=1) \
        if law == "gradient" else 0
    E = kinetic + springs + potential
    dissipation = 3.0 * (v ** 2).sum(axis=(1, 2)) + 0.5 * kd * (Cd ** 2).sum(axis=1)
    input_power = np.array([sum(control(x, "navigation", "normalized") @ w for x, w in zip(qr, vr))
                            for qr, vr in zip(q, v)]) if law == "normalized" else np.zeros_like(t)
    scale = np.abs(E).max()
    check(f"{name}: E = kinetic + springs{' + k_f phi' if law == 'gradient' else ''} as numpy's (1e-10)",
          np.abs(d["E"] - E).max() <= 1e-10 * scale, f"{np.abs(d['E'] - E).max():.3g}")
    check(f"{name}: dissipation c|v|^2 + (k_d/2) Cd^2 as numpy's (1e-10)",
          np.abs(d["dissipation"] - dissipation).max() <= 1e-10 * dissipation.max(),
          f"{np.abs(d['dissipation'] - dissipation).max():.3g}")
    check(f"{name}: input power u . v as numpy's (1e-10)",
          np.abs(d["input_power"] - input_power).max() <= 1e-10 * max(1.0, np.abs(input_power).max()))
    # the integrals of the powers (Simpson's rule over the rows: uniform, an even count of intervals)
    k = (len(t) - 1) // 2 * 2
    def simpson(y):
        h = t[1] - t[0]
        return h / 3 * (y[0] + 4 * y[1:k:2].sum() + 2 * y[2:k - 1:2].sum() + y[k])
    check(f"{name}: dissipated = integral of the dissipation (Simpson, 1e-6)",
          abs(d["dissipated"][k] - simpson(dissipation)) <= 1e-6 * d["dissipated"][k],
          f"{d['dissipated'][k]} vs {simpson(dissipation)}")
    check(f"{name}: input work = integral of the input power (Simpson, 1e-6)",
          abs(d["input_work"][k] - simpson(input_power)) <= 1e-6 * max(1.0, abs(d["input_work"][k])))
    edge_error = np.abs(np.sqrt(C + 1.0) - 1.0).max(axis=1)
    clear_obstacle = (np.linalg.norm(q - OBSTACLE[0], axis=2) - OBSTACLE[1]).min(axis=1)
    clear_workspace = (WORKSPACE[1] - np.linalg.norm(q - WORKSPACE[0], axis=2)).min(axis=1)
    centroid = np.linalg.norm(q.mean(axis=1) - TARGET, axis=1)
    check(f"{name}: edge error, clearances, centroid distance in R^3 as numpy's (1e-12)",
          all(np.abs(d[c] - x).max() <= 1e-12 * max(1.0, np.abs(x).max()) for c, x in
              (("max_edge_error", edge_error), ("min_obstacle_clearance", clear_obstacle),
               ("min_workspace_clearance", clear_workspace), ("centroid_distance", centroid))))
    energy_scale = abs(d["E"][0]) + d["dissipated"][-1] + abs(d["input_work"][-1])
    relative = np.abs(d["E"] - d["E"][0] + d["dissipated"] - d["input_work"]).max() / energy_scale
    check(f"{name}: the budget residual {relative:.3g} <= {tolerance:g} (relative)", relative <= tolerance)
    check(f"{name}: the file's residual column is E - E0 + dissipated - work",
          np.abs(d["budget_residual"] - (d["E"] - d["E"][0] + d["dissipated"] - d["input_work"])).max()
          <= 1e-12 * energy_scale)
    # a wrong budget shows: a term left out
    no_springs = np.abs((E - springs) - (E - springs)[0] + d["dissipated"] - d["input_work"]).max() / energy_scale
    no_dissipated = np.abs(d["E"] - d["E"][0] - d["input_work"]).max() / energy_scale
    check(f"{name}: without the springs' energy the residual is {no_springs:.3g} (> 1e-5)", no_springs > 1e-5)
    check(f"{name}: without the dissipated energy the residual is {no_dissipated:.3g} (> 1e-3)", no_dissipated > 1e-3)
    return d


def mode_budget(args):
    out = Path(args.out)
    one = budget_case(args, out, "normalized_1", "normalized", ranks=1)
    three = budget_case(args, out, "normalized_3", "normalized", ranks=3)
    check("1 and 3 ranks: the same rows to rounding (1e-9)",
          all(np.abs(one[c] - three[c]).max() <= 1e-9 * max(1.0, np.abs(one[c]).max()) for c in DIAG))
    budget_case(args, out, "gradient", "gradient", ranks=2)
    budget_case(args, out, "arkode", "normalized", ranks=2, integrator="arkode",
                extra='arkode: { method = "ARKODE_DORMAND_PRINCE_7_4_5"; adaptive = true; rtol = 1e-8; atol = 1e-10; };', tolerance=1e-6)
    # the 3-D pass's other variants (the actuator limit, the step coupling, IMEX, single
    # integrators): their powers close the budget too
    for name, sets, kd, tolerance in (
            ("limit", ["control.max_acceleration=8.0"], 20.0, 1e-8),
            # the held scheme's own error, first order (docs/model.md, "Robot models")
            ("step", ['simulation.coupling="step"', "formation.stiffness=300.0"], 2.0, 1e-3),
            ("imex", ['simulation.integrator="arkode"', "arkode.imex=true",
                      'arkode.method="ARKODE_ARK436L2SA_ERK_6_3_4"'], 2.0, 1e-6),
            ("single", [f'robots[{k}].model="single_integrator"' for k in range(4)] + ["formation.stiffness=300.0"],
             0.0, 1e-8)):
        v0 = np.zeros((4, 3)) if name == "single" else np.random.default_rng(7).normal(scale=0.3, size=(4, 3))
        cfg = write_cfg(out / f"{name}.cfg", TETRA, list(itertools.combinations(range(4), 2)), v0=v0, kd=kd,
                        rest="1.0", t_end=1.0, steps=2000, stability="ignore", diagnostics=True)
        run(args, 2, cfg, out / name, *sets)
        d = dict(zip(DIAG, rows(out / name / "diagnostics.dat").T))
        scale = abs(d["E"][0]) + d["dissipated"][-1] + abs(d["input_work"][-1])
        relative = np.abs(d["budget_residual"]).max() / scale
        check(f"{name} in 3-D: the budget residual {relative:.3g} <= {tolerance:g} (relative), the dissipated "
              f"energy {d['dissipated'][-1]:.4g} > 0", relative <= tolerance and d["dissipated"][-1] > 0)
    # a checkpoint of the budget (its integrals): restarted on 2 ranks the same bytes, on 3 the
    # same rows to rounding
    import shutil
    cfg = out / "normalized_1.cfg"
    run(args, 2, cfg, out / "whole", "simulation.checkpoint_every=1500")
    whole = (out / "whole" / "diagnostics.dat").read_bytes()
    for ranks in (2, 3):
        copy = out / f"restart{ranks}"
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(out / "whole", copy)
        done = subprocess.run([args.mpiexec, args.np_flag, str(ranks), args.apfsim, "-q", "--restart",
                               str(copy / "checkpoint.bin")], cwd=ROOT, capture_output=True, text=True, timeout=300)
        check(f"budget restart on {ranks} ranks: exit 0", done.returncode == 0, done.stderr[-1500:])
        summary = (copy / "summary.json").read_text()
        check(f"budget restart on {ranks} ranks: from step 1500", '"start_step": 1500' in summary, summary[:400])
        again = (copy / "diagnostics.dat").read_bytes()
        if ranks == 2:
            check("budget restart on 2 ranks: diagnostics.dat byte-identical to the whole run's", again == whole)
        else:
            a, b = rows(out / "whole" / "diagnostics.dat"), rows(copy / "diagnostics.dat")
            check("budget restart on 3 ranks: the same rows to rounding (1e-9)",
                  a.shape == b.shape and np.all(np.abs(a - b) <= 1e-9 * np.maximum(1.0, np.abs(a).max(axis=0))))
    # the figure
    png = out / "energy.png"
    png.unlink(missing_ok=True)
    done = subprocess.run([sys.executable, "-m", "apfsim_plot", "energy", str(out / "normalized_3"), "-o", str(png)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    check("apfsim_plot energy on the 3-D run: exit 0 and a figure",
          done.returncode == 0 and png.is_file() and png.stat().st_size > 1000, done.stderr[-800:])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["rigidity", "stability", "budget"])
    ap.add_argument("--apfsim", required=True)
    ap.add_argument("--mpiexec", required=True)
    ap.add_argument("--np-flag", default="-n")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    {"rigidity": mode_rigidity, "stability": mode_stability, "budget": mode_budget}[args.mode](args)
    return summary_line("check_space_analysis", args.mode)


if __name__ == "__main__":
    sys.exit(main())
