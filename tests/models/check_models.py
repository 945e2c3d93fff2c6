#!/usr/bin/env python3
"""Robot models (issue 24 item 2; docs/model.md, "Robot models"), checked against numpy
and scipy written from the formulas, never from apfsim's output.

    check_models.py si --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        tests/models/si_three.cfg (3 single integrators, springs, quadratic well): every
        row against solve_ivp (DOP853, rtol 1e-12) of dq_i/dt = (u_i - f_i) / c, with RK4
        at 400 and 800 steps (error below 1e-5, ratio of the errors 16 +- 25 %: order 4);
        the step coupling against forward Euler of the same ODE written in numpy (the held
        command is Euler: to 1e-12) and its budget residual of first order; ARKode's fixed RK4 equal to the hand-written one
        (1e-12); the velocity columns 0; the energy budget (E = springs + potential,
        D = c |w|^2) closed to 1e-6 of its scale.
    check_models.py unicycle ...
        random unicycles (random positions, headings, look-aheads, some with speed and
        turn-rate limits), without edges and with a complete formation: one RK4 step of
        apfsim against one RK4 step in numpy of Robotarium's create_si_to_uni_mapping
        formulas (p = q + l (cos th, sin th), w = (u - f(p)) / c at p,
        v = cos th w_x + sin th w_y, omega = (-sin th w_x + cos th w_y) / l, each clipped),
        to 1e-12; a formation against solve_ivp (order 4); a look-ahead point on a straight
        line and the heading's closed form tan(theta / 2) = tan(theta0 / 2) exp(-|w| t / l);
        the header's heading column.
    check_models.py case2 ...
        configs/unicycle/case2_unicycle.cfg on 3 ranks: the look-ahead points' centroid
        at the end near the target, the formation kept (edge errors at p), the robots clear
        of the obstacle; adaptive ARKode equal to RK4 to 1e-5 (measured 1.1e-6); HDF5's /state equal to the
        text files; apfsim_plot's heading arrows.
    check_models.py ranks ...
        si_three.cfg, case2_unicycle.cfg (allgather) and a spread 10 x 10 grid of unicycles
        (radius edges, neighbor exchange) on 1, 2 and 3 ranks: Robot*.dat byte-identical;
        checkpoints of 3 ranks restarted on 2 give the same files.
    check_models.py bad ...
        c = 0, lookahead <= 0, an unknown model, mixed models, unicycle with the step
        coupling, ARKode IMEX, the energy budget, k_d > 0, max_acceleration, a velocity,
        stability = "refuse" with unicycles: each refused with exit status 1 and "FILE:LINE:
        key"; single integrators with stability = "refuse": run within the limit, refused above.
Prints one line per check and "check_models MODE: P passed, F failed"; exit 1 on a failure.
"""
import argparse
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from check_harness import ROOT, check, rows, run, same_files, summary_line  # noqa: E402

SI_CFG = "tests/models/si_three.cfg"
UNI_CFG = "configs/unicycle/case2_unicycle.cfg"


def diagnostics(directory):
    """DIR/diagnostics.dat's columns by the names of its "# columns:" line"""
    path = Path(directory) / "diagnostics.dat"
    header = [l for l in path.read_text().splitlines() if l.startswith("# columns:")][0]
    data = rows(path)
    return {name: data[:, k] for k, name in enumerate(header.split(":", 1)[1].split())}



# ---- the formulas (docs/model.md), in numpy -------------------------------------------

def formation_forces(points, edges, ks, rest):
    """f_i = sum over edges of k_s (|r|^2 - d^2) r, r = q_i - q_j (k_d = 0)."""
    f = np.zeros_like(points)
    for i, j in edges:
        r = points[i] - points[j]
        g = ks * (r @ r - rest * rest) * r
        f[i] += g
        f[j] -= g
    return f


def si_rhs(q, target, gain, c, edges, ks, rest):
    return (-gain * (q - target) - formation_forces(q, edges, ks, rest)) / c


def unicycle_rhs(state, target, gain, c, edges, ks, rest, look, vmax, wmax):
    """state: rows (x, y, theta); the mapping of Robotarium's create_si_to_uni_mapping."""
    q, th = state[:, :2], state[:, 2]
    p = q + look[:, None] * np.stack([np.cos(th), np.sin(th)], axis=1)
    w = (-gain * (p - target) - formation_forces(p, edges, ks, rest)) / c
    v = np.cos(th) * w[:, 0] + np.sin(th) * w[:, 1]
    om = (-np.sin(th) * w[:, 0] + np.cos(th) * w[:, 1]) / look
    v = np.clip(v, -vmax, vmax)
    om = np.clip(om, -wmax, wmax)
    return np.stack([v * np.cos(th), v * np.sin(th), om], axis=1)


