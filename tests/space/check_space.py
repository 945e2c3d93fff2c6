#!/usr/bin/env python3
"""3-D runs (issue 24 item 1; docs/model.md, "3-D"), checked against numpy and scipy
written from the formulas in this file, never from apfsim's output.

    check_space.py config --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        simulation.dimension's vectors: a 2-component vector in a 3-D run and a
        3-component one in a 2-D run refused with "FILE:LINE: key:" and what was expected,
        every problem at once (from the file and from --set), exit status 1 on every rank
        of 2; a dimension other than 2 or 3 refused; what is not yet 3-D (the
        filter's right-hand deadlock rule, the probe, a turn) refused with its key and "not yet available in
        3-D", the unicycle as a planar robot; a start in an obstacle ball refused; run.cfg of a
        3-D run read back gives the same trajectories.
    check_space.py model ...
        configs/3d/case2_tetrahedron.cfg (a tetrahedron around a spherical obstacle, the
        navigation function, normalized law): the first 0.4 s against a numpy RK4 of the
        same equations at the same step (1e-9) and against solve_ivp (DOP853, rtol 1e-12)
        with RK4 at two steps (order 4: ratio 16 +- 30 %); the gradient law with k_d > 0 and
        per-robot goals against solve_ivp; the quadratic well's centroid against the damped
        oscillator's closed form (the springs' forces sum to zero); ARKode's fixed RK4 equal
        to the hand-written one (1e-12), adaptive ARKode against solve_ivp (1e-6); the whole
        case: every robot clear of the obstacle, the centroid at the target; Robot*.dat,
        robots.dat and summary.json's 3-D fields.
    check_space.py ranks ...
        the tetrahedron (and 7 robots with k_d, allgather and neighbor exchange) on 1, 2,
        3 and 4 ranks: Robot*.dat byte-identical.
    check_space.py restart ...
        a checkpoint of the tetrahedron (its states 6 doubles a robot, equal to the
        trajectory's row), restarted on 3 ranks without CONFIG and on 2 with it, from files
        cut back past it: Robot*.dat byte-identical to the whole run.
    check_space.py hdf5 ...
        HDF5 output of the tetrahedron on 3 ranks (h5py): /state (T, 4, 6) with columns
        x vx y vy z vz equal bit for bit to the text files of 1 rank, the XDMF views
        (x, y, z) and (vx, vy, vz), trajectory.xdmf's geometries XYZ, /potential's balls;
        a checkpoint restarted on 2 ranks gives the same /state and /time.
    check_space.py grid ...
        a 3 x 4 x 3 grid (robots.layers) with radius edges in R^3, rest lengths "initial",
        k_d, a z velocity and start.offset: its robots against the layout's formula, its
        edges against scipy's cKDTree, its run against a numpy RK4, and the same files on
        2 and 3 ranks with the neighbor exchange; layers refused in 2-D.
Prints one line per check and "check_space MODE: P passed, F failed"; exit 1 on a failure.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from check_harness import ROOT, check, rows, run, same_files, summary_line  # noqa: E402

CASE = "configs/3d/case2_tetrahedron.cfg"



# ---- the model (docs/model.md), in numpy ------------------------------------------------

class Model:
    """m_i dv_i/dt = u_i - c v_i - f_i in R^3 (the tetrahedron case's values by default)."""

    def __init__(self, q0, v0=None, target=(2.5, 2.5, 1.0), goals=None, law="normalized", potential="navigation",
                 gain=5.0, c=3.0, ks=3000.0, kd=0.0, rest=1.0, kappa=1.6, workspace=((0, 0, 0), 5.2),
                 obstacles=(((0, 0, 0), 1.5),), mass=None):
        self.q0 = np.array(q0, float)
        n = len(self.q0)
        self.v0 = np.zeros_like(self.q0) if v0 is None else np.array(v0, float)
        self.goals = np.tile(np.array(target, float), (n, 1)) if goals is None else np.array(goals, float)
        self.law, self.potential = law, potential
        self.gain, self.c, self.ks, self.kd, self.rest, self.kappa = gain, c, ks, kd, rest, kappa
        self.workspace = (np.array(workspace[0], float), workspace[1])
        self.obstacles = [(np.array(o[0], float), o[1]) for o in obstacles]
        self.mass = np.ones(n) if mass is None else np.array(mass, float)
        self.edges = [(i, j) for i in range(n) for j in range(i + 1, n)]
        self.rests = None  # one rest length for every edge, or one each

    def grad_phi(self, q, goal):
        """grad of phi = gamma / (gamma^kappa + beta)^(1/kappa), gamma = |q - goal|^2,
        beta = (rho_0^2 - |q - c_0|^2) prod (|q - c_k|^2 - rho_k^2): the quotient rule."""
        g = q - goal
        if self.potential == "quadratic":
            return g
        gamma = g @ g
        balls = [(self.workspace[0], self.workspace[1], -1.0)] + [(c, r, 1.0) for c, r in self.obstacles]
        betas = [s * ((q - c) @ (q - c) - r * r) for c, r, s in balls]
        beta = math.prod(betas)
        grad_beta = np.zeros(3)
        for k, (c, r, s) in enumerate(balls):
            others = math.prod(b for m, b in enumerate(betas) if m != k)
            grad_beta += s * 2 * (q - c) * others
        kappa = self.kappa
        base = gamma ** kappa + beta
        grad_base = kappa * gamma ** (kappa - 1) * 2 * g + grad_beta
        return 2 * g / base ** (1 / kappa) - gamma * (1 / kappa) * base ** (-1 / kappa - 1) * grad_base

    def forces(self, q, v):
        f = np.zeros_like(q)
        for e, (i, j) in enumerate(self.edges):
            r, s = q[i] - q[j], v[i] - v[j]
            d = self.rest if self.rests is None else self.rests[e]
            m = self.ks * (r @ r - d ** 2) + self.kd * 2 * (r @ s)
            f[i] += m * r
            f[j] -= m * r
        return f

    def control(self, q):
        u = np.zeros_like(q)
        for i in range(len(q)):
            grad = self.grad_phi(q[i], self.goals[i])
            if self.law == "normalized":
                norm = np.linalg.norm(grad)
                u[i] = -self.gain * grad / norm if norm > 0 else 0
            else:
                u[i] = -self.gain * grad
        return u

    def rhs(self, y):
        n = len(self.q0)
        q, v = y[:3 * n].reshape(n, 3), y[3 * n:].reshape(n, 3)
        a = (self.control(q) - self.c * v - self.forces(q, v)) / self.mass[:, None]
        return np.concatenate([v.ravel(), a.ravel()])

    def y0(self):
        return np.concatenate([self.q0.ravel(), self.v0.ravel()])

    def rk4(self, t_end, steps):
        """classic RK4, y_{n+1} = y_n + h/6 (k1 + 2 k2 + 2 k3 + k4); the states at every step"""
        h, y = t_end / steps, self.y0()
        out = [y.copy()]
        for _ in range(steps):
            k1 = self.rhs(y)
            k2 = self.rhs(y + h / 2 * k1)
            k3 = self.rhs(y + h / 2 * k2)
            k4 = self.rhs(y + h * k3)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            out.append(y.copy())
        return np.array(out)

    def exact(self, t_end, times):
        sol = solve_ivp(lambda t, y: self.rhs(y), (0, t_end), self.y0(), method="DOP853", rtol=1e-12, atol=1e-13,
                        t_eval=times)
        return sol.y.T


def tetrahedron(corner=(-2.5, -4.0, -1.0), edge=1.0):
    base = np.array([[0, 0, 0], [1, 0, 0], [0.5, math.sqrt(3) / 2, 0],
                     [0.5, math.sqrt(3) / 6, math.sqrt(2 / 3)]]) * edge
    return base + np.array(corner)


def apfsim_states(out, names):
    """(rows, time, state) with the state in Model's order (all q, then all v) from
    Robot*.dat's t x vx y vy z vz."""
    data = [rows(Path(out) / f"Robot{n}.dat") for n in names]
    t = data[0][:, 0]
    q = np.stack([d[:, [1, 3, 5]] for d in data], axis=1)
    v = np.stack([d[:, [2, 4, 6]] for d in data], axis=1)
    return t, np.concatenate([q.reshape(len(t), -1), v.reshape(len(t), -1)], axis=1)


def write_robots_cfg(path, q0, extra_robot="", **keys):
    """A 3-D configuration with the case's values, the robots at q0."""
    names = [chr(ord("A") + k) for k in range(len(q0))]
    robots = ",\n".join(
        f'  {{ name = "{n}"; position = [{float(q[0])!r}, {float(q[1])!r}, {float(q[2])!r}];{extra_robot if k == 0 else ""} }}'
        for k, (n, q) in enumerate(zip(names, q0)))
    text = f"""simulation: {{ dimension = 3; t_end = {keys.get('t_end', 0.4)}; steps = {keys.get('steps', 800)};
  stability = "ignore"; diagnostics = false; }};
potential: {{ type = "{keys.get('potential', 'navigation')}"; target = [2.5, 2.5, 1.0]; kappa = 1.6;
  workspace = {{ center = [0.0, 0.0, 0.0]; radius = 5.2; }};
  obstacles = ( {keys.get('obstacles', '{ center = [0.0, 0.0, 0.0]; radius = 1.5; }')} ); }};
control: {{ law = "{keys.get('law', 'normalized')}"; gain = 5.0; damping = 3.0; }};
formation: {{ stiffness = 3000.0; damping = {keys.get('kd', 0.0)}; edges = "complete"; rest_length = 1.0; }};
robots = (
{robots} );
"""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text)
    return names


