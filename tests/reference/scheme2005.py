#!/usr/bin/env python3
"""The 2005 scheme (step coupling + direction probe), written independently of apfsim.

Written from the text of docs/model.md and README.md only (no code shared with src/):

* step coupling: u_i and f_i are computed once per step from the samples at t_n and held
  over the four classic RK4 stages; only the viscous term -c v_i uses the stage velocity:

      dq_i/dt = v_i,   m_i dv_i/dt = (u_i(t_n) - f_i(t_n)) - c v_i

* probe: D directions e_m at angles 2 pi m / D (m = 0..D-1), radius delta; take the
  direction with the most negative (phi(q + delta e_m) - phi(q)) / delta (the first one on
  ties), none if no value is negative; u_i = k_f e (or 0).  phi is the Koditschek-Rimon
  function gamma / (gamma^kappa + prod beta_k)^(1/kappa) evaluated directly (not in
  logarithms), and 1 outside free space.
* formation: f_i = sum over edges (i,j) of (k_s C_ij + k_d dC_ij/dt) (q_i - q_j).

Two checks against an apfsim run (tests/reference/README.md, "The 2005 scheme"):

replay   every step of the run is recomputed from the run's own state at t_n (the files
         print %.17g, so the state is exact) and compared with the run's state at t_{n+1}.
         The probe's argmin is discontinuous; a step whose recomputation differs is only
         accepted if the direction apfsim took (identified by trying every direction) is
         within TIE_TOL of the best one in probe value: a near tie that rounding decides.
         Every such step is listed.
free     this program's own trajectory from the configuration, compared with the run's
         rows (max |dx|, |dy| and |dvx|, |dvy|); the steps where this trajectory's
         direction choice differs from the one taken at the run's state are listed.

Usage:
  scheme2005.py CONFIG [--run RUN_DIR] [--log LOG] [--tol T] [--vtol T] [--replay-tol T]
                [--expect-edge-error E] [--expect-stop ROBOT,DISC,T] [--expect-nan-after T0,T1]
                [--expect-edge-error-reaches E,T0,T1] [--expect-rows N] [--replay-all] [--measure]
Exit status 0 when every requested check passes, 1 otherwise, 2 for bad usage.
"""

import argparse
import math
import os
import re
import sys

import libconf
import numpy as np

TIE_TOL = 1e-12     # probe values (units of phi per length) closer than this are a tie
MAX_IDENTIFY = 20   # differing steps whose apfsim direction is searched for (and listed)
NCOLS = 5


class Fail(Exception):
    pass


def closest_gap(vals, choice):
    """how far each decision of the probe is from another decision: with a direction chosen,
    the gap to the runner-up (or to 0, where "none" would win); with none chosen, the best
    value's distance to 0"""
    srt = np.partition(vals, 1, axis=-1)
    return np.where(choice >= 0, np.minimum(srt[..., 1] - srt[..., 0], -srt[..., 0]), srt[..., 0])


