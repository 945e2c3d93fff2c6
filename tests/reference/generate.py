#!/usr/bin/env python3
"""Independent centralized reference solver for apfsim.

Reads an apfsim config (libconfig syntax, parsed with the ``libconf`` package), builds the
full ODE of all robots (docs/model.md)

    dq_i/dt = v_i
    m_i dv_i/dt = u_i - c v_i - f_i

and integrates it with SciPy ``solve_ivp(method="DOP853", rtol=1e-12, atol=1e-12)``,
sampling the solution every ``--dt-out`` seconds (default 0.01) from t_start to t_end.

Independence from apfsim: the potential phi is written down symbolically (SymPy) from its
definition and its gradient is obtained by symbolic differentiation (``sympy.diff``) and
``lambdify``; the log-space formulas apfsim uses are NOT used here.  The formation forces
are assembled edge by edge with numpy; the summation order is irrelevant for a reference.

Output: OUTDIR/Robot<name>.dat in the format of docs/output.md (4 header lines starting
with '#', then rows ``t x vx y vy`` printed with %.17g); the first header line names this
generator instead of the apfsim version.

Defaults for keys missing in a config (same as apfsim's schema):
    simulation.t_start      = 0
    control.gain            = 1
    control.damping         = 0
    formation.damping       = 0
    formation.edges         = "complete"   (pairs i < j in the order (0,1),(0,2),...,(1,2),...)
    formation.rest_length   = "initial"    (each edge's length at t_start)
    potential.kappa         = 2
    robots[].mass           = 1
    robots[].velocity       = [0, 0]
Keys that only concern apfsim's numerics (steps, dt, integrator, coupling, gradient,
output_dir, output_every, probe) are ignored: the reference is the exact ODE.

While integrating, a terminal event stops the run if a robot leaves free space (some
beta_k <= 0, k = 0 being the workspace); the solution is also checked on a grid 10x finer
than the output for the minimum clearance, the maximum formation (edge) error
|r_ij| - d_ij, and, for the normalized law, for robots whose gradient gets close to zero
(where u = -k_f grad/|grad| is not smooth).

Usage:
    generate.py CONFIG OUTDIR [--dt-out 0.01 | --every K]
    generate.py --all [--case NAME ...]   # regenerate the committed cases under tests/reference/
"""

import argparse
import math
import os
import sys
import time

import libconf
import numpy as np
import scipy
import sympy as sp
from scipy.integrate import solve_ivp

GENERATOR = "tests/reference/generate.py"
RTOL = 1e-12
ATOL = 1e-12

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))

# The committed cases. For each: the name (tests/reference/<name>/), the config (relative
# to the repository root), the MPI rank counts its regression test runs apfsim on, and
# `every`: None = reference rows every --dt-out (0.01) s and apfsim writes every step;
# k = apfsim's rows exactly (every k steps of the config's h, t_start and t_end always)
# and the regression run uses output_every = k. rk4_error.py writes all of it into
# tolerances.txt, which tests/reference/CMakeLists.txt reads.
CASES = [
    # name             config                                ranks    every
    ("case1",          "configs/case1_quadratic.cfg",        "3",     None),
    ("case2",          "configs/case2_navigation.cfg",       "3",     None),
    ("case2_gradient", "tests/configs/case2_gradient.cfg",   "3",     None),
    ("five_robots",    "tests/configs/five_robots.cfg",      "5",     None),
    ("four_damped",    "tests/configs/four_damped.cfg",      "4,3",   None),
    ("shifted_start",  "tests/configs/shifted_start.cfg",    "3,2",   None),
    ("output_every",   "tests/configs/output_every.cfg",     "3",     7),
]


def case_entry(name):
    for c in CASES:
        if c[0] == name:
            return c
    raise ConfigError(f"no committed case {name!r}")


DEFAULTS = {
    "t_start": 0.0,
    "gain": 1.0,
    "damping": 0.0,
    "formation_damping": 0.0,
    "edges": "complete",
    "rest_length": "initial",
    "kappa": 2.0,
    "mass": 1.0,
    "velocity": (0.0, 0.0),
}