# ---- modes ------------------------------------------------------------------------------

def mode_config(args):
    out = Path(args.out)
    cfg = out / "mixed.cfg"
    cfg.parent.mkdir(parents=True, exist_ok=True)
    text = (ROOT / CASE).read_text()
    # two vectors of the wrong size in a 3-D file, and a third from --set: all reported
    bad = text.replace("target = [2.5, 2.5, 1.0]", "target = [2.5, 2.5]") \
              .replace('position = [-1.5, -4.0, -1.0]', 'position = [-1.5, -4.0]')
    cfg.write_text(bad)
    done = run(args, 2, cfg, out / "mixed", "start.offset=[1.0, 2.0]", expect=1)
    text_out = done.stdout + done.stderr
    lines = bad.splitlines()
    target_line = next(k + 1 for k, l in enumerate(lines) if "target = [2.5, 2.5]" in l)
    robot_line = next(k + 1 for k, l in enumerate(lines) if "position = [-1.5, -4.0]" in l)
    for key, line in (("potential.target", target_line), ("robots[1].position", robot_line)):
        check(f"3-D: a 2-component {key} refused with its line",
              re.search(rf"mixed\.cfg:{line}: {re.escape(key)}: expected \[x, y, z\] \(simulation\.dimension = 3\), got 2",
                        text_out) is not None, text_out[-1500:])
    check("3-D: a 2-component --set start.offset refused",
          re.search(r"start\.offset: expected \[x, y, z\] \(simulation\.dimension = 3\), got 2", text_out) is not None,
          text_out[-1500:])
    check("3-D: no step ran (no Robot file)", not any((out / "mixed").glob("Robot*.dat")))
    # 2-D run with a 3-component vector
    done = run(args, 2, "configs/case2_navigation.cfg", out / "plane", "potential.target=[2.5, 2.5, 0.0]", expect=1)
    check("2-D: a 3-component vector refused",
          re.search(r"potential\.target: expected a pair of numbers \[x, y\], got an array of 3",
                    done.stdout + done.stderr) is not None, done.stderr[-1500:])
    done = run(args, 0, CASE, out / "four", "simulation.dimension=4", expect=1)
    check("dimension 4 refused", "simulation.dimension" in done.stderr, done.stderr[-800:])
    # a dimension other than the file's, from --set: the file's 3-vectors refused in 2-D
    done = run(args, 0, CASE, out / "set2", "simulation.dimension=2", expect=1)
    check("--set dimension=2 on a 3-D file: its vectors refused",
          len(re.findall(r"expected a pair of numbers \[x, y\], got an array of 3", done.stderr)) >= 5,
          done.stderr[-1500:])
    # what is not yet 3-D: each refused, named, at once
    features = [("potential.gradient", 'potential.gradient="probe"'),
                ("start.rotation", "start.rotation=0.5")]
    sets = [s for _, s in features]
    done = run(args, 2, CASE, out / "features", *sets, expect=1)
    text_out = done.stdout + done.stderr
    for key, _ in features:
        check(f"3-D: {key} refused as not yet 3-D",
              re.search(rf"{re.escape(key)}: not yet available in 3-D \(simulation\.dimension = 3\)", text_out)
              is not None, text_out[-2500:])
    # models, the filter, IMEX: from a file of their own (3-D layouts and generators:
    # check_space_layouts.py; bodies and contacts in 3-D: check_space_contact.py)
    unicycle = out / "unicycle.cfg"
    unicycle.write_text(text.replace('mass = 1.0; }', 'mass = 1.0; model = "unicycle"; body_radius = 0.1; }')
                        .replace("damping = 0.0;", "damping = 0.0;")
                        .replace('integrator = "rk4";', 'integrator = "arkode";')
                        .replace('gradient = "analytic"; };', 'gradient = "analytic"; };\narkode: { imex = true; };'))
    done = run(args, 0, unicycle, out / "unicycle", expect=1)
    text_out = done.stdout + done.stderr
    check("3-D: the unicycle refused as a planar robot (tests/space/check_space_models.py: the other models)",
          re.search(r"unicycle\.cfg:\d+: robots\[0\]\.model: the unicycle is a planar robot", text_out) is not None,
          text_out[-2500:])
    # the safety filter and its right-hand deadlock rule (a turn about z) work in 3-D
    # (check_space_filter.py): the configuration is accepted
    filt = out / "filter.cfg"
    filt.write_text(text.replace('control:    { law = "normalized";',
                                 'control:    { safety = { type = "barrier"; distance = 0.2; range = 1.0; '
                                 'deadlock = "right_hand"; }; max_acceleration = 10.0; law = "normalized";'))
    done = subprocess.run([args.apfsim, "--check", str(filt)], cwd=ROOT, capture_output=True, text=True, timeout=60)
    check("3-D: the filter with control.safety.deadlock = \"right_hand\" accepted (--check exit 0, neither key named)",
          done.returncode == 0 and "control.safety" not in done.stderr, done.stderr[-1500:])
    # a start inside the obstacle ball (its x, y outside the disc: only z puts it inside)
    done = run(args, 0, CASE, out / "inside", "robots[0].position=[0.5, 0.5, 0.9]", expect=1)
    check("3-D: a start inside a ball refused",
          re.search(r"robots\[0\]\.position: robot \"A\" starts at \(0\.5, 0\.5, 0\.9\), inside obstacle 1", done.stderr)
          is not None, done.stderr[-1500:])
    done = subprocess.run([args.apfsim, "--check", "--set", "robots[0].position=[0.5, 0.5, 1.6]", CASE], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    check("3-D: a start above the ball (inside its disc in x, y) accepted by --check", done.returncode == 0,
          done.stderr[-800:])
    # start.offset moves z too; rest lengths "initial" are distances in R^3
    run(args, 0, CASE, out / "moved", "start.offset=[0.25, -0.5, 0.75]", 'formation.rest_length="initial"',
        "simulation.t_end=0.01", "simulation.steps=20")
    table = np.array([[float(x) for x in line.split()[1:4]]
                      for line in (out / "moved" / "robots.dat").read_text().splitlines()[1:]])
    check("start.offset [dx, dy, dz] moves every robot in R^3",
          np.allclose(table, tetrahedron() + [0.25, -0.5, 0.75], rtol=0, atol=1e-15), str(table))
    rest = [float(line.split()[2]) for line in (out / "moved" / "edges.dat").read_text().splitlines()[1:]]
    q = tetrahedron()
    expected = [np.linalg.norm(q[i] - q[j]) for i in range(4) for j in range(i + 1, 4)]
    check("rest_length \"initial\": the initial distances in R^3 (edges of 1)",
          np.allclose(rest, expected, rtol=0, atol=1e-12) and abs(expected[-1] - 1) < 1e-12, str(rest))
    # run.cfg read back: the same trajectories
    first = out / "first"
    run(args, 0, CASE, first, "simulation.t_end=0.5", "simulation.steps=1000")
    again = out / "again"
    run(args, 0, first / "run.cfg", again)
    check("3-D run.cfg read back: the same Robot*.dat rows",
          all((first / f"Robot{n}.dat").read_text().splitlines()[4:] == (again / f"Robot{n}.dat").read_text().splitlines()[4:]
              for n in "ABCD"))
    check("3-D run.cfg writes [x, y, z]", "target = [2.5, 2.5, 1.0];" in (first / "run.cfg").read_text())


def mode_model(args):
    out = Path(args.out)
    q0 = tetrahedron()
    names = ["A", "B", "C", "D"]
    model = Model(q0)
    # the same step: a numpy RK4 of the equations
    run(args, 0, CASE, out / "short", "simulation.t_end=0.4", "simulation.steps=800", "simulation.output_every=1")
    t, got = apfsim_states(out / "short", names)
    ref = model.rk4(0.4, 800)
    err = np.max(np.abs(got - ref))
    check(f"navigation, normalized law: numpy RK4 at h = 5e-4 (max difference {err:.2e} < 1e-9)", err < 1e-9)
    # order 4 against solve_ivp
    exact = model.exact(0.4, [0.4])[-1]
    errors = []
    for steps in (400, 800):
        run(args, 0, CASE, out / f"order{steps}", "simulation.t_end=0.4", f"simulation.steps={steps}")
        errors.append(np.max(np.abs(apfsim_states(out / f"order{steps}", names)[1][-1] - exact)))
    ratio = errors[0] / errors[1]
    check(f"RK4 order: errors {errors[0]:.2e}, {errors[1]:.2e}, ratio {ratio:.2f} (16 +- 30 %)",
          errors[1] < 1e-5 and 16 * 0.7 < ratio < 16 * 1.3)
    # gradient law, k_d > 0, a goal of its own, an initial velocity, masses
    cfg = out / "gradient.cfg"
    q1 = tetrahedron(corner=(-2.0, -3.5, -0.5))
    write_robots_cfg(cfg, q1, extra_robot=" target = [2.0, 2.0, 1.5]; velocity = [0.5, -0.25, 0.75]; mass = 2.0;",
                     law="gradient", kd=2.0, t_end=0.4, steps=800)
    run(args, 0, cfg, out / "gradient")
    goals = np.tile([2.5, 2.5, 1.0], (4, 1))
    goals[0] = [2.0, 2.0, 1.5]
    v0 = np.zeros((4, 3))
    v0[0] = [0.5, -0.25, 0.75]
    gm = Model(q1, v0=v0, goals=goals, law="gradient", kd=2.0, mass=[2.0, 1, 1, 1])
    t, got = apfsim_states(out / "gradient", names)
    err = np.max(np.abs(got - gm.rk4(0.4, 800)))
    check(f"gradient law, k_d = 2, a goal, a velocity, a mass: numpy RK4 (max difference {err:.2e} < 1e-9)",
          err < 1e-9)
    err = np.max(np.abs(got - gm.exact(0.4, t)))
    check(f"... and solve_ivp (max difference {err:.2e} < 1e-6)", err < 1e-6)
    # the quadratic well: the centroid is a damped oscillator (the springs sum to zero)
    cfg = out / "quadratic.cfg"
    write_robots_cfg(cfg, q0, potential="quadratic", law="gradient", obstacles="", t_end=2.0, steps=4000)
    run(args, 0, cfg, out / "quadratic")
    t, got = apfsim_states(out / "quadratic", names)
    centroid = got[:, :12].reshape(len(t), 4, 3).mean(axis=1)
    x0 = q0.mean(axis=0) - np.array([2.5, 2.5, 1.0])
    # x'' + 3 x' + 5 x = 0, x(0) = x0, x'(0) = 0
    w = math.sqrt(5 - 1.5 ** 2)
    closed = np.exp(-1.5 * t)[:, None] * (np.outer(np.cos(w * t), x0) + np.outer(np.sin(w * t), 1.5 * x0 / w))
    closed += np.array([2.5, 2.5, 1.0])
    err = np.max(np.abs(centroid - closed))
    check(f"quadratic well: the centroid's damped oscillation in closed form (max difference {err:.2e} < 1e-9)",
          err < 1e-9)
    check("quadratic well: the robots moved in z (a 3-D run)", np.ptp(got[:, 2]) > 0.5)
    # ARKode: its fixed RK4 equals the hand-written one; adaptive against solve_ivp
    run(args, 0, CASE, out / "ark_fixed", 'simulation.integrator="arkode"', "simulation.t_end=0.4",
        "simulation.steps=800", "simulation.output_every=1")
    err = np.max(np.abs(apfsim_states(out / "ark_fixed", names)[1] - apfsim_states(out / "short", names)[1]))
    check(f"ARKode fixed RK4 = hand-written RK4 (max difference {err:.2e} < 1e-12)", err < 1e-12)
    run(args, 0, CASE, out / "ark_adaptive", 'simulation.integrator="arkode"', 'arkode.method="ARKODE_DORMAND_PRINCE_7_4_5"',
        "arkode.adaptive=true", "arkode.rtol=1e-10", "arkode.atol=1e-12", "simulation.t_end=0.4",
        "simulation.steps=800", "simulation.output_every=100")
    t, got = apfsim_states(out / "ark_adaptive", names)
    err = np.max(np.abs(got - model.exact(0.4, t)))
    check(f"adaptive ARKode: solve_ivp (max difference {err:.2e} < 1e-6)", err < 1e-6)
    # the whole case: around the obstacle to the target
    done = run(args, 0, CASE, out / "case")
    t, got = apfsim_states(out / "case", names)
    q = got[:, :12].reshape(len(t), 4, 3)
    clearance = np.min(np.linalg.norm(q, axis=2)) - 1.5
    check(f"the tetrahedron stays clear of the obstacle ball (clearance {clearance:.3f} > 0.5)", clearance > 0.5)
    distance = np.linalg.norm(q[-1].mean(axis=0) - [2.5, 2.5, 1.0])
    check(f"the centroid reaches the target (distance {distance:.3f} < 0.05)", distance < 0.05)
    edges = [np.linalg.norm(q[-1, i] - q[-1, j]) for i in range(4) for j in range(i + 1, 4)]
    check(f"the tetrahedron keeps its shape (edges {min(edges):.4f} .. {max(edges):.4f})",
          max(abs(e - 1) for e in edges) < 0.01)
    header = (out / "case" / "RobotA.dat").read_text().splitlines()[3]
    check("Robot*.dat header: t x vx y vy z vz", header == "# columns: t x vx y vy z vz", header)
    table = (out / "case" / "robots.dat").read_text().splitlines()
    check("robots.dat: x y z vx vy vz", table[0].startswith("# name x y z vx vy vz mass") and
          [float(x) for x in table[4].split()[1:4]] == list(q0[3]), "\n".join(table))
    plot = subprocess.run([sys.executable, "-m", "apfsim_plot", "trajectories", str(out / "case"), "-o",
                           str(out / "case" / "trajectories.png")], cwd=ROOT,
                          capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, PYTHONPATH=str(ROOT / "scripts"), MPLBACKEND="Agg"))
    check("apfsim_plot draws a 3-D run's files (3-D axes; tests/plots/test_space.py checks the figures)",
          plot.returncode == 0 and (out / "case" / "trajectories.png").is_file(), plot.stderr[-800:])
    summary = json.loads((out / "case" / "summary.json").read_text())
    check("summary.json: 3-component centroid and target",
          len(summary["centroid"]) == 3 and summary["target"] == [2.5, 2.5, 1] and
          np.allclose(summary["centroid"], q[-1].mean(axis=0), atol=1e-12) and
          abs(summary["centroid_distance"] - distance) < 1e-9, str(summary.get("centroid")))