# ---------------------------------------------------------------------------------------
# configuration (the keys the 2005 cases use; defaults of README's table)
# ---------------------------------------------------------------------------------------
class Model:
    def __init__(self, path):
        with open(path) as fh:
            cfg = libconf.load(fh)
        sim, pot = cfg["simulation"], cfg["potential"]
        ctl = cfg.get("control", {})
        frm = cfg.get("formation", {})
        robots = cfg["robots"]
        self.t0 = float(sim.get("t_start", 0.0))
        self.t1 = float(sim["t_end"])
        if "steps" in sim:
            self.steps = int(sim["steps"])
        else:
            self.steps = int(round((self.t1 - self.t0) / float(sim["dt"])))
        self.h = (self.t1 - self.t0) / self.steps
        if sim.get("coupling", "stage") != "step":
            raise Fail(f"{path}: simulation.coupling is not \"step\" (this is the 2005 scheme)")
        self.names = [str(r["name"]) for r in robots]
        self.n = len(robots)
        self.q0 = np.array([[float(a) for a in r["position"]] for r in robots])
        self.v0 = np.array([[float(a) for a in r.get("velocity", (0.0, 0.0))] for r in robots])
        self.m = np.array([float(r.get("mass", 1.0)) for r in robots])
        self.law = ctl.get("law", "gradient")
        if self.law != "normalized" or pot.get("gradient", "analytic") != "probe":
            raise Fail(f"{path}: the 2005 scheme needs control.law = \"normalized\" and gradient = \"probe\"")
        self.kf = float(ctl.get("gain", 1.0))
        self.c = float(ctl.get("damping", 0.0))
        self.ks = float(frm.get("stiffness", 0.0))
        self.kd = float(frm.get("damping", 0.0))
        edges = frm.get("edges", "complete")
        if edges == "complete":
            self.edges = [(i, j) for i in range(self.n) for j in range(i + 1, self.n)]
        else:
            self.edges = [(self.names.index(a), self.names.index(b)) for a, b in edges]
        self.I = np.array([e[0] for e in self.edges])
        self.J = np.array([e[1] for e in self.edges])
        rest = frm.get("rest_length", "initial")
        if rest == "initial":
            self.d = np.hypot(*(self.q0[self.I] - self.q0[self.J]).T)
        else:
            self.d = np.full(len(self.edges), float(rest))
        if pot["type"] != "navigation":
            raise Fail(f"{path}: only the navigation potential (the 2005 case 2) is implemented")
        self.target = np.array([float(a) for a in pot.get("target", (0.0, 0.0))])
        self.kappa = float(pot.get("kappa", 2.0))
        # discs: (cx, cy, r, sign): beta = sign (|q - c|^2 - r^2); the workspace first
        self.discs, self.disc_names = [], []
        if "workspace" in pot:
            ws = pot["workspace"]
            c = ws.get("center", (0.0, 0.0))
            self.discs.append((float(c[0]), float(c[1]), float(ws["radius"]), -1.0))
            self.disc_names.append("workspace")
        for k, ob in enumerate(pot.get("obstacles", ())):
            self.discs.append((float(ob["center"][0]), float(ob["center"][1]), float(ob["radius"]), 1.0))
            self.disc_names.append(f"obstacle {k + 1}")
        probe = pot.get("probe", {})
        self.delta = float(probe.get("radius", 0.1))
        self.D = int(probe.get("directions", 360))
        ang = np.array([2.0 * math.pi * mm / self.D for mm in range(self.D)])
        self.e = np.stack([np.cos(ang), np.sin(ang)], axis=1)       # (D, 2)
        self.offsets = np.concatenate([np.zeros((1, 2)), self.delta * self.e])
        self.incidence = np.zeros((self.n, len(self.edges)))
        for k, (i, j) in enumerate(self.edges):
            self.incidence[i, k] = 1.0
            self.incidence[j, k] = -1.0

    # ---- potential ---------------------------------------------------------------------
    def betas(self, X, Y):
        return np.array([s * ((X - cx) ** 2 + (Y - cy) ** 2 - r * r) for cx, cy, r, s in self.discs])

    def phi(self, X, Y):
        """phi at points of any shape; 1 outside free space"""
        free = True
        beta = 1.0
        for cx, cy, r, s in self.discs:
            b = s * ((X - cx) ** 2 + (Y - cy) ** 2 - r * r)
            free = free & (b > 0)
            beta = beta * b
        gamma = (X - self.target[0]) ** 2 + (Y - self.target[1]) ** 2
        with np.errstate(all="ignore"):
            val = gamma / (gamma ** self.kappa + beta) ** (1.0 / self.kappa)
        return np.where(free, val, 1.0)

    def probe_values(self, Q):
        """(phi(q + delta e_m) - phi(q)) / delta for Q of shape (..., 2): shape (..., D)"""
        P = Q[..., None, :] + self.offsets                   # (..., D + 1, 2), q itself first
        ph = self.phi(P[..., 0], P[..., 1])
        return (ph[..., 1:] - ph[..., :1]) / self.delta

    def control(self, Q):
        """u (..., 2), the chosen direction index (-1 = none) and the probe values"""
        vals = self.probe_values(Q)
        best = np.argmin(vals, axis=-1)                  # the first of equal minima
        vbest = np.take_along_axis(vals, best[..., None], axis=-1)[..., 0]
        ok = vbest < 0
        u = np.where(ok[..., None], self.kf * self.e[best], 0.0)
        return u, np.where(ok, best, -1), vals

    # ---- formation ---------------------------------------------------------------------
    def formation(self, Q, V):
        """f (..., n, 2) for Q, V (..., n, 2)"""
        r = Q[..., self.I, :] - Q[..., self.J, :]            # (..., edges, 2)
        C = np.sum(r * r, axis=-1) - self.d ** 2
        Cd = 2.0 * np.sum(r * (V[..., self.I, :] - V[..., self.J, :]), axis=-1)
        F = (self.ks * C + self.kd * Cd)[..., None] * r
        return np.einsum("ie,...ed->...id", self.incidence, F)   # +F on i, -F on j

    # ---- one step of the 2005 scheme -----------------------------------------------------
    def held_step(self, Q, V, u, f):
        """classic RK4 over one step with u - f held, -c v at the stage velocities"""
        h, c, m = self.h, self.c, self.m[:, None]
        a = (u - f) / m

        def acc(v):
            return a - c * v / m

        k1q, k1v = V, acc(V)
        k2q, k2v = V + 0.5 * h * k1v, acc(V + 0.5 * h * k1v)
        k3q, k3v = V + 0.5 * h * k2v, acc(V + 0.5 * h * k2v)
        k4q, k4v = V + h * k3v, acc(V + h * k3v)
        Qn = Q + (h / 6.0) * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
        Vn = V + (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
        return Qn, Vn

    def step(self, Q, V):
        u, choice, vals = self.control(Q)
        return self.held_step(Q, V, u, self.formation(Q, V)) + (choice, closest_gap(vals, choice))

    def outside(self, Q):
        """(robot, disc) pairs of robots outside free space (beta_k <= 0)"""
        b = self.betas(Q[:, 0], Q[:, 1])                 # (discs, n)
        return [(i, k) for i in range(self.n) for k in range(len(self.discs)) if not b[k, i] > 0]

    def edge_errors(self, Q):
        r = Q[..., self.I, :] - Q[..., self.J, :]
        return np.abs(np.sqrt(np.sum(r * r, axis=-1)) - self.d)


# ---------------------------------------------------------------------------------------
# the free run
# ---------------------------------------------------------------------------------------
def free_run(model):
    """the whole run; continues after a robot leaves free space until the state is not
    finite or t_end, as the 2005 program did. Returns a dict."""
    Q, V = model.q0.copy(), model.v0.copy()
    traj_q, traj_v, choices, gaps = [Q.copy()], [V.copy()], [], []
    first_exit = None
    nan_step = None
    with np.errstate(all="ignore"):
        for n in range(model.steps):
            Q, V, choice, gap = model.step(Q, V)
            choices.append(choice)
            gaps.append(gap)
            traj_q.append(Q.copy())
            traj_v.append(V.copy())
            if not (np.all(np.isfinite(Q)) and np.all(np.isfinite(V))):
                nan_step = n + 1
                break
            if first_exit is None:
                out = model.outside(Q)
                if out:
                    first_exit = (n + 1, out)
    return {"q": np.array(traj_q), "v": np.array(traj_v), "choices": np.array(choices), "gaps": np.array(gaps),
            "first_exit": first_exit, "nan_step": nan_step}


# ---------------------------------------------------------------------------------------
# apfsim's files
# ---------------------------------------------------------------------------------------
def read_run(run_dir, model):
    """rows t x vx y vy of every robot; (t, Q (n_t, n, 2), V (n_t, n, 2))"""
    data = []
    for name in model.names:
        path = os.path.join(run_dir, f"Robot{name}.dat")
        try:
            with open(path) as fh:
                text = fh.read()
        except OSError as e:
            raise Fail(f"{path}: cannot read: {e.strerror}")
        if not text.endswith("\n"):
            raise Fail(f"{path}: truncated: last line has no newline")
        rows = []
        for lineno, line in enumerate(text.split("\n")[:-1], start=1):
            if line.startswith("#"):
                continue
            fields = line.split(" ")
            try:
                vals = [float(x) for x in fields]
            except ValueError:
                vals = []
            if len(vals) != NCOLS or not all(math.isfinite(v) for v in vals):
                raise Fail(f"{path}:{lineno}: malformed or non-finite row {line[:60]!r}")
            rows.append(vals)
        if not rows:
            raise Fail(f"{path}: no data rows")
        data.append(np.array(rows))
    lens = {len(d) for d in data}
    if len(lens) != 1:
        raise Fail(f"{run_dir}: the robots' files have different row counts {sorted(lens)}")
    t = data[0][:, 0]
    for d, name in zip(data, model.names):
        if not np.array_equal(d[:, 0], t):
            raise Fail(f"{run_dir}: Robot{name}.dat has other times than Robot{model.names[0]}.dat")
    n_rows = len(t)
    expect_t = model.t0 + np.arange(n_rows) * model.h
    if np.max(np.abs(t - expect_t)) > 1e-9:
        raise Fail(f"{run_dir}: the rows are not one per step (t_n = t_start + n h, h = {model.h:g}); "
                   "run with simulation.output_every = 1")
    Q = np.stack([np.stack([d[:, 1], d[:, 3]], axis=1) for d in data], axis=1)
    V = np.stack([np.stack([d[:, 2], d[:, 4]], axis=1) for d in data], axis=1)
    return t, Q, V


def replay(model, Q, V, tol, steps):
    """recompute the given steps n from the run's state at t_n; returns (max defect |q|,
    |v| over the steps where the directions agree, the near ties, the choices)"""
    max_dq = max_dv = 0.0
    ties = []
    choices = np.full((len(Q) - 1, model.n), -2)
    steps = np.asarray(steps, dtype=int)
    for s in range(0, len(steps), 2000):
        idx = steps[s:s + 2000]
        Qs, Vs = Q[idx], V[idx]
        u, choice, vals = model.control(Qs)
        f = model.formation(Qs, Vs)
        Qn, Vn = model.held_step(Qs, Vs, u, f)
        choices[idx] = choice
        dq = np.abs(Qn - Q[idx + 1]).max(axis=2)       # (steps, n)
        dv = np.abs(Vn - V[idx + 1]).max(axis=2)
        bad = ~((dq <= tol) & (dv <= tol))
        for k, i in zip(*np.nonzero(bad)):
            # which direction (or none) reproduces apfsim's step for robot i? (u_i enters
            # only robot i's step: the formation force is held from t_n)
            n = int(idx[k])
            mine = int(choice[k, i])
            if len(ties) >= MAX_IDENTIFY:     # enough evidence: count, do not search
                ties.append({"step": n, "t": model.t0 + n * model.h, "robot": model.names[i],
                             "mine": mine, "apfsim": None, "gap": None})
                continue
            cand = [(-1, np.zeros(2))] + [(mm, model.kf * model.e[mm]) for mm in range(model.D)]
            found = None
            for mm, ui in cand:
                uu = u[k].copy()
                uu[i] = ui
                q1, v1 = model.held_step(Qs[k], Vs[k], uu, f[k])
                if max(np.abs(q1[i] - Q[n + 1, i]).max(), np.abs(v1[i] - V[n + 1, i]).max()) <= tol:
                    found = mm
                    break
            vmine = vals[k, i, mine] if mine >= 0 else 0.0
            vtheirs = None if found is None else (vals[k, i, found] if found >= 0 else 0.0)
            ties.append({"step": n, "t": model.t0 + n * model.h, "robot": model.names[i],
                         "mine": mine, "apfsim": found, "gap": None if found is None else vtheirs - vmine})
        good = ~bad
        if np.any(good):
            max_dq = max(max_dq, float(dq[good].max()))
            max_dv = max(max_dv, float(dv[good].max()))
    return max_dq, max_dv, ties, choices


def measure(model, fr):
    """the free-run comparison's tolerance, measured: (1) the free run again with a relative
    perturbation of 2^-52 (one rounding) added to every state component after every step,
    three seeds; (2) the free run with the probe's decision at its closest call replaced by
    the runner-up (what a tie decided the other way would do)"""
    Q0, V0 = model.q0.copy(), model.v0.copy()
    # up to t_end, or up to the step where a robot first leaves free space (apfsim stops)
    last = len(fr["q"]) if fr["first_exit"] is None else fr["first_exit"][0]
    ref_q, ref_v = fr["q"][:last], fr["v"][:last]
    print(f"measured over t = {model.t0:g}..{model.t0 + (last - 1) * model.h:.6g}")
    eps = 2.0 ** -52
    for seed in (1, 2, 3):
        rng = np.random.default_rng(seed)
        Q, V = Q0.copy(), V0.copy()
        dq = dv = 0.0
        flips = 0
        for n in range(len(ref_q) - 1):
            Q, V, choice, _ = model.step(Q, V)
            flips += int(np.sum(choice != fr["choices"][n]))
            Q = Q * (1 + eps * rng.uniform(-1, 1, Q.shape))
            V = V * (1 + eps * rng.uniform(-1, 1, V.shape))
            dq = max(dq, float(np.abs(Q - ref_q[n + 1]).max()))
            dv = max(dv, float(np.abs(V - ref_v[n + 1]).max()))
        print(f"rounding perturbation, seed {seed}: max |dq| {dq:.3e}, |dv| {dv:.3e}; "
              f"{flips} probe decisions changed")
    g = fr["gaps"][:last - 1]
    k, i = np.unravel_index(np.argmin(g), g.shape)
    Q, V = ref_q[k].copy(), ref_v[k].copy()
    u, choice, vals = model.control(Q)
    order = np.argsort(vals[i])
    alt = order[1] if order[0] == choice[i] else order[0]
    u[i] = model.kf * model.e[alt] if vals[i, alt] < 0 else 0.0
    Q, V = model.held_step(Q, V, u, model.formation(Q, V))
    dq = dv = 0.0
    for n in range(k + 1, len(ref_q) - 1):
        dq = max(dq, float(np.abs(Q - ref_q[n]).max()))
        dv = max(dv, float(np.abs(V - ref_v[n]).max()))
        Q, V, _, _ = model.step(Q, V)
    print(f"one decision changed at the closest call (t = {model.t0 + k * model.h:.6g}, robot "
          f"{model.names[i]}: direction {choice[i]} -> {alt}): max |dq| {dq:.3e}, |dv| {dv:.3e}")


def summary_edge_error(log_path):
    with open(log_path) as fh:
        text = fh.read()
    m = re.search(r"formation error  max \| \|r_ij\| - d_ij \| = ([0-9.eE+-]+) ", text)
    if not m:
        raise Fail(f"{log_path}: no summary line 'formation error  max | |r_ij| - d_ij | = ...'")
    return float(m.group(1)), text


def digits_match(value, expected):
    """value printed with as many decimals as `expected` (a string) is `expected`"""
    dec = len(expected.split(".")[1]) if "." in expected else 0
    return f"{value:.{dec}f}" == expected


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("config")
    ap.add_argument("--run", help="apfsim's output directory (output_every = 1)")
    ap.add_argument("--log", help="apfsim's standard output and error (for its summary)")
    ap.add_argument("--tol", type=float, help="free run vs apfsim: max position difference")
    ap.add_argument("--vtol", type=float, help="free run vs apfsim: max velocity difference")
    ap.add_argument("--replay-tol", type=float, default=1e-12,
                    help="one step recomputed from apfsim's state vs apfsim's next state")
    ap.add_argument("--replay-all", action="store_true",
                    help="recompute every step from the run's state, also those equal to the free run's")
    ap.add_argument("--measure", action="store_true",
                    help="measure how rounding-level perturbations and one probe decision changed at "
                         "the closest call grow along the free run (for the tolerance), then exit")
    ap.add_argument("--expect-edge-error", metavar="E",
                    help="max edge error of the run, to the printed digits (e.g. 0.0133)")
    ap.add_argument("--expect-edge-error-reaches", metavar="E,T0,T1",
                    help="the free run's max edge error first reaches E at a step in (T0, T1]")
    ap.add_argument("--expect-stop", metavar="ROBOT,DISC,T",
                    help="the free run's first robot outside free space, the disc, the time (printed digits)")
    ap.add_argument("--expect-nan-after", metavar="T0,T1",
                    help="the free run's state becomes non-finite at a step in (T0, T1]")
    ap.add_argument("--expect-rows", type=int, help="rows per file of the run")
    a = ap.parse_args(argv)
    failures = []

    def check(ok, msg):
        print(("ok   " if ok else "FAIL ") + msg)
        if not ok:
            failures.append(msg)

    try:
        model = Model(a.config)
        print(f"{a.config}: {model.n} robots, h = {model.h:g}, {model.steps} steps, "
              f"probe D = {model.D}, radius {model.delta:g}, k_f = {model.kf:g}, c = {model.c:g}, "
              f"k_s = {model.ks:g}, k_d = {model.kd:g}")
        fr = free_run(model)
        if a.measure:
            measure(model, fr)
            return 0
        nsteps = len(fr["q"]) - 1
        t_free = model.t0 + np.arange(nsteps + 1) * model.h
        finite = np.all(np.isfinite(fr["q"]), axis=(1, 2))
        ee = model.edge_errors(fr["q"])                   # (n_t, edges)
        ee_max = float(np.nanmax(np.where(finite[:, None], ee, np.nan)))
        k_ee = int(np.argmax(np.where(finite, np.max(ee, axis=1), -1.0)))
        print(f"free run: {nsteps} steps to t = {t_free[-1]:.6g}; max edge error {ee_max:.6g} "
              f"(t = {t_free[k_ee]:.4g})")
        fe = fr["first_exit"]
        if fe is not None:
            n, out = fe
            print("  first left free space at t = %.6g (step %d): %s" % (
                t_free[n], n, ", ".join(f"robot {model.names[i]} ({model.disc_names[k]})" for i, k in out)))
        if fr["nan_step"] is not None:
            print(f"  state non-finite at t = {t_free[fr['nan_step']]:.6g} (step {fr['nan_step']}); "
                  f"last finite t = {t_free[fr['nan_step'] - 1]:.6g}")
        if a.expect_edge_error:
            check(digits_match(ee_max, a.expect_edge_error),
                  f"free run: max edge error {ee_max:.6g} is {a.expect_edge_error} to the printed digits")
        if a.expect_edge_error_reaches:
            ev, t0, t1 = (float(x) for x in a.expect_edge_error_reaches.split(","))
            over = np.nonzero(finite & (np.max(ee, axis=1) >= ev))[0]
            tr = t_free[over[0]] if len(over) else None
            check(tr is not None and t0 < tr <= t1 + 1e-12,
                  f"free run: max edge error first >= {ev:g} at t = {tr} (expected in ({t0:g}, {t1:g}])")
        if a.expect_stop:
            rob, disc, tt = a.expect_stop.split(",")
            got = "none" if fe is None else ", ".join(
                f"{model.names[i]} {model.disc_names[k]} at t = {t_free[fe[0]]:.6g}" for i, k in fe[1])
            ok = (fe is not None and len(fe[1]) == 1 and model.names[fe[1][0][0]] == rob
                  and model.disc_names[fe[1][0][1]] == disc and digits_match(t_free[fe[0]], tt))
            check(ok, f"free run: first to leave free space: {got} (expected {rob} {disc} at t = {tt})")
        if a.expect_nan_after:
            t0, t1 = (float(x) for x in a.expect_nan_after.split(","))
            ns = fr["nan_step"]
            tn = None if ns is None else t_free[ns]
            check(tn is not None and t0 < tn <= t1 + 1e-12,
                  f"free run: state non-finite from t = {tn} (expected in ({t0:g}, {t1:g}])")

        if a.run:
            t, Q, V = read_run(a.run, model)
            print(f"run {a.run}: {len(t)} rows, t = {t[0]:.6g}..{t[-1]:.6g}")
            rows = a.expect_rows if a.expect_rows is not None else model.steps + 1
            check(len(t) == rows, f"run: {len(t)} rows per file (expected {rows})")
            n_finite = len(fr["q"]) - (fr["nan_step"] is not None)
            check(n_finite >= len(t), f"free run: finite over the run's {len(t)} rows ({n_finite} finite states)")
            m = min(len(t), len(fr["q"]))
            # steps whose state at t_n or t_{n+1} is not bit for bit the free run's are
            # recomputed from the run's state; the others are the free run's own steps
            same = np.all(fr["q"][:m] == Q[:m], axis=(1, 2)) & np.all(fr["v"][:m] == V[:m], axis=(1, 2))
            redo = [n for n in range(len(t) - 1)
                    if a.replay_all or not (n + 1 < m and same[n] and same[n + 1])]
            dq, dv, ties, run_choices = replay(model, Q, V, a.replay_tol, redo)
            redo_set = set(redo)
            own = [n for n in range(len(t) - 1) if n not in redo_set]
            run_choices[own] = fr["choices"][own]
            print(f"replay: {len(t) - 1 - len(redo)} of the run's {len(t) - 1} steps are bit for bit the free "
                  f"run's steps; {len(redo)} recomputed from the run's states: max defect |q| {dq:.3e}, "
                  f"|v| {dv:.3e} (tol {a.replay_tol:g}) where the directions agree, {len(ties)} robot-steps "
                  "where they do not")
            check(dq <= a.replay_tol and dv <= a.replay_tol, "replay: defect within --replay-tol")
            for tie in ties[:MAX_IDENTIFY]:
                ok = tie["apfsim"] is not None and tie["gap"] is not None and abs(tie["gap"]) <= TIE_TOL
                theirs = "no direction (nor none) reproduces apfsim's step" if tie["gap"] is None else \
                    f"apfsim's is {tie['apfsim']}, probe-value gap {tie['gap']:.3e}"
                check(ok, f"replay: step {tie['step']} (t = {tie['t']:.6g}) robot {tie['robot']}: direction "
                          f"{tie['mine']} here; {theirs} (a tie if <= {TIE_TOL:g})")
            if len(ties) > MAX_IDENTIFY:
                check(False, f"replay: {len(ties) - MAX_IDENTIFY} more robot-steps differ (not searched)")
            if ties and all(tie["gap"] is not None and abs(tie["gap"]) <= TIE_TOL for tie in ties):
                # a tie that rounding decided the other way: from there on the two runs
                # legitimately differ (by ~1e-5, README); compare the rows before it
                m = min(m, min(tie["step"] for tie in ties) + 1)
                print(f"free run vs the run: compared up to the first tie, t = {t[m - 1]:.6g}")
            with np.errstate(invalid="ignore"):
                eq = np.abs(fr["q"][:m] - Q[:m]).max(axis=(1, 2))
                ev = np.abs(fr["v"][:m] - V[:m]).max(axis=(1, 2))
            ok_rows = np.isfinite(eq) & np.isfinite(ev)
            eq_max = float(eq[ok_rows].max()) if ok_rows.all() else math.nan
            ev_max = float(ev[ok_rows].max()) if ok_rows.all() else math.nan
            k = int(np.argmax(eq)) if ok_rows.all() else -1
            diff = np.nonzero(fr["choices"][:m - 1] != run_choices[:m - 1])
            g = fr["gaps"][:m - 1]
            k2, i2 = np.unravel_index(np.argmin(g), g.shape)
            print(f"free run: closest call of the probe: gap {g[k2, i2]:.3e} between the decision made and "
                  f"another (t = {t_free[k2]:.6g}, robot {model.names[i2]}); rounding of a probe value ~1e-14")
            print(f"free run vs the run over {m} rows: max |dq| {eq_max:.3e} (t = {t[k]:.4g}), max |dv| "
                  f"{ev_max:.3e}; direction choices differ at {len(diff[0])} robot-steps")
            for n, i in list(zip(*diff))[:20]:
                print(f"  t = {t[n]:.6g} robot {model.names[i]}: {fr['choices'][n, i]} (free run) vs "
                      f"{run_choices[n, i]} (at the run's state)")
            if a.tol is not None:
                check(eq_max <= a.tol, f"free run vs the run: position {eq_max:.3e} <= tol {a.tol:g}")
            if a.vtol is not None:
                check(ev_max <= a.vtol, f"free run vs the run: velocity {ev_max:.3e} <= vtol {a.vtol:g}")
            if a.expect_edge_error:
                er = float(model.edge_errors(Q).max())
                check(digits_match(er, a.expect_edge_error),
                      f"run's rows: max edge error {er:.6g} is {a.expect_edge_error} to the printed digits")
        if a.log:
            if not a.expect_edge_error:
                raise Fail("--log needs --expect-edge-error")
            e_log, _ = summary_edge_error(a.log)
            check(digits_match(e_log, a.expect_edge_error),
                  f"apfsim's summary: formation error {e_log:g} is {a.expect_edge_error} to the printed digits")
    except (Fail, OSError, KeyError, ValueError) as e:
        print(f"scheme2005.py: FAIL: {e}", file=sys.stderr)
        return 1
    if failures:
        print(f"scheme2005.py: FAIL: {len(failures)} check(s) failed", file=sys.stderr)
        return 1
    print("scheme2005.py: PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