class ConfigError(Exception):
    pass


def _get(group, key, default=None, required=False):
    if group is not None and key in group:
        return group[key]
    if required:
        raise ConfigError(f"missing required key '{key}'")
    return default


def _vec2(v, what):
    try:
        a = [float(x) for x in v]
    except TypeError:
        raise ConfigError(f"{what}: expected a 2-vector, got {v!r}")
    if len(a) != 2:
        raise ConfigError(f"{what}: expected a 2-vector, got {v!r}")
    return np.array(a)


class Case:
    """Everything the ODE needs, read from a config file."""

    def __init__(self, path):
        self.path = path
        with open(path) as fh:
            cfg = libconf.load(fh)
        sim = _get(cfg, "simulation", {})
        pot = _get(cfg, "potential", required=True)
        ctl = _get(cfg, "control", {})
        frm = _get(cfg, "formation", {})
        robots = _get(cfg, "robots", required=True)

        self.t_start = float(_get(sim, "t_start", DEFAULTS["t_start"]))
        self.t_end = float(_get(sim, "t_end", required=True))
        if not self.t_end > self.t_start:
            raise ConfigError("simulation.t_end must be > t_start")
        # apfsim's fixed step, only used by rk4_error.py
        steps = _get(sim, "steps")
        dt = _get(sim, "dt")
        if steps is not None:
            self.steps = int(steps)
        elif dt is not None:
            self.steps = int(round((self.t_end - self.t_start) / float(dt)))
        else:
            self.steps = None

        self.names = [str(r["name"]) for r in robots]
        if len(set(self.names)) != len(self.names):
            raise ConfigError("duplicate robot names")
        self.n = len(self.names)
        self.q0 = np.array([_vec2(r["position"], f"robot {r['name']} position") for r in robots])
        self.v0 = np.array([_vec2(_get(r, "velocity", DEFAULTS["velocity"]),
                                  f"robot {r['name']} velocity") for r in robots])
        self.mass = np.array([float(_get(r, "mass", DEFAULTS["mass"])) for r in robots])
        if np.any(self.mass <= 0):
            raise ConfigError("robot masses must be > 0")

        self.law = str(_get(ctl, "law", "gradient"))
        if self.law not in ("gradient", "normalized"):
            raise ConfigError(f"control.law: unknown '{self.law}'")
        self.kf = float(_get(ctl, "gain", DEFAULTS["gain"]))
        self.c = float(_get(ctl, "damping", DEFAULTS["damping"]))

        self.ks = float(_get(frm, "stiffness", 0.0))
        self.kd = float(_get(frm, "damping", DEFAULTS["formation_damping"]))
        edges = _get(frm, "edges", DEFAULTS["edges"])
        if isinstance(edges, str):
            if edges != "complete":
                raise ConfigError(f"formation.edges: expected \"complete\" or a list, got {edges!r}")
            self.edges = [(i, j) for i in range(self.n) for j in range(i + 1, self.n)]
        else:
            idx = {nm: k for k, nm in enumerate(self.names)}
            self.edges = []
            for e in edges:
                if len(e) != 2 or e[0] not in idx or e[1] not in idx or e[0] == e[1]:
                    raise ConfigError(f"formation.edges: bad edge {e!r}")
                self.edges.append((idx[e[0]], idx[e[1]]))
        self.I = np.array([e[0] for e in self.edges], dtype=int)
        self.J = np.array([e[1] for e in self.edges], dtype=int)
        rest = _get(frm, "rest_length", DEFAULTS["rest_length"])
        if isinstance(rest, str):
            if rest != "initial":
                raise ConfigError(f"formation.rest_length: expected a number or \"initial\", got {rest!r}")
            self.rest = np.linalg.norm(self.q0[self.I] - self.q0[self.J], axis=1) if self.edges else np.zeros(0)
        else:
            self.rest = np.full(len(self.edges), float(rest))

        self.ptype = str(_get(pot, "type", required=True))
        self.target = _vec2(_get(pot, "target", required=True), "potential.target")
        self.kappa = float(_get(pot, "kappa", DEFAULTS["kappa"]))
        # obstacles: list of (center, radius, sign): beta = sign * (|q-c|^2 - r^2)
        self.discs = []
        self.disc_names = []
        if self.ptype == "navigation":
            ws = _get(pot, "workspace")
            if ws is not None:
                self.discs.append((_vec2(ws["center"], "workspace.center"), float(ws["radius"]), -1.0))
                self.disc_names.append("workspace")
            for k, ob in enumerate(_get(pot, "obstacles", ())):
                self.discs.append((_vec2(ob["center"], f"obstacle {k+1} center"), float(ob["radius"]), 1.0))
                self.disc_names.append(f"obstacle {k + 1}")
        elif self.ptype != "quadratic":
            raise ConfigError(f"potential.type: unknown '{self.ptype}'")

        self._build_potential()

    # ---- potential, symbolically ------------------------------------------------------
    def _build_potential(self):
        x, y = sp.symbols("x y", real=True)
        xT, yT = sp.symbols("xT yT", real=True)
        params = [xT, yT]
        values = [self.target[0], self.target[1]]
        gamma = (x - xT) ** 2 + (y - yT) ** 2
        betas = []
        if self.ptype == "quadratic":
            phi = gamma / 2
        else:
            kap = sp.Symbol("kappa", positive=True)
            params.append(kap)
            values.append(self.kappa)
            for k, (cen, rad, sign) in enumerate(self.discs):
                cx, cy, rr = sp.symbols(f"cx{k} cy{k} r{k}", real=True)
                params += [cx, cy, rr]
                values += [cen[0], cen[1], rad]
                d2 = (x - cx) ** 2 + (y - cy) ** 2
                betas.append(d2 - rr ** 2 if sign > 0 else rr ** 2 - d2)
            beta = sp.Mul(*betas) if betas else sp.Integer(1)
            phi = gamma / (gamma ** kap + beta) ** (1 / kap)
        grad = [sp.diff(phi, x), sp.diff(phi, y)]
        args = [x, y] + params
        fphi = sp.lambdify(args, phi, "numpy")
        fgrad = sp.lambdify(args, grad, "numpy", cse=True)
        fbeta = [sp.lambdify(args, b, "numpy") for b in betas]
        vals = [float(v) for v in values]

        def phi_fn(X, Y):
            return np.broadcast_to(fphi(X, Y, *vals), np.shape(X)).astype(float)

        tx, ty = vals[0], vals[1]

        def grad_fn(X, Y):
            with np.errstate(invalid="ignore", divide="ignore"):
                gx, gy = fgrad(X, Y, *vals)
            gx = np.broadcast_to(gx, np.shape(X)).astype(float)
            gy = np.broadcast_to(gy, np.shape(X)).astype(float)
            # SymPy writes d(gamma^kappa) as kappa gamma^kappa grad(gamma) / gamma: 0/0 at
            # the target itself, where the gradient is 0 (the minimum of phi).
            at = ((np.asarray(X) - tx) ** 2 + (np.asarray(Y) - ty) ** 2) == 0
            if np.any(at):
                gx = np.where(at, 0.0, gx)
                gy = np.where(at, 0.0, gy)
            return gx, gy

        def beta_fn(X, Y):
            """array (n_discs, len(X)) of beta_k, or shape (0, len(X))"""
            if not fbeta:
                return np.zeros((0,) + np.shape(X))
            return np.array([np.broadcast_to(f(X, Y, *vals), np.shape(X)) for f in fbeta], dtype=float)

        self.phi = phi_fn
        self.grad = grad_fn
        self.beta = beta_fn

    # ---- the ODE -----------------------------------------------------------------------
    # state layout: y = [x_0, y_0, vx_0, vy_0, x_1, ...] (4 per robot)
    def y0(self):
        s = np.empty((self.n, 4))
        s[:, 0:2] = self.q0
        s[:, 2:4] = self.v0
        return s.ravel()

    def control(self, X, Y):
        gx, gy = self.grad(X, Y)
        if self.law == "gradient":
            return -self.kf * gx, -self.kf * gy
        nrm = np.hypot(gx, gy)
        safe = np.where(nrm > 0, nrm, 1.0)
        ux = np.where(nrm > 0, -self.kf * gx / safe, 0.0)
        uy = np.where(nrm > 0, -self.kf * gy / safe, 0.0)
        return ux, uy

    def formation_force(self, q, v):
        f = np.zeros((self.n, 2))
        if len(self.edges) == 0:
            return f
        r = q[self.I] - q[self.J]
        C = np.sum(r * r, axis=1) - self.rest ** 2
        Cd = 2.0 * np.sum(r * (v[self.I] - v[self.J]), axis=1)
        F = (self.ks * C + self.kd * Cd)[:, None] * r
        np.add.at(f, self.I, F)
        np.add.at(f, self.J, -F)
        return f

    def rhs(self, t, yv):
        s = yv.reshape(self.n, 4)
        q = s[:, 0:2]
        v = s[:, 2:4]
        ux, uy = self.control(q[:, 0], q[:, 1])
        f = self.formation_force(q, v)
        out = np.empty_like(s)
        out[:, 0:2] = v
        out[:, 2] = (ux - self.c * v[:, 0] - f[:, 0]) / self.mass
        out[:, 3] = (uy - self.c * v[:, 1] - f[:, 1]) / self.mass
        if not np.all(np.isfinite(out)):
            raise RuntimeError(f"non-finite right-hand side at t = {t:.17g}")
        return out.ravel()

    def min_beta(self, yv):
        if not self.discs:
            return 1.0
        s = yv.reshape(self.n, 4)
        return float(np.min(self.beta(s[:, 0], s[:, 1])))

    # ---- diagnostics -------------------------------------------------------------------
    def clearance(self, X, Y):
        """array (n_discs, ...) of the distance to each disc's boundary (>0 in free space)"""
        out = []
        for cen, rad, sign in self.discs:
            d = np.hypot(X - cen[0], Y - cen[1])
            out.append(d - rad if sign > 0 else rad - d)
        return np.array(out)


