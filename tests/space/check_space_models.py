#!/usr/bin/env python3
"""The robot models, the actuator limit, the IMEX split, the 2005 step coupling and
controller plugins in 3-D (issue 24; docs/model.md, "3-D"), each checked against numpy /
scipy written in this file from docs/model.md's equations, never from apfsim's output, and
each on 1 and 3 ranks with the same files.

    check_space_models.py single --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        single integrators in R^3 (dq/dt = (u - f) / c, state (q, 0)): four robots with the
        navigation function against a numpy RK4 at the same step, the velocity columns 0,
        and with the step coupling against numpy's forward Euler q + h (u - f) / c; the
        unicycle refused as a planar robot, a z velocity of a single integrator refused.
    check_space_models.py limit ...
        control.max_acceleration in 3-D: the commanded a = (u - f) / m scaled to |a| =
        alpha where it is larger, against a numpy RK4 of the same law, and the robot-stages
        where it bound (summary.json's saturated_stages) counted as numpy counts them.
    check_space_models.py imex ...
        ARKode's IMEX split (arkode.imex = true, ARK4(3)6L: springs and dq/dt = v implicit)
        in 3-D, adaptive, against solve_ivp (DOP853, rtol 1e-12), and its fixed step's
        order (4: the errors at two steps).
    check_space_models.py step ...
        the 2005 step coupling in 3-D (u_i - f_i sampled at t_n and held over the step, only
        -c v at the stage values) against a numpy RK4 of that held system, with k_d and a mass.
    check_space_models.py plugin ...
        a controller plugin in 3-D (examples/controllers/gradient.c built with cc, ABI
        version 2: ctx->dimension, 6 doubles a state, u of 3): its Robot*.dat byte-identical
        to the built-in gradient law's, which equals a numpy RK4; a plugin of ABI version 1
        refused in 3-D (it knows the plane only) and still run in 2-D; Olfati-Saber's
        flocking (examples/controllers/flocking.c) in R^3 keeps the mean velocity and
        reaches velocity consensus.
Prints one line per check and "check_space_models MODE: P passed, F failed"; exit 1 on a failure.
"""
import argparse
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from check_harness import ROOT, check, rows, run, same_files, summary_line  # noqa: E402

TARGET = np.array([2.5, 2.5, 1.0])


def tetrahedron(corner=(-2.5, -4.0, -1.0)):
    base = np.array([[0, 0, 0], [1, 0, 0], [0.5, math.sqrt(3) / 2, 0], [0.5, math.sqrt(3) / 6, math.sqrt(2 / 3)]])
    return base + np.array(corner)


# ---- the equations of docs/model.md, in numpy ------------------------------------------