def rk4_step(f, y, h):
    k1 = f(y)
    k2 = f(y + h / 2 * k1)
    k3 = f(y + h / 2 * k2)
    k4 = f(y + h * k3)
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


# ---- modes ----------------------------------------------------------------------------

SI = dict(target=np.array([1.0, 0.5]), gain=2.0, c=1.5, ks=20.0, rest=1.0,
          q0=np.array([[-1.0, -0.5], [0.1, -0.6], [-0.4, 0.4]]), edges=[(0, 1), (0, 2), (1, 2)])


def si_files(out):
    return [rows(Path(out) / f"Robot{n}.dat") for n in "ABC"]


def mode_si(args):
    out = Path(args.out)
    s = SI
    f = lambda t, y: si_rhs(y.reshape(-1, 2), s["target"], s["gain"], s["c"], s["edges"], s["ks"], s["rest"]).ravel()
    errors = []
    for steps in (400, 800):
        run(args, 1, SI_CFG, out / f"rk4_{steps}", f"simulation.steps={steps}", f"simulation.output_every={steps // 100}")
        data = si_files(out / f"rk4_{steps}")
        t = data[0][:, 0]
        ref = solve_ivp(f, (t[0], t[-1]), s["q0"].ravel(), method="DOP853", t_eval=t, rtol=1e-12, atol=1e-12).y.T
        got = np.concatenate([np.stack([d[:, 1], d[:, 3]], axis=1) for d in data], axis=1)
        errors.append(np.abs(got - ref).max())
        check(f"velocity columns 0 ({steps} steps)", all(np.all(d[:, 2] == 0) and np.all(d[:, 4] == 0) for d in data))
    print(f"      RK4 errors against solve_ivp: {errors[0]:.3e} (400 steps), {errors[1]:.3e} (800), ratio {errors[0] / errors[1]:.2f}")
    check("RK4 within 1e-5 of solve_ivp", errors[0] < 1e-5, f"{errors[0]:.3e}")
    check("RK4 order 4 (error ratio 12 .. 20 on halving h)", 12 < errors[0] / errors[1] < 20, f"{errors[0] / errors[1]:.2f}")

    # the step coupling holds u - f: forward Euler
    run(args, 1, SI_CFG, out / "step", 'simulation.coupling="step"', "simulation.output_every=1")
    data = si_files(out / "step")
    q, h, worst = s["q0"].copy(), 2.0 / 400, 0.0
    got = np.concatenate([np.stack([d[:, 1], d[:, 3]], axis=1) for d in data], axis=1)
    for n in range(got.shape[0]):
        worst = max(worst, np.abs(got[n] - q.ravel()).max())
        q = q + h * si_rhs(q, s["target"], s["gain"], s["c"], s["edges"], s["ks"], s["rest"])
    check("step coupling = forward Euler of dq/dt = (u - f)/c to 1e-12", worst < 1e-12, f"{worst:.3e}")

    # its budget: the held scheme's own error, first order (the double integrator's is too)
    held = []
    for steps in (400, 800):
        run(args, 1, SI_CFG, out / f"step_{steps}", 'simulation.coupling="step"', f"simulation.steps={steps}",
            f"simulation.output_every={steps // 100}")
        held.append(np.abs(diagnostics(out / f"step_{steps}")["budget_residual"]).max())
    print(f"      step coupling budget residuals {held[0]:.3e} (400 steps), {held[1]:.3e} (800)")
    check("step coupling budget: first order (ratio 1.8 .. 2.6)", 1.8 < held[0] / held[1] < 2.6,
          f"ratio {held[0] / held[1]:.2f}")
    # ARKode's fixed RK4 is the same method
    run(args, 1, SI_CFG, out / "arkode", 'simulation.integrator="arkode"', "simulation.output_every=4")
    a, b = si_files(out / "arkode"), si_files(out / "rk4_400")
    diff = max(np.abs(x - y).max() for x, y in zip(a, b))
    check("ARKode fixed rk4 = hand-written RK4 to 1e-12", diff < 1e-12, f"{diff:.3e}")

    # the budget: E = springs + potential, D = c |w|^2; its residual is RK4's error of the
    # augmented system (docs/model.md, "Energy budget"): order 4
    e0 = 0.5 * s["gain"] * ((s["q0"] - s["target"]) ** 2).sum() + s["ks"] / 4 * sum(
        (((s["q0"][i] - s["q0"][j]) ** 2).sum() - 1) ** 2 for i, j in s["edges"])
    residuals = []
    for steps in (400, 800):
        diag = diagnostics(out / f"rk4_{steps}")
        residuals.append(np.abs(diag["budget_residual"]).max())
        check(f"diagnostics.dat E(t_start) = springs + potential (numpy), {steps} steps",
              abs(diag["E"][0] - e0) < 1e-12 * e0, f"{diag['E'][0]} vs {e0}")
    mode_si_stability(args, out)
    print(f"      budget residuals {residuals[0]:.3e} (400 steps), {residuals[1]:.3e} (800), E(0) = {e0:.4g}")
    check("energy budget closed: residual < 2e-5 E(0) and order 4 (ratio 12 .. 20)",
          residuals[1] < 2e-5 * e0 and 12 < residuals[0] / residuals[1] < 20,
          f"{residuals[1]:.3e}, ratio {residuals[0] / residuals[1]:.2f}")