def output_times(case, dt_out, sub=1, every=None):
    """the output times, each interval between two divided into `sub` (the diagnostics'
    grid; every sub-th point is an output time). every = None: t_start + n dt_out up to
    t_end; every = k: apfsim's rows with output_every = k, i.e. t_start + n k h and t_end
    (h = (t_end - t_start) / steps)"""
    T = case.t_end - case.t_start
    if every is None:
        n_out = int(round(T / dt_out))
        if abs(n_out * dt_out - T) > 1e-9 * max(1.0, abs(case.t_end)):
            raise ConfigError(f"--dt-out {dt_out} does not divide [{case.t_start}, {case.t_end}]")
        k = np.arange(n_out * sub + 1)
        t = case.t_start + (k / sub) * dt_out  # k/sub exact at the output points
        t[-1] = case.t_end
        return t
    if case.steps is None:
        raise ConfigError("every = k needs simulation.steps or dt")
    idx = list(range(0, case.steps + 1, every))
    if idx[-1] != case.steps:
        idx.append(case.steps)                 # the t_end row apfsim always writes
    h = T / case.steps
    out = [case.t_start + n * h for n in idx]
    out[-1] = case.t_end
    fine = []
    for a, b in zip(out[:-1], out[1:]):
        fine += [a + (b - a) * j / sub for j in range(sub)]
    fine.append(out[-1])
    return np.array(fine)