class Swarm:
    """Robots in R^3 on the complete graph: m dv/dt = u - c v - f (double integrators) or
    dq/dt = (u - f) / c (single), u the gradient or normalized law of the quadratic well or
    the navigation function (ball workspace, ball obstacles), f the penalty spring-dampers."""

    def __init__(self, q0, model="double", law="normalized", potential="navigation", gain=5.0, c=3.0, ks=300.0,
                 kd=0.0, rest=1.0, mass=None, alpha=None, kappa=1.6):
        self.q0 = np.array(q0, float)
        self.n = len(self.q0)
        self.model, self.law, self.potential = model, law, potential
        self.gain, self.c, self.ks, self.kd, self.rest, self.kappa = gain, c, ks, kd, rest, kappa
        self.mass = np.ones(self.n) if mass is None else np.array(mass, float)
        self.alpha = alpha
        self.edges = [(i, j) for i in range(self.n) for j in range(i + 1, self.n)]
        self.saturated = 0

    def grad_phi(self, q):
        g = q - TARGET
        if self.potential == "quadratic":
            return g
        gamma = g @ g
        balls = [(np.zeros(3), 5.2, -1.0), (np.zeros(3), 1.5, 1.0)]  # workspace, obstacle
        betas = [s * ((q - c) @ (q - c) - r * r) for c, r, s in balls]
        beta = math.prod(betas)
        grad_beta = sum(s * 2 * (q - c) * math.prod(b for m, b in enumerate(betas) if m != k)
                        for k, (c, r, s) in enumerate(balls))
        base = gamma ** self.kappa + beta
        grad_base = self.kappa * gamma ** (self.kappa - 1) * 2 * g + grad_beta
        return 2 * g / base ** (1 / self.kappa) - gamma / self.kappa * base ** (-1 / self.kappa - 1) * grad_base

    def control(self, q):
        u = np.zeros_like(q)
        for i in range(self.n):
            grad = self.grad_phi(q[i])
            if self.law == "normalized":
                norm = np.linalg.norm(grad)
                u[i] = -self.gain * grad / norm if norm > 0 else 0
            else:
                u[i] = -self.gain * grad
        return u

    def forces(self, q, v):
        f = np.zeros_like(q)
        for i, j in self.edges:
            r, s = q[i] - q[j], v[i] - v[j]
            m = self.ks * (r @ r - self.rest ** 2) + self.kd * 2 * (r @ s)
            f[i] += m * r
            f[j] -= m * r
        return f

    def split(self, y):
        return y[:3 * self.n].reshape(self.n, 3), y[3 * self.n:].reshape(self.n, 3)

    def commanded(self, y):
        """u - f at y (the part the limit and the step coupling act on)"""
        q, v = self.split(y)
        return self.control(q) - self.forces(q, v)

    def rates(self, y, held=None):
        """dy/dt; held: u - f of the step's start (the step coupling), else at y"""
        q, v = self.split(y)
        command = self.commanded(y) if held is None else held
        if self.model == "single":
            return np.concatenate([(command / self.c).ravel(), np.zeros(3 * self.n)])
        if self.alpha is not None:  # |a| <= alpha: a = (u - f) / m scaled along itself
            for i in range(self.n):
                most = self.alpha * self.mass[i]
                norm = np.linalg.norm(command[i])
                if norm > most:
                    command[i] = command[i] * (most / norm)
                    self.saturated += 1
        a = (command - self.c * v) / self.mass[:, None]
        return np.concatenate([v.ravel(), a.ravel()])

    def y0(self):
        return np.concatenate([self.q0.ravel(), np.zeros(3 * self.n)])

    def rk4(self, t_end, steps, coupling="stage"):
        """classic RK4 at h = t_end / steps (the step coupling: u - f held from each step's start)"""
        h, y = t_end / steps, self.y0()
        out = [y.copy()]
        for _ in range(steps):
            held = self.commanded(y) if coupling == "step" else None
            k1 = self.rates(y, held)
            k2 = self.rates(y + h / 2 * k1, held)
            k3 = self.rates(y + h / 2 * k2, held)
            k4 = self.rates(y + h * k3, held)
            y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            out.append(y.copy())
        return np.array(out)

    def exact(self, t_end, times):
        sol = solve_ivp(lambda t, y: self.rates(y), (0, t_end), self.y0(), method="DOP853", rtol=1e-12,
                        atol=1e-13, t_eval=times)
        return sol.y.T


# ---- apfsim's side ------------------------------------------------------------------------

NAMES = "ABCD"


def write_cfg(path, model="double_integrator", law="normalized", potential="navigation", ks=300.0, kd=0.0,
              t_end=0.5, steps=1000, mass_b=1.0, extra="", sim_extra="", velocities=None, workspace=5.2, c=3.0):
    q0 = tetrahedron()
    speeds = [""] * 4 if velocities is None else [f" velocity = [{v[0]!r}, {v[1]!r}, {v[2]!r}];" for v in velocities]
    robots = ",\n".join(f'  {{ name = "{n}"; position = [{float(q[0])!r}, {float(q[1])!r}, {float(q[2])!r}]; model = "{model}";'
                        f'{" mass = " + repr(mass_b) + ";" if n == "B" else ""}{w} }}' for n, q, w in zip(NAMES, q0, speeds))
    obstacles = "{ center = [0.0, 0.0, 0.0]; radius = 1.5; }" if potential == "navigation" else ""
    text = f"""simulation: {{ dimension = 3; t_end = {t_end}; steps = {steps}; output_every = 1;{sim_extra}
  stability = "ignore"; diagnostics = false; }};
potential: {{ type = "{potential}"; target = [2.5, 2.5, 1.0]; kappa = 1.6;
  workspace = {{ center = [0.0, 0.0, 0.0]; radius = {workspace}; }}; obstacles = ( {obstacles} ); }};
control: {{ law = "{law}"; gain = 5.0; damping = {c}; }};
formation: {{ stiffness = {ks}; damping = {kd}; edges = "complete"; rest_length = 1.0; }};
robots = (
{robots} );
{extra}
"""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text)
    return path


def states(out):
    """(t, y) in Swarm's order (all q, then all v) from Robot*.dat's t x vx y vy z vz"""
    data = [rows(Path(out) / f"Robot{n}.dat") for n in NAMES]
    q = np.stack([d[:, [1, 3, 5]] for d in data], axis=1)
    v = np.stack([d[:, [2, 4, 6]] for d in data], axis=1)
    return data[0][:, 0], np.concatenate([q.reshape(len(q), -1), v.reshape(len(v), -1)], axis=1)