def mode_ranks(args):
    out = Path(args.out)
    for n in (1, 2, 3, 4):
        run(args, n, CASE, out / f"np{n}", "simulation.t_end=2.0", "simulation.steps=4000")
    for n in (2, 3, 4):
        check(f"tetrahedron on {n} ranks = 1 rank (Robot*.dat byte-identical)", same_files(out / "np1", out / f"np{n}"))
    cfg = out / "seven.cfg"
    q = np.vstack([tetrahedron(), tetrahedron(corner=(-2.0, -3.0, 0.3))[:3]])
    write_robots_cfg(cfg, q, law="gradient", kd=1.0, t_end=0.5, steps=1000)
    for n in (1, 3, 4):
        run(args, n, cfg, out / f"seven{n}")
    run(args, 3, cfg, out / "seven_neighbor", 'simulation.exchange="neighbor"')
    for n in (3, 4):
        check(f"7 robots with k_d on {n} ranks = 1 rank", same_files(out / "seven1", out / f"seven{n}"))
    check("7 robots, neighbor exchange (ghosts) on 3 ranks = 1 rank", same_files(out / "seven1", out / "seven_neighbor"))


def mode_restart(args):
    import shutil
    out = Path(args.out)
    sets = ("simulation.t_end=2.0", "simulation.steps=4000", "simulation.output_every=1")
    run(args, 0, CASE, out / "whole", *sets, "simulation.checkpoint_every=1500")
    check("checkpoint.bin of 4 robots: 48 bytes a robot's state",
          (out / "whole" / "checkpoint.bin").stat().st_size % 8 == 0 and
          np.allclose(np.fromfile(out / "whole" / "checkpoint.bin", dtype="<f8")[-24:].reshape(4, 6)[:, :3],
                      [rows(out / "whole" / f"Robot{n}.dat")[3000, [1, 3, 5]] for n in "ABCD"], rtol=0, atol=0))
    for ranks, with_config in ((3, False), (2, True)):
        copy = out / f"restart{ranks}"
        shutil.rmtree(copy, ignore_errors=True)
        shutil.copytree(out / "whole", copy)
        for name in "ABCD":  # cut back past the checkpoint: the restart must write the rows again
            lines = (copy / f"Robot{name}.dat").read_text().splitlines(keepends=True)
            (copy / f"Robot{name}.dat").write_text("".join(lines[:4 + 3500]))
        command = [args.mpiexec, args.np_flag, str(ranks), args.apfsim, "-q", "--restart", str(copy / "checkpoint.bin")]
        if with_config:
            command += ["-o", str(copy)] + [x for s in sets for x in ("--set", s)] + [CASE]
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=300)
        check(f"restart on {ranks} ranks{' with CONFIG' if with_config else ''}: exit 0", done.returncode == 0,
              done.stderr[-1500:])
        summary = json.loads((copy / "summary.json").read_text())
        check(f"restart on {ranks} ranks: from step 3000, Robot*.dat byte-identical to the whole run",
              summary["start_step"] == 3000 and same_files(out / "whole", copy))