def solve(case, dt_out=0.01, sub=10, rtol=RTOL, atol=ATOL, every=None):
    """Integrate; return (t_fine, Y_fine (n_t, 4n), every `sub`-th row is an output row)."""
    t_fine = output_times(case, dt_out, sub, every)

    def leave(t, yv):
        return case.min_beta(yv)

    leave.terminal = True
    leave.direction = -1
    if case.min_beta(case.y0()) <= 0:
        raise RuntimeError("a robot starts outside free space")
    sol = solve_ivp(case.rhs, (case.t_start, case.t_end), case.y0(), method="DOP853",
                    t_eval=t_fine, rtol=rtol, atol=atol,
                    events=leave if case.discs else None)
    if sol.status == 1:
        te = sol.t_events[0][0]
        s = sol.y_events[0][0].reshape(case.n, 4)
        b = case.beta(s[:, 0], s[:, 1])
        k, i = np.unravel_index(np.argmin(b), b.shape)
        raise RuntimeError(f"robot {case.names[i]} leaves free space ({case.disc_names[k]}) "
                           f"at t = {te:.6g}")
    if sol.status != 0:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return sol.t, sol.y.T, sol.nfev


def diagnostics(case, t, Y):
    S = Y.reshape(len(t), case.n, 4)
    X, Yp = S[:, :, 0], S[:, :, 1]
    d = {}
    if case.discs:
        cl = case.clearance(X, Yp)  # (n_discs, n_t, n)
        k, it, i = np.unravel_index(np.argmin(cl), cl.shape)
        d["min_clearance"] = (float(cl[k, it, i]), case.names[i], case.disc_names[k], float(t[it]))
        d["clearance_per_disc"] = []
        for k, nm in enumerate(case.disc_names):
            it, i = np.unravel_index(np.argmin(cl[k]), cl[k].shape)
            d["clearance_per_disc"].append((nm, float(cl[k, it, i]), case.names[i], float(t[it])))
        b = case.beta(X.ravel(), Yp.ravel())
        d["min_beta"] = float(b.min())
        if b.min() <= 0:
            raise RuntimeError("a robot left free space between events (beta <= 0 on the grid)")
    else:
        d["min_clearance"] = None
    if len(case.edges):
        r = S[:, case.I, 0:2] - S[:, case.J, 0:2]
        err = np.linalg.norm(r, axis=2) - case.rest[None, :]
        it, e = np.unravel_index(np.argmax(np.abs(err)), err.shape)
        i, j = case.edges[e]
        d["max_edge_error"] = (float(abs(err[it, e])), f"{case.names[i]}-{case.names[j]}", float(t[it]))
        d["max_rel_edge_error"] = float(np.max(np.abs(err) / case.rest[None, :]))
    cen = S[-1, :, 0:2].mean(axis=0)
    d["final_centroid"] = cen
    d["final_distance"] = float(np.linalg.norm(cen - case.target))
    dist_t = np.hypot(X - case.target[0], Yp - case.target[1])
    it, i = np.unravel_index(np.argmin(dist_t), dist_t.shape)
    d["min_target_distance"] = (float(dist_t[it, i]), case.names[i], float(t[it]))
    gx, gy = case.grad(X.ravel(), Yp.ravel())
    gn = np.hypot(gx, gy).reshape(X.shape)
    it, i = np.unravel_index(np.argmin(gn), gn.shape)
    d["min_grad_norm"] = (float(gn[it, i]), case.names[i], float(t[it]))
    # direction change of u between consecutive fine samples (normalized law: a jump
    # means the gradient passed through zero)
    ang = np.arctan2(gy, gx).reshape(X.shape)
    dang = np.abs(np.angle(np.exp(1j * np.diff(ang, axis=0))))
    it, i = np.unravel_index(np.argmax(dang), dang.shape)
    d["max_dir_jump"] = (float(dang[it, i]), case.names[i], float(t[it]))
    d["max_speed"] = float(np.max(np.hypot(S[:, :, 2], S[:, :, 3])))
    return d