def on_ranks(args, cfg, out, *sets, within=None):
    """the run on 1 and 3 ranks: (t, y) of the first, the files byte-identical (within: the
    states equal to that, for ARKode's implicit solves, whose reductions sum by rank)"""
    run(args, 0, cfg, out / "np1", *sets)
    run(args, 3, cfg, out / "np3", *sets)
    if within is None:
        check(f"{Path(cfg).name} {' '.join(sets)}: 3 ranks = 1 rank (Robot*.dat byte-identical)",
              same_files(out / "np1", out / "np3"))
    else:
        apart = np.max(np.abs(states(out / "np1")[1] - states(out / "np3")[1]))
        check(f"{Path(cfg).name} {' '.join(sets)}: 3 ranks = 1 rank to {apart:.1e} (< {within:g}: the reductions' "
              "sums by rank, as in the plane)", apart < within)
    return states(out / "np1")


def summary(out):
    return json.loads((Path(out) / "summary.json").read_text())


# ---- modes ----------------------------------------------------------------------------------

def mode_single(args):
    out = Path(args.out)
    cfg = write_cfg(out / "single.cfg", model="single_integrator")
    t, got = on_ranks(args, cfg, out / "stage")
    ref = Swarm(tetrahedron(), model="single").rk4(0.5, 1000)
    err = np.max(np.abs(got - ref))
    moved = np.max(np.abs(got[-1, :12] - got[0, :12]))
    check(f"single integrators in R^3: numpy RK4 of dq/dt = (u - f)/c (max difference {err:.2e} < 1e-10; "
          f"moved {moved:.2f}, z by {np.ptp(got[:, 2]):.2f})", err < 1e-10 and moved > 0.5 and np.ptp(got[:, 2]) > 0.05)
    check("single integrators: the velocity columns (the state's velocity slots) are 0", np.all(got[:, 12:] == 0))
    t, got = on_ranks(args, cfg, out / "step", 'simulation.coupling="step"')
    swarm = Swarm(tetrahedron(), model="single")
    y, h, euler = swarm.y0(), 0.5 / 1000, [swarm.y0()]
    for _ in range(1000):  # the held command makes RK4 forward Euler
        y = y + h * swarm.rates(y)
        euler.append(y.copy())
    err = np.max(np.abs(got - np.array(euler)))
    check(f"single integrators, step coupling: numpy forward Euler q + h (u - f)/c (max difference {err:.2e} < 1e-11)",
          err < 1e-11)
    # the unicycle is planar; a single integrator has no velocity state (z neither)
    done = run(args, 0, write_cfg(out / "unicycle.cfg", model="unicycle"), out / "unicycle", expect=1)
    check("unicycle refused in 3-D as a planar robot, with the file, line and key",
          re.search(r"unicycle\.cfg:\d+: robots\[0\]\.model: the unicycle is a planar robot .* 2-D only", done.stderr)
          is not None, done.stderr[-1500:])
    done = run(args, 0, cfg, out / "zvelocity", "robots[2].velocity=[0.0, 0.0, 0.5]", expect=1)
    check("a single integrator's z velocity refused (expected [0, 0, 0])",
          re.search(r"robots\[2\]\.velocity: a \"single_integrator\" robot's velocity is its command, not a state: "
                    r"expected \[0, 0, 0\]", done.stderr) is not None, done.stderr[-1500:])


def mode_limit(args):
    out = Path(args.out)
    cfg = write_cfg(out / "limit.cfg", law="gradient", potential="quadratic", kd=1.0, mass_b=2.0, t_end=2.0,
                    steps=2000)
    t, got = on_ranks(args, cfg, out / "limit", "control.max_acceleration=8.0")
    swarm = Swarm(tetrahedron(), law="gradient", potential="quadratic", kd=1.0, mass=[1, 2, 1, 1], alpha=8.0)
    ref = swarm.rk4(2.0, 2000)
    err = np.max(np.abs(got - ref))
    check(f"max_acceleration = 8 in 3-D: numpy RK4 of the limited law (max difference {err:.2e} < 1e-10)",
          err < 1e-10)
    counted = summary(out / "limit" / "np1")["saturated_stages"]
    total = 4 * 4 * 2000
    check(f"saturated robot-stages: {counted} as numpy counts ({swarm.saturated}), bound in part of the run "
          f"(0 < {counted} < {total})", counted == swarm.saturated and 0 < counted < total)
    check("... the same count on 3 ranks", summary(out / "limit" / "np3")["saturated_stages"] == counted)
    free = Swarm(tetrahedron(), law="gradient", potential="quadratic", kd=1.0, mass=[1, 2, 1, 1]).rk4(2.0, 2000)
    check(f"... and the limit changed the run (from the unlimited one by {np.max(np.abs(free - ref)):.2f})",
          np.max(np.abs(free - ref)) > 0.1)