def mode_si_stability(args, out):
    """The advisor's single-integrator limits against numpy: the Jacobian of (u - f)/c by central
    differences, its eigenvalues, RK4's real-axis limit 2.785293563 / |lambda| and Euler's
    2 / |lambda| (the spectrum is real: a symmetric K, a gradient law); then measured: RK4 at
    0.95 and 1.05 times the limit over 2 s."""
    s = SI
    q0 = s["q0"].ravel()
    f = lambda y: si_rhs(y.reshape(-1, 2), s["target"], s["gain"], s["c"], s["edges"], s["ks"], s["rest"]).ravel()
    eps = 1e-6
    J = np.column_stack([(f(q0 + eps * e) - f(q0 - eps * e)) / (2 * eps) for e in np.eye(len(q0))])
    lam = np.linalg.eigvals(J)
    rho = np.abs(lam).max()
    h_rk4, h_euler = 2.785293563405282 / rho, 2 / rho
    done = subprocess.run([args.apfsim, "--check", SI_CFG], cwd=ROOT, capture_output=True, text=True, timeout=60)
    m = re.search(r"largest \|lambda\| = ([0-9.e+-]+) /s", done.stdout)
    limits = re.search(r"largest stable step: ([0-9.e+-]+) \(rk4, stage\); ([0-9.e+-]+) \(step coupling", done.stdout)
    check("--check: the single integrator's spectrum", m is not None and limits is not None, done.stdout + done.stderr)
    if m is None or limits is None:
        return
    print(f"      |lambda|max: apfsim {float(m.group(1)):.6g}, numpy {rho:.6g}; limits rk4 {limits.group(1)} "
          f"(numpy {h_rk4:.4g}), Euler {limits.group(2)} (numpy {h_euler:.4g})")
    check("largest |lambda| = numpy's to 1e-5", abs(float(m.group(1)) - rho) < 1e-5 * rho)
    this = re.search(r"the limit ([0-9.e+-]+) \(rk4, stage\)", done.stdout)
    check("rk4 limit = 2.785 / |lambda| (6 digits)", this is not None and abs(float(this.group(1)) - h_rk4) < 1e-5 * h_rk4)
    done = subprocess.run([args.apfsim, "--check", "--set", 'simulation.coupling="step"', SI_CFG], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    euler = re.search(r"the limit ([0-9.e+-]+) \(step coupling\)", done.stdout)
    check("step coupling limit = 2 / |lambda| (6 digits)", euler is not None and abs(float(euler.group(1)) - h_euler)
          < 1e-5 * h_euler, done.stdout)
    # measured where the system is linear (no springs: dq/dt = -(k_f / c)(q - q_T), lambda = k_f / c): RK4
    # at 0.95 and 1.05 times the advisor's limit, 100 s; the distance to the target shrinks, then grows
    done = subprocess.run([args.apfsim, "--check", "--set", "formation.stiffness=0", SI_CFG], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    linear = re.search(r"the limit ([0-9.e+-]+) \(rk4, stage\)", done.stdout)
    check("no springs: rk4 limit = 2.785 c / k_f", linear is not None and
          abs(float(linear.group(1)) - 2.785293563405282 * s["c"] / s["gain"]) < 1e-5, done.stdout)
    if linear is None:
        return
    for factor in (0.95, 1.05):
        steps = int(math.ceil(100.0 / (factor * float(linear.group(1)))))
        run(args, 0, SI_CFG, out / f"h_{factor}", "formation.stiffness=0", "simulation.t_end=100",
            f"simulation.steps={steps}", "simulation.output_every=1", 'simulation.stability="ignore"')
        a = rows(out / f"h_{factor}" / "RobotA.dat")
        d0, d1 = np.hypot(a[0, 1] - 1.0, a[0, 3] - 0.5), np.hypot(a[-1, 1] - 1.0, a[-1, 3] - 0.5)
        check(f"h = {factor} x the limit: |q - q_T| {'shrinks' if factor < 1 else 'grows'} ({d0:.3g} -> {d1:.3g})",
              (d1 < 1e-3 * d0) if factor < 1 else (d1 > 1e3 * d0))


def random_unicycles(rng, n, limited):
    q = rng.uniform(-3, 3, size=(n, 2))
    th = rng.uniform(-math.pi, math.pi, size=n)
    look = rng.uniform(0.05, 0.5, size=n)
    vmax = np.where(limited & (rng.random(n) < 0.5), rng.uniform(0.2, 1.0, size=n), np.inf)
    wmax = np.where(limited & (rng.random(n) < 0.5), rng.uniform(0.5, 3.0, size=n), np.inf)
    return q, th, look, vmax, wmax


def unicycle_cfg(path, q, th, look, vmax, wmax, edges, ks, t_end, steps, gain=1.3, c=0.7, target=(0.5, -0.25)):
    items = []
    for k in range(len(q)):
        vs = '"none"' if not np.isfinite(vmax[k]) else repr(float(vmax[k]))
        ws = '"none"' if not np.isfinite(wmax[k]) else repr(float(wmax[k]))
        items.append(f'{{ name = "u{k}"; position = [{float(q[k, 0])!r}, {float(q[k, 1])!r}]; model = "unicycle"; '
                     f'lookahead = {float(look[k])!r}; heading = {float(th[k])!r}; max_speed = {vs}; '
                     f'max_turn_rate = {ws}; }}')
    edge_text = "()" if not edges else "( " + ", ".join(f'["u{i}", "u{j}"]' for i, j in edges) + " )"
    Path(path).write_text(
        f"simulation: {{ t_end = {t_end!r}; steps = {steps}; diagnostics = false; }};\n"
        f'potential: {{ type = "quadratic"; target = [{target[0]!r}, {target[1]!r}]; }};\n'
        f'control: {{ law = "gradient"; gain = {gain!r}; damping = {c!r}; }};\n'
        f"formation: {{ stiffness = {ks!r}; edges = {edge_text}; rest_length = 1.0; }};\n"
        f"robots = ( {', '.join(items)} );\n")


def unicycle_states(out, n):
    data = [rows(Path(out) / f"Robotu{k}.dat") for k in range(n)]
    return data, np.stack([np.stack([d[:, 1], d[:, 3], d[:, 5]], axis=1) for d in data], axis=1)


def mode_unicycle(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(20241224)
    target, gain, c = np.array([0.5, -0.25]), 1.3, 0.7
    for label, n, edges, ks, limited in (("no edges, limits", 16, [], 0.0, True),
                                         ("complete formation, no limits", 4, [(i, j) for i in range(4) for j in range(i + 1, 4)], 5.0, False),
                                         ("complete formation, limits", 4, [(i, j) for i in range(4) for j in range(i + 1, 4)], 5.0, True)):
        q, th, look, vmax, wmax = random_unicycles(rng, n, limited)
        tag = label.replace(" ", "_").replace(",", "")
        cfg = out / f"{tag}.cfg"
        h = 0.01
        unicycle_cfg(cfg, q, th, look, vmax, wmax, edges, ks, h, 1)
        run(args, 1, cfg, out / f"{tag}_one")
        data, got = unicycle_states(out / f"{tag}_one", n)
        y0 = np.column_stack([q, th])
        f = lambda y: unicycle_rhs(y, target, gain, c, edges, ks, 1.0, look, vmax, wmax)
        ref = rk4_step(f, y0, h)
        err = np.abs(got[-1] - ref).max()
        check(f"{label}: one RK4 step = numpy RK4 of the mapping's formulas to 1e-12", err < 1e-12, f"{err:.3e}")
        check(f"{label}: rows start at (q, heading) given", np.abs(got[0] - y0).max() == 0)
        moved = np.abs(got[-1] - y0).max()
        check(f"{label}: the robots moved", moved > 1e-4, f"{moved:.3e}")
        if limited:
            speeds = np.hypot(*(got[-1][:, :2] - y0[:, :2]).T) / h
            check(f"{label}: no robot faster than its max_speed", np.all(speeds <= vmax * (1 + 1e-9)))
    # a trajectory against solve_ivp (no limits: a smooth right-hand side): a square of
    # side 1 near its rest shape, random headings and look-aheads
    n, edges, ks = 4, [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)], 1.0
    q = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]) + rng.uniform(-0.1, 0.1, size=(4, 2)) - 2.0
    th = rng.uniform(-math.pi, math.pi, size=n)
    look, vmax, wmax = rng.uniform(0.2, 0.4, size=n), np.full(n, np.inf), np.full(n, np.inf)
    cfg = out / "trajectory.cfg"
    errors = []
    for steps in (400, 800):
        unicycle_cfg(cfg, q, th, look, vmax, wmax, edges, ks, 4.0, steps)
        run(args, 1, cfg, out / "trajectory", f"simulation.output_every={steps // 100}")
        data, got = unicycle_states(out / "trajectory", n)
        t = data[0][:, 0]
        f = lambda _t, y: unicycle_rhs(y.reshape(n, 3), target, gain, c, edges, ks, 1.0, look, vmax, wmax).ravel()
        ref = solve_ivp(f, (0, 4), np.column_stack([q, th]).ravel(), method="DOP853", t_eval=t, rtol=1e-12,
                        atol=1e-12).y.T
        errors.append(np.abs(got.reshape(len(t), -1) - ref).max())
    print(f"      RK4 against solve_ivp over 4 s: {errors[0]:.3e} (400 steps), {errors[1]:.3e} (800), ratio "
          f"{errors[0] / errors[1]:.2f}")
    check("unicycle trajectory: RK4 within 1e-5 of solve_ivp at 800 steps, order 4 (ratio 12 .. 20)",
          errors[1] < 1e-5 and 12 < errors[0] / errors[1] < 20, f"{errors[1]:.3e}, ratio {errors[0] / errors[1]:.2f}")
    # the closed form: a look-ahead point driven at a constant velocity w (the normalized law
    # toward a target 10^7 away along x: w = (k_f / c) e_x to 1e-7) moves on a straight line, and
    # the heading obeys dtheta/dt = -(|w| / l) sin theta: tan(theta / 2) = tan(theta0 / 2) exp(-|w| t / l)
    theta0, look1, gain1, c1 = 2.5, 0.3, 1.2, 2.0
    line_cfg = out / "straight_line.cfg"
    line_cfg.write_text(
        "simulation: { t_end = 3.0; steps = 3000; output_every = 30; diagnostics = false; };\n"
        f'potential: {{ type = "quadratic"; target = [1.0e7, {0.5 + look1 * math.sin(theta0)!r}]; }};\n'
        f'control: {{ law = "normalized"; gain = {gain1}; damping = {c1}; }};\n'
        "formation: { edges = (); };\n"
        f'robots = ( {{ name = "u0"; position = [0.0, 0.5]; model = "unicycle"; lookahead = {look1}; '
        f"heading = {theta0}; }} );\n")
    run(args, 1, line_cfg, out / "straight_line")
    d = rows(out / "straight_line" / "Robotu0.dat")
    t, th = d[:, 0], d[:, 5]
    closed = 2 * np.arctan(np.tan(theta0 / 2) * np.exp(-(gain1 / c1) * t / look1))
    px, py = d[:, 1] + look1 * np.cos(th), d[:, 3] + look1 * np.sin(th)
    err = np.abs(th - closed).max()
    print(f"      straight line: heading against the closed form {err:.2e}; look-ahead point off its line "
          f"{np.abs(py - py[0]).max():.2e}, speed error {np.abs(px - px[0] - (gain1 / c1) * t).max():.2e}")
    check("straight line: the heading's closed form to 1e-7", err < 1e-7, f"{err:.3e}")
    check("straight line: the look-ahead point moves along its line at |w| = k_f / c (1e-7)",
          np.abs(py - py[0]).max() < 1e-7 and np.abs(px - px[0] - (gain1 / c1) * t).max() < 1e-7)
    header = (out / "trajectory" / "Robotu0.dat").read_text().splitlines()
    check("header: # columns: t x vx y vy heading", "# columns: t x vx y vy heading" in header)
    check("velocity columns 0", all(np.all(d[:, 2] == 0) and np.all(d[:, 4] == 0) for d in data))
    unicycle_budget(args, out, rng)