def report(case_name, case, d, nfev, wall):
    lines = [f"{case_name}: {case.n} robots, {len(case.edges)} edges, law {case.law}, "
             f"potential {case.ptype}, t = {case.t_start:g}..{case.t_end:g}, "
             f"{nfev} RHS evaluations, {wall:.1f} s"]
    if d["min_clearance"] is not None:
        c, rob, ob, t = d["min_clearance"]
        lines.append(f"  min clearance      {c:.6g} (robot {rob}, {ob}, t = {t:.3f}); min beta {d['min_beta']:.3g} > 0")
        lines.append("    per disc: " + "; ".join(f"{nm} {c:.4g} ({rob}, t = {t:.2f})"
                                                for nm, c, rob, t in d["clearance_per_disc"]))
    if "max_edge_error" in d:
        e, ed, t = d["max_edge_error"]
        lines.append(f"  max edge error     {e:.6g} (edge {ed}, t = {t:.3f}); relative {d['max_rel_edge_error']:.3g}")
    cen = d["final_centroid"]
    lines.append(f"  final centroid     ({cen[0]:.6g}, {cen[1]:.6g}), distance to target {d['final_distance']:.6g}")
    m, rob, t = d["min_target_distance"]
    lines.append(f"  closest approach of a robot to the target {m:.6g} (robot {rob}, t = {t:.3f})")
    g, rob, t = d["min_grad_norm"]
    j, robj, tj = d["max_dir_jump"]
    lines.append(f"  min |grad phi| {g:.3g} (robot {rob}, t = {t:.3f}); largest change of the gradient "
                 f"direction between samples {math.degrees(j):.3g} deg (robot {robj}, t = {tj:.3f})")
    if case.law == "normalized" and (j > math.radians(45) or m < 1e-3):
        lines.append("  WARNING: a gradient passes (close to) zero: the normalized law is not smooth there")
    lines.append(f"  max speed          {d['max_speed']:.4g}")
    return "\n".join(lines)