def mode_imex(args):
    out = Path(args.out)
    cfg = write_cfg(out / "imex.cfg", ks=3000.0, kd=2.0, mass_b=2.0, t_end=0.5, steps=100,
                    sim_extra=' integrator = "arkode";',
                    extra='arkode: { imex = true; method = "ARKODE_ARK436L2SA_ERK_6_3_4"; };')
    swarm = Swarm(tetrahedron(), ks=3000.0, kd=2.0, mass=[1, 2, 1, 1])
    t, got = on_ranks(args, cfg, out / "adaptive", "arkode.adaptive=true", "arkode.rtol=1e-9", "arkode.atol=1e-11",
                      "simulation.output_every=10", within=1e-7)
    err = np.max(np.abs(got - swarm.exact(0.5, t)))
    check(f"IMEX in 3-D, adaptive (rtol 1e-9): solve_ivp (max difference {err:.2e} < 1e-6; "
          f"z moved {np.ptp(got[:, 2]):.2f})", err < 1e-6 and np.ptp(got[:, 2]) > 0.05)
    exact = swarm.exact(0.5, [0.5])[-1]
    errors = []
    for steps in (200, 400):
        run(args, 0, cfg, out / f"fixed{steps}", f"simulation.steps={steps}", "arkode.rtol=1e-12", "arkode.atol=1e-14")
        errors.append(np.max(np.abs(states(out / f"fixed{steps}")[1][-1] - exact)))
    ratio = errors[0] / errors[1]
    check(f"IMEX fixed step: errors {errors[0]:.2e}, {errors[1]:.2e}, ratio {ratio:.1f} (order 4: 16 +- 40 %)",
          errors[1] < 1e-5 and 16 * 0.6 < ratio < 16 * 1.4)


def mode_step(args):
    out = Path(args.out)
    cfg = write_cfg(out / "step.cfg", kd=1.0, mass_b=2.0, ks=300.0, t_end=1.0, steps=4000)
    t, got = on_ranks(args, cfg, out / "step", 'simulation.coupling="step"')
    swarm = Swarm(tetrahedron(), kd=1.0, ks=300.0, mass=[1, 2, 1, 1])
    ref = swarm.rk4(1.0, 4000, coupling="step")
    err = np.max(np.abs(got - ref))
    stage = swarm.rk4(1.0, 4000)
    apart = np.max(np.abs(stage - ref))
    check(f"step coupling in 3-D: numpy RK4 with u - f held over each step (max difference {err:.2e} < 1e-10; "
          f"the stage coupling's run {apart:.1e} apart)", err < 1e-10 and apart > 1e3 * max(err, 1e-16))
    check("summary.json: coupling \"step\"", summary(out / "step" / "np1")["coupling"] == "step")


PLUGIN_V1 = r"""
#include <apfsim/controller.h>
int apf_controller_abi_version(void) { return 1; }
int apf_controller_init(apf_controller_context *ctx) { (void)ctx; return 0; }
int apf_controller_compute(apf_controller_context *ctx, const apf_controller_state *state, double *u)
{
    for (int l = 0; l < state->n_owned; ++l) {
        const double *s = state->states + 4 * (state->owned_offset + l);
        double grad[2];
        ctx->gradient(ctx, l, s, grad);
        u[2 * l] = -ctx->gain * grad[0];
        u[2 * l + 1] = -ctx->gain * grad[1];
    }
    return 0;
}
void apf_controller_destroy(apf_controller_context *ctx) { (void)ctx; }
"""


def build_plugin(source, so):
    done = subprocess.run(["cc", "-shared", "-fPIC", "-I", str(ROOT / "include"), str(source), "-o", str(so), "-lm"],
                          capture_output=True, text=True, timeout=120)
    check(f"{Path(source).name} built with cc against include/apfsim/controller.h", done.returncode == 0,
          done.stderr[-800:])