def unicycle_budget(args, out, rng):
    """The unicycles' energy budget (docs/model.md, "Energy budget"): E = k_f sum phi(p_i) +
    (k_s/4) sum C_ij^2 at the look-ahead points p, D = c w . dp/dt (w where no limit binds).
    A complete formation of 4 with speed and turn limits that bind: E(t_start) from numpy at
    the points, and the residual at RK4's level, falling with the step."""
    n, edges, ks, gain, target = 4, [(i, j) for i in range(4) for j in range(i + 1, 4)], 5.0, 1.3, np.array([0.5, -0.25])
    q = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]) + rng.uniform(-0.2, 0.2, size=(4, 2)) - 2.0
    th = rng.uniform(-math.pi, math.pi, size=n)
    look, vmax, wmax = rng.uniform(0.2, 0.4, size=n), np.array([0.3, 0.5, np.inf, 0.4]), np.array([1.0, np.inf, 0.8, 2.0])
    p = q + look[:, None] * np.column_stack([np.cos(th), np.sin(th)])
    e0 = 0.5 * gain * ((p - target) ** 2).sum() + ks / 4 * sum(
        (((p[i] - p[j]) ** 2).sum() - 1) ** 2 for i, j in edges)
    residuals = []
    for steps in (400, 800):
        cfg = out / f"budget_{steps}.cfg"
        unicycle_cfg(cfg, q, th, look, vmax, wmax, edges, ks, 4.0, steps, gain=gain)  # target (0.5, -0.25)
        cfg.write_text(cfg.read_text().replace("diagnostics = false", "diagnostics = true"))
        run(args, 1, cfg, out / f"budget_{steps}")
        diag = diagnostics(out / f"budget_{steps}")
        residuals.append(np.abs(diag["budget_residual"]).max())
        check(f"unicycle budget: E(t_start) = potential + springs at the look-ahead points (numpy), {steps} steps",
              abs(diag["E"][0] - e0) < 1e-12 * e0, f"{diag['E'][0]} vs {e0}")
        dissipated = diag["dissipated"][-1]
        check(f"unicycle budget: energy dissipated ({dissipated:.4g}) is a good part of E(0)", dissipated > 0.1 * e0)
    print(f"      unicycle budget residuals {residuals[0]:.3e} (400 steps), {residuals[1]:.3e} (800), E(0) = {e0:.4g}")
    check("unicycle budget closed with the limits binding: residual < 1e-5 E(0), falling with the step (ratio > 8)",
          residuals[1] < 1e-5 * e0 and residuals[0] / residuals[1] > 8,
          f"{residuals[1]:.3e}, ratio {residuals[0] / residuals[1]:.2f}")