def write_output(case, outdir, t, Y, config_label):
    os.makedirs(outdir, exist_ok=True)
    S = Y.reshape(len(t), case.n, 4)
    hdr0 = (f"# {GENERATOR} (SciPy {scipy.__version__} solve_ivp DOP853, rtol = atol = {RTOL:g}, "
            f"SymPy {sp.__version__} gradient)")
    for i, name in enumerate(case.names):
        path = os.path.join(outdir, f"Robot{name}.dat")
        with open(path, "w") as fh:
            fh.write(hdr0 + "\n")
            fh.write(f"# config: {config_label}\n")
            fh.write(f"# robot: {name} (index {i} of {case.n})\n")
            fh.write("# columns: t x vx y vy\n")
            for k in range(len(t)):
                x, yy, vx, vy = S[k, i]
                fh.write("%.17g %.17g %.17g %.17g %.17g\n" % (t[k], x, vx, yy, vy))


def config_label(path):
    ap = os.path.abspath(path)
    if ap.startswith(REPO + os.sep):
        return os.path.relpath(ap, REPO)
    return path


def run(config, outdir, dt_out, name=None, every=None):
    case = Case(config)
    w0 = time.time()
    sub = 10
    t, Y, nfev = solve(case, dt_out, sub, every=every)
    wall = time.time() - w0
    d = diagnostics(case, t, Y)
    write_output(case, outdir, t[::sub], Y[::sub], config_label(config))
    print(report(name or config_label(config), case, d, nfev, wall), flush=True)
    return case, d


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config", nargs="?", help="apfsim config file")
    ap.add_argument("outdir", nargs="?", help="output directory for Robot<name>.dat")
    ap.add_argument("--dt-out", type=float, default=0.01, help="output interval (default 0.01)")
    ap.add_argument("--all", action="store_true",
                    help="regenerate every committed case into tests/reference/<case>/")
    ap.add_argument("--case", dest="cases", action="append", default=[],
                    help="with --all: only this case (repeatable)")
    ap.add_argument("--every", type=int, default=None,
                    help="rows every EVERY steps of the config's h plus t_end, instead of --dt-out")
    a = ap.parse_args(argv)
    try:
        if a.all:
            if a.config or a.outdir:
                ap.error("--all takes no CONFIG/OUTDIR")
            for name, cfg, _ranks, every in CASES:
                if a.cases and name not in a.cases:
                    continue
                run(os.path.join(REPO, cfg), os.path.join(HERE, name), a.dt_out, name, every)
        else:
            if not (a.config and a.outdir):
                ap.error("CONFIG and OUTDIR are required (or --all)")
            run(a.config, a.outdir, a.dt_out, every=a.every)
    except (ConfigError, RuntimeError, OSError, KeyError, libconf.ConfigParseError) as e:
        print(f"generate.py: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