def mode_plugin(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    build_plugin(ROOT / "examples" / "controllers" / "gradient.c", out / "gradient.so")
    cfg = write_cfg(out / "plugin.cfg", law="gradient", potential="quadratic", kd=1.0, mass_b=2.0)
    t, builtin = on_ranks(args, cfg, out / "builtin")
    ref = Swarm(tetrahedron(), law="gradient", potential="quadratic", kd=1.0, mass=[1, 2, 1, 1]).rk4(0.5, 1000)
    err = np.max(np.abs(builtin - ref))
    check(f"gradient law in 3-D: numpy RK4 (max difference {err:.2e} < 1e-10)", err < 1e-10)
    plugin = ('control.law="plugin"', f'control.plugin="{out / "gradient.so"}"')
    on_ranks(args, cfg, out / "plugin", *plugin)
    check("the gradient plugin's 3-D u (3 components, at 6-double states): Robot*.dat byte-identical to the "
          "built-in law's", same_files(out / "builtin" / "np1", out / "plugin" / "np1"))
    z = np.ptp(states(out / "plugin" / "np1")[1][:, 2])
    check(f"... and its z moved by {z:.2f} (u_z used)", z > 0.3)
    run(args, 0, cfg, out / "plugin_limited", *plugin, "control.max_acceleration=3.0")
    run(args, 0, cfg, out / "builtin_limited", "control.max_acceleration=3.0")
    check("the plugin with the actuator limit = the built-in law with it (files byte-identical)",
          same_files(out / "builtin_limited", out / "plugin_limited"))
    # Olfati-Saber's flocking (examples/controllers/flocking.c) in R^3: with k_s = c = 0 its
    # pairwise antisymmetric u keeps the mean velocity, and the velocities reach consensus
    build_plugin(ROOT / "examples" / "controllers" / "flocking.c", out / "flocking.so")
    v0 = [[0.5, 0.0, -0.4], [0.0, 0.3, 0.6], [-0.2, -0.3, 0.0], [0.1, 0.2, -0.5]]
    cfg = write_cfg(out / "flocking.cfg", law="plugin", potential="quadratic", ks=0.0, c=0.0, velocities=v0,
                    workspace=100.0, t_end=4.0, steps=4000, extra="")
    t, got = on_ranks(args, cfg, out / "flocking", f'control.plugin="{out / "flocking.so"}"')
    v = got[:, 12:].reshape(len(t), 4, 3)
    drift = np.max(np.abs(v.mean(axis=1) - np.mean(v0, axis=0)))
    spread = [np.max(np.abs(v[k] - v[k].mean(axis=0))) for k in (0, -1)]
    check(f"flocking in 3-D: the mean velocity kept ({drift:.1e} < 1e-12), the velocities' spread "
          f"{spread[0]:.2f} -> {spread[1]:.3f} (consensus, z too)", drift < 1e-12 and spread[1] < spread[0] / 5)
    cfg = write_cfg(out / "plugin.cfg", law="gradient", potential="quadratic", kd=1.0, mass_b=2.0)
    (out / "v1.c").write_text(PLUGIN_V1)
    build_plugin(out / "v1.c", out / "v1.so")
    done = run(args, 2, cfg, out / "v1", 'control.law="plugin"', f'control.plugin="{out / "v1.so"}"', expect=1)
    check("a plugin of ABI version 1 refused in 3-D (it knows the plane only), with the file and key",
          re.search(r"plugin\.cfg(:\d+)?: control\.plugin: .*v1\.so: the plugin was built for controller ABI version 1, "
                    r"which knows the plane only: a 3-D run \(simulation\.dimension = 3\) needs version 2",
                    done.stderr) is not None, done.stderr[-1500:])
    sets = ("simulation.t_end=0.5", "simulation.steps=1000", "control.law=\"gradient\"")
    run(args, 0, "configs/case2_navigation.cfg", out / "plane_builtin", *sets)
    run(args, 0, "configs/case2_navigation.cfg", out / "plane_v1", *sets[:2], 'control.law="plugin"',
        f'control.plugin="{out / "v1.so"}"')
    check("... and run in 2-D: case 2's files byte-identical to the built-in gradient law's",
          same_files(out / "plane_builtin", out / "plane_v1"))


def main():
    parser = argparse.ArgumentParser()
    modes = {"single": mode_single, "limit": mode_limit, "imex": mode_imex, "step": mode_step, "plugin": mode_plugin}
    parser.add_argument("mode", choices=list(modes))
    parser.add_argument("--apfsim", required=True)
    parser.add_argument("--mpiexec", required=True)
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    modes[args.mode](args)
    return summary_line("check_space_models", args.mode)


if __name__ == "__main__":
    sys.exit(main())