def mode_hdf5(args):
    import shutil
    import xml.etree.ElementTree as ET
    import h5py
    out = Path(args.out)
    sets = ("simulation.t_end=2.0", "simulation.steps=4000", "simulation.output_every=4")
    run(args, 0, CASE, out / "text", *sets)
    run(args, 3, CASE, out / "h5", *sets, 'simulation.output_format="hdf5"', "simulation.checkpoint_every=1500")
    with h5py.File(out / "h5" / "trajectory.h5", "r") as f:
        state, time = f["state"][...], f["time"][...]
        check("/state (T, 4, 6), columns x vx y vy z vz",
              state.shape == (1001, 4, 6) and [c.decode() for c in f["state"].attrs["columns"]] ==
              ["x", "vx", "y", "vy", "z", "vz"], str(state.shape))
        same = all(np.array_equal(np.column_stack([time, state[:, k, :]]), rows(out / "text" / f"Robot{n}.dat"))
                   for k, n in enumerate("ABCD"))
        check("/state on 3 ranks equal to the text files of 1 rank (every bit)", same)
        views = all(np.array_equal(f[f"xdmf/position/{k}"][...], state[k][:, [0, 2, 4]]) and
                    np.array_equal(f[f"xdmf/velocity/{k}"][...], state[k][:, [1, 3, 5]]) for k in (0, 500, 1000))
        check("XDMF views: (x, y, z) and (vx, vy, vz) of /state's rows", views)
        check("/potential: target (3), obstacles (M, 4), workspace (4)",
              list(f["potential"].attrs["target"]) == [2.5, 2.5, 1.0] and f["potential/obstacles"].shape == (1, 4)
              and list(f["potential"].attrs["workspace"]) == [0, 0, 0, 5.2])
    root = ET.parse(out / "h5" / "trajectory.xdmf").getroot()
    geometries = root.findall(".//Geometry")
    check("trajectory.xdmf: every step's geometry XYZ of (4, 3) points",
          len(geometries) == 1001 and all(g.get("GeometryType") == "XYZ" and
                                          g.find("DataItem").get("Dimensions") == "4 3" for g in geometries))
    copy = out / "restart"
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(out / "h5", copy)
    done = subprocess.run([args.mpiexec, args.np_flag, "2", args.apfsim, "-q", "--restart", str(copy / "checkpoint.bin")],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    check("HDF5 restart on 2 ranks: exit 0", done.returncode == 0, done.stderr[-1500:])
    with h5py.File(copy / "trajectory.h5", "r") as f, h5py.File(out / "h5" / "trajectory.h5", "r") as g:
        check("HDF5 restart: /state and /time equal to the whole run's",
              np.array_equal(f["state"][...], g["state"][...]) and np.array_equal(f["time"][...], g["time"][...]))


GRID_CFG = """simulation: {{ dimension = 3; t_end = 0.5; steps = 500; stability = "ignore"; diagnostics = false; }};
potential: {{ type = "quadratic"; target = [1.0, 1.0, 2.0]; }};
control: {{ law = "gradient"; gain = 2.0; damping = 1.0; }};
formation: {{ stiffness = 20.0; damping = 0.5; edges = {{ type = "radius"; radius = 1.5; }}; rest_length = "initial"; }};
robots = {{ layout = "grid"; rows = {rows}; cols = {cols}; layers = {layers}; spacing = 1.0; origin = [-1.0, 0.5, 0.25];
  velocity = [0.0, 0.0, 0.5]; }};
start = {{ offset = [0.5, 0.0, -0.25]; }};
"""


def mode_grid(args):
    from scipy.spatial import cKDTree
    out = Path(args.out)
    rows_, cols, layers = 3, 4, 3
    cfg = out / "grid.cfg"
    cfg.parent.mkdir(parents=True, exist_ok=True)
    cfg.write_text(GRID_CFG.format(rows=rows_, cols=cols, layers=layers))
    run(args, 0, cfg, out / "np1")
    # the layout, independently: robot k = (layer * rows + row) * cols + col
    k = np.arange(rows_ * cols * layers)
    q0 = np.stack([-1.0 + k % cols, 0.5 + (k // cols) % rows_, 0.25 + k // (rows_ * cols)], axis=1) + [0.5, 0, -0.25]
    table = (out / "np1" / "robots.dat").read_text().splitlines()[1:]
    names = [line.split()[0] for line in table]
    got_q0 = np.array([[float(x) for x in line.split()[1:4]] for line in table])
    check("grid with layers: r<k> at origin + (col, row, layer) spacing, moved by start.offset",
          names == [f"r{i}" for i in k] and np.array_equal(got_q0, q0), "\n".join(table[:5]))
    pairs = sorted(cKDTree(q0).query_pairs(1.5))
    edges = [tuple(line.split()[:2]) for line in (out / "np1" / "edges.dat").read_text().splitlines()[1:]]
    check(f"radius edges in R^3 = scipy cKDTree's pairs ({len(pairs)}: axis neighbours and face diagonals)",
          edges == [(f"r{i}", f"r{j}") for i, j in pairs], f"{len(edges)} vs {len(pairs)}")
    model = Model(q0, v0=np.tile([0, 0, 0.5], (len(k), 1)), target=(1.0, 1.0, 2.0), law="gradient",
                  potential="quadratic", gain=2.0, c=1.0, ks=20.0, kd=0.5, obstacles=(), workspace=((0, 0, 0), 1e9))
    model.edges = pairs
    model.rests = [np.linalg.norm(q0[i] - q0[j]) for i, j in pairs]
    t, got = apfsim_states(out / "np1", names)
    err = np.max(np.abs(got - model.rk4(0.5, 500)))
    moved = np.max(np.abs(got[-1] - got[0]))
    check(f"the grid's run against numpy RK4 (max difference {err:.2e} < 1e-10; the states moved by {moved:.2f})",
          err < 1e-10 and moved > 0.1)
    for n in (2, 3):
        run(args, n, cfg, out / f"np{n}", 'simulation.exchange="neighbor"')
        check(f"grid on {n} ranks, neighbor exchange = 1 rank", same_files(out / "np1", out / f"np{n}"))
    done = run(args, 0, "configs/swarm_grid_1000.cfg", out / "plane", "robots.layers=2", "robots.rows=10",
               "robots.cols=10", expect=1)
    check("2-D: robots.layers other than 1 refused", "robots.layers" in done.stderr, done.stderr[-800:])


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mode", choices=["config", "model", "ranks", "restart", "hdf5", "grid"])
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", required=True)
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    {"config": mode_config, "model": mode_model, "ranks": mode_ranks, "restart": mode_restart, "hdf5": mode_hdf5, "grid": mode_grid}[args.mode](args)
    return summary_line("check_space", args.mode)


if __name__ == "__main__":
    sys.exit(main())