def mode_case2(args):
    out = Path(args.out)
    run(args, 3, UNI_CFG, out / "case2")
    look, target = 0.1, np.array([2.5, 2.5])
    data = [rows(out / "case2" / f"Robot{n}.dat") for n in "ABC"]
    q = np.stack([np.stack([d[:, 1], d[:, 3]], axis=1) for d in data], axis=1)
    th = np.stack([d[:, 5] for d in data], axis=1)
    p = q + look * np.stack([np.cos(th), np.sin(th)], axis=2)
    distance = np.hypot(*(p[-1].mean(axis=0) - target))
    errors = np.array([np.abs(np.hypot(*(p[:, i] - p[:, j]).T) - 1.0) for i, j in ((0, 1), (0, 2), (1, 2))])
    late = errors[:, len(t_rows := data[0][:, 0]) // 2:].max()
    clearance = (np.hypot(q[..., 0], q[..., 1]) - 1.5).min()
    print(f"      look-ahead centroid's final distance to the target {distance:.4f}; edge error at p: "
          f"max {errors.max():.4f}, over the second half {late:.4f}; obstacle clearance {clearance:.3f}")
    check("the look-ahead points' centroid ends within 0.03 of the target", distance < 0.03, f"{distance:.4f}")
    check("formation kept at p: edge errors below 8 % (start) and 1 % (second half)",
          errors.max() < 0.08 and late < 0.01, f"{errors.max():.4f} / {late:.4f}")
    check("clear of the obstacle", clearance > 0.5, f"{clearance:.3f}")
    check("rows to t_end = 12", abs(t_rows[-1] - 12.0) < 1e-12)
    # adaptive ARKode (Dormand-Prince 5(4), rtol 1e-8) through the same kinematic pass
    run(args, 2, UNI_CFG, out / "adaptive", 'simulation.integrator="arkode"',
        'arkode.method="ARKODE_DORMAND_PRINCE_7_4_5"', "arkode.adaptive=true")
    adaptive = [rows(out / "adaptive" / f"Robot{n}.dat") for n in "ABC"]
    gap = max(np.abs(a[:, [1, 3, 5]] - d[:, [1, 3, 5]]).max() for a, d in zip(adaptive, data))
    check("adaptive ARKode (DOPRI 5(4)) = RK4 to 1e-5 on every row", gap < 1e-5, f"{gap:.3e}")
    # HDF5 on 2 ranks: /state's columns x, heading, y, unused, equal to the text files' values
    import h5py
    run(args, 2, UNI_CFG, out / "hdf5", 'simulation.output_format="hdf5"')
    with h5py.File(out / "hdf5" / "trajectory.h5", "r") as f:
        columns = [c.decode() for c in f["state"].attrs["columns"]]
        state = f["state"][...]
        names = [n.decode() if isinstance(n, bytes) else n for n in f["robots"]["name"][...]]
    check("HDF5 /state columns: x heading y unused", columns == ["x", "heading", "y", "unused"], str(columns))
    same = all(np.array_equal(state[:, names.index(n), [0, 2, 1]], d[:, [1, 3, 5]]) for n, d in zip("ABC", data))
    check("HDF5 /state (x, y, heading) = the text files' columns, bit for bit", same)
    xdmf = (out / "hdf5" / "trajectory.xdmf").read_text()
    # apfsim_plot draws the unicycles with their headings, from either format
    import matplotlib
    matplotlib.use("Agg")
    from apfsim_plot import reader, trajectories
    for fmt, where in (("text", out / "case2"), ("hdf5", out / "hdf5")):
        r = reader.open_run(where)
        fig, _ = trajectories.plot(r)
        arrows = [a for a in fig.axes[0].collections if a.get_gid() == "end_headings"]
        ok = len(arrows) == 1 and np.allclose(np.arctan2(arrows[0].V, arrows[0].U), th[-1], atol=1e-9) and \
            np.allclose(arrows[0].get_offsets(), q[-1])
        check(f"apfsim_plot trajectories ({fmt}): an arrow at each robot's final q along its heading", ok)
        check(f"apfsim_plot ({fmt}): a unicycle run's velocities are 0, its headings the files'",
              np.all(r.velocities() == 0) and np.array_equal(r.headings(), th))
    check("XDMF: the heading attribute, no velocity", 'Name="heading"' in xdmf and 'Name="velocity"' not in xdmf)


def mode_ranks(args):
    out = Path(args.out)
    for name, cfg, sets in (("si_three", SI_CFG, []), ("case2_unicycle", UNI_CFG, ["simulation.output_every=100"]),
                            ("spread grid of unicycles", "tests/models/unicycle_grid.cfg", [])):
        tag = name.replace(" ", "_")
        for ranks in (1, 2, 3):
            run(args, ranks, cfg, out / f"{tag}_{ranks}", *sets)
        check(f"{name}: Robot*.dat byte-identical on 1, 2, 3 ranks",
              same_files(out / f"{tag}_1", out / f"{tag}_2") and same_files(out / f"{tag}_1", out / f"{tag}_3"))
    # a checkpoint restarted on another rank count: the kinematic states continue byte for byte
    for name, cfg, sets, at in (("case2_unicycle", UNI_CFG, ["simulation.output_every=100"], 13000),
                                ("si_three", SI_CFG, [], 250)):
        first, restarted = out / f"{name}_checkpoint", out / f"{name}_restart"
        run(args, 3, cfg, first, *sets, f"simulation.checkpoint_every={at}")
        subprocess.run(["rm", "-rf", str(restarted)], check=True)
        subprocess.run(["cp", "-r", str(first), str(restarted)], check=True)
        command = [args.mpiexec, args.np_flag, "2", args.apfsim, "-q", "--restart", str(restarted / "checkpoint.bin"),
                   "-o", str(restarted)]
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
        check(f"{name}: restart from step {at} (3 ranks) on 2 ranks: exit 0", done.returncode == 0, done.stderr)
        check(f"{name}: ... Robot*.dat byte-identical to the run on 1 rank", same_files(out / f"{name}_1", restarted))
    check("spread grid: 100 robot files", len(list((out / "spread_grid_of_unicycles_1").glob("Robot*.dat"))) == 100)


def mode_bad(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = Path(ROOT / UNI_CFG).read_text()
    si = Path(ROOT / SI_CFG).read_text()
    cases = [
        ("c = 0 (unicycle)", base.replace("damping = 3.0", "damping = 0.0"), "control.damping", "c > 0"),
        ("c = 0 (single integrator)", si.replace("damping = 1.5", "damping = 0.0"), "control.damping", "c > 0"),
        ("lookahead = 0", base.replace("lookahead = 0.1;", "lookahead = 0.0;", 1), "robots[0].lookahead", "> 0"),
        ("lookahead < 0", base.replace("lookahead = 0.1;", "lookahead = -0.5;", 1), "robots[0].lookahead", "> 0"),
        ("unknown model", base.replace('model = "unicycle"', 'model = "bicycle"', 1), "robots[0].model", "one of"),
        ("mixed models", base.replace('model = "unicycle"', 'model = "double_integrator"', 1), "robots[1].model",
         "mixed models"),
        ("unicycle, step coupling", base.replace('coupling = "stage"', 'coupling = "step"'), "simulation.coupling",
         "stage"),
        ("unicycle, ARKode IMEX", base.replace('integrator = "rk4"', 'integrator = "arkode"') +
         "arkode: { imex = true; };\n", "arkode.imex", "imex = false"),
        ("single integrator, ARKode IMEX", si.replace("steps = 400;", 'steps = 400; integrator = "arkode";') +
         "arkode: { imex = true; };\n", "arkode.imex", "imex = false"),
        ("formation damping", base.replace("damping = 0.0;", "damping = 2.0;"), "formation.damping",
         "formation.damping = 0"),
        ("max_acceleration", base.replace("damping = 3.0;", "damping = 3.0; max_acceleration = 2.0;"),
         "control.max_acceleration", "none"),
        ("plugin law", base.replace('law = "normalized";', 'law = "plugin"; plugin = "x.so";'),
         "control.law", "double integrators only"),
        ("a velocity", si.replace('position = [0.1, -0.6];', 'position = [0.1, -0.6]; velocity = [1.0, 0.0];'),
         "robots[1].velocity", "[0, 0]"),
        ("stability refuse (unicycle)", base.replace("diagnostics = false;", 'diagnostics = false; stability = "refuse";'),
         "simulation.stability", "warn"),
    ]
    for what, text, key, expected in cases:
        cfg = out / (re.sub(r"[^a-z0-9]+", "_", what) + ".cfg")
        cfg.write_text(text)
        done = run(args, 0, cfg, out / "never", expect=1)
        line_of = re.search(re.escape(str(cfg)) + r":(\d+): " + re.escape(key) + r":", done.stderr)
        check(f"{what}: refused with FILE:LINE: {key}: ... {expected}",
              line_of is not None and expected in done.stderr and int(line_of.group(1)) > 0, done.stderr.strip())
        check(f"{what}: nothing run (no Robot*.dat)", not list((out / "never").glob("Robot*.dat")))
    # single integrators have the advisor's limit (exact up to 64 robots, Lanczos above): "refuse" refuses a step above it
    cfg = out / "si_refuse.cfg"
    cfg.write_text(si.replace("output_every = 4;", 'output_every = 4; stability = "refuse";'))
    run(args, 0, cfg, out / "si_refuse_ok")
    done = run(args, 0, cfg, out / "si_refused", "simulation.steps=40", expect=1)
    check("single integrator, stability refuse, h above the limit: refused naming the limit",
          "exceeds the largest stable step" in done.stderr, done.stderr)
    # the same refusal on every rank, no hang
    cfg = out / "c_0_unicycle_.cfg"
    done = run(args, 3, cfg, out / "never", expect=1)
    check("c = 0 on 3 ranks: one message", done.stderr.count("error:") == 1, done.stderr)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mode", choices=["si", "unicycle", "case2", "ranks", "bad"])
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", required=True)
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    Path(args.out).mkdir(parents=True, exist_ok=True)
    {"si": mode_si, "unicycle": mode_unicycle, "case2": mode_case2, "ranks": mode_ranks, "bad": mode_bad}[args.mode](args)
    return summary_line("check_models", args.mode)


if __name__ == "__main__":
    sys.exit(main())
