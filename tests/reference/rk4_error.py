#!/usr/bin/env python3
"""Measure classic RK4's error against the DOP853 references, to justify the regression
tolerances (tests/reference/README.md, tests/reference/tolerances.txt).

For every committed case it integrates the same centralized ODE as generate.py (the same
SymPy-derived right-hand side) with fixed-step classic RK4, t_n = t_start + n h computed,
not accumulated, exactly as docs/model.md prescribes for apfsim's stage coupling, at the
step h the apfsim regression test uses (the config's steps/dt), at h/2 and at h/4, and
compares the positions and velocities at the reference's output times (every 0.01 s)
with the committed DOP853 files tests/reference/<case>/Robot<name>.dat.

It also estimates
  * the error of the reference itself: DOP853 at rtol = atol = 1e-13 vs the committed files;
  * how much rounding-level differences in the right-hand side grow along the trajectory:
    RK4 at h with apfsim's log-space gradient formula (written here in numpy) instead of
    the SymPy one, same h; this is what a correct apfsim would differ by from a perfect
    RK4 of the SymPy RHS, and is why no tolerance is set below 1e-9;
and recommends tol = max(10 x RK4 position error at h, 1e-9), rounded up to 1, 2 or 5
times a power of ten (and likewise a velocity tolerance).

Usage: rk4_error.py [--write] [CASE ...]
  --write   rewrite tests/reference/tolerances.txt (lines "case steps tol vtol ranks output_every config")
"""

import argparse
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import generate as gen  # noqa: E402

FLOOR = 1e-9
FACTOR = 10.0
HEADER = """\
# Written by tests/reference/rk4_error.py --write (cases from generate.py's CASES); read by
# tests/reference/CMakeLists.txt, where a line that does not parse is a configure error.
# case steps tol vtol ranks output_every config
#   tol, vtol: max |position|, |velocity| error (README.md, "Tolerances"); ranks: the MPI
#   rank counts of the regression runs (comma-separated); output_every: the run's setting
#   (1 = every step, the reference being every 0.01 s; k = the reference has the run's rows)
"""


def read_ref(case_name, case):
    rows = []
    for name in case.names:
        a = np.loadtxt(os.path.join(HERE, case_name, f"Robot{name}.dat"), comments="#")
        rows.append(a)
    t = rows[0][:, 0]
    # state (n_t, n, 4) in generate.py's layout x, y, vx, vy
    S = np.stack([np.stack([r[:, 1], r[:, 3], r[:, 2], r[:, 4]], axis=1) for r in rows], axis=1)
    return t, S


def rk4(f, t0, y0, h, steps, out_idx):
    """classic RK4; returns the states at the step indices out_idx (increasing, from 0)"""
    y = y0.copy()
    want = set(int(n) for n in out_idx)
    out = [y.copy()] if 0 in want else []
    for n in range(steps):
        t = t0 + n * h
        k1 = f(t, y)
        k2 = f(t + 0.5 * h, y + 0.5 * h * k1)
        k3 = f(t + 0.5 * h, y + 0.5 * h * k2)
        k4 = f(t + h, y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(y)):
            raise RuntimeError(f"RK4 state not finite at step {n + 1}")
        if n + 1 in want:
            out.append(y.copy())
    return np.array(out)


def rk4_step_coupled(case, h, steps, out_idx):
    """the 2005 scheme's 'step' coupling (docs/model.md): u_i and f_i from the samples at
    t_n held over the step, only -c v_i uses the stage values; to show that the tolerances
    tell the two schemes apart"""
    n = case.n
    y = case.y0()
    want = set(int(k) for k in out_idx)
    out = [y.copy()] if 0 in want else []
    for k in range(steps):
        s = y.reshape(n, 4)
        ux, uy = case.control(s[:, 0], s[:, 1])
        f = case.formation_force(s[:, 0:2], s[:, 2:4])
        ax = (ux - f[:, 0]) / case.mass
        ay = (uy - f[:, 1]) / case.mass

        def F(yy):
            ss = yy.reshape(n, 4)
            o = np.empty_like(ss)
            o[:, 0:2] = ss[:, 2:4]
            o[:, 2] = ax - case.c * ss[:, 2] / case.mass
            o[:, 3] = ay - case.c * ss[:, 3] / case.mass
            return o.ravel()

        k1 = F(y)
        k2 = F(y + 0.5 * h * k1)
        k3 = F(y + 0.5 * h * k2)
        k4 = F(y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(y)):
            return None
        if k + 1 in want:
            out.append(y.copy())
    return np.array(out)


def step_indices(t_ref, t0, h):
    """the RK4 step index of every reference time at step h (each must be a step time)"""
    idx = np.rint((t_ref - t0) / h).astype(int)
    if np.max(np.abs(t0 + idx * h - t_ref)) > 1e-9:
        raise RuntimeError(f"a reference time is not a multiple of h = {h:g} after t_start")
    return idx


def logspace_rhs(case):
    """apfsim's formulation of the same RHS (log-space navigation gradient, docs/model.md),
    used only to measure the effect of rounding-level differences in the RHS."""
    if case.ptype != "navigation":
        return None
    kap = case.kappa
    cen = np.array([d[0] for d in case.discs])
    rad = np.array([d[1] for d in case.discs])
    sgn = np.array([d[2] for d in case.discs])
    tq = case.target

    def grad(X, Y):
        q = np.stack([X, Y], axis=1)                       # (n, 2)
        d = q - tq
        gam = np.sum(d * d, axis=1)
        e = q[:, None, :] - cen[None, :, :]                # (n, K, 2)
        b = sgn[None, :] * (np.sum(e * e, axis=2) - rad[None, :] ** 2)
        gb = 2.0 * sgn[None, :, None] * e                   # grad beta_k
        L = np.sum(np.log(b), axis=1)
        with np.errstate(divide="ignore"):
            A = np.logaddexp(kap * np.log(gam), L)
        bracket = 2.0 * d - (gam / kap)[:, None] * np.sum(gb / b[:, :, None], axis=1)
        g = np.exp(L - (1.0 + 1.0 / kap) * A)[:, None] * bracket
        return g[:, 0], g[:, 1]

    class Alt:
        pass

    alt = Alt()
    alt.__dict__.update(case.__dict__)
    alt.grad = grad
    # bind Case's methods to the altered object
    alt.control = lambda X, Y: gen.Case.control(alt, X, Y)
    alt.formation_force = lambda q, v: gen.Case.formation_force(alt, q, v)
    return lambda t, y: gen.Case.rhs(alt, t, y)


def nice_ceil(x):
    """smallest 1, 2 or 5 times a power of ten that is >= x"""
    e = math.floor(math.log10(x))
    for m in (1, 2, 5, 10):
        if m * 10 ** e >= x * (1 - 1e-12):
            return m * 10.0 ** e
    return 10.0 ** (e + 1)


def errors(S_run, S_ref):
    dq = np.abs(S_run[:, :, 0:2] - S_ref[:, :, 0:2]).max()
    dv = np.abs(S_run[:, :, 2:4] - S_ref[:, :, 2:4]).max()
    return float(dq), float(dv)


def analyse(case_name, cfg, every_case=None, dt_out=0.01):
    case = gen.Case(os.path.join(gen.REPO, cfg))
    if case.steps is None:
        raise RuntimeError(f"{cfg}: no simulation.steps/dt")
    t_ref, S_ref = read_ref(case_name, case)
    expect_t = gen.output_times(case, dt_out, 1, every_case)
    if len(expect_t) != len(t_ref) or np.max(np.abs(expect_t - t_ref)) > 1e-9:
        raise RuntimeError(f"{case_name}: the committed reference times are not the case's output times")
    steps = case.steps
    T = case.t_end - case.t_start
    h0 = T / steps
    res = {"case": case_name, "steps": steps, "h": h0}
    out = []
    for lev in range(3):  # h, h/2, h/4
        st = steps * 2 ** lev
        h = T / st
        w = time.time()
        Y = rk4(case.rhs, case.t_start, case.y0(), h, st, step_indices(t_ref, case.t_start, h))
        S = Y.reshape(len(Y), case.n, 4)
        assert len(S) == len(t_ref)
        out.append(errors(S, S_ref) + (time.time() - w,))
    res["rk4"] = out
    # reference error estimate: DOP853 at 1e-13
    tf, Yf, _ = gen.solve(case, dt_out, 1, rtol=1e-13, atol=1e-13, every=every_case)
    res["ref_err"] = errors(Yf.reshape(len(tf), case.n, 4), S_ref)
    idx0 = step_indices(t_ref, case.t_start, h0)
    # rounding sensitivity: log-space RHS at the same h, vs the SymPy RHS RK4 at h
    alt = logspace_rhs(case)
    if alt is not None:
        Ya = rk4(alt, case.t_start, case.y0(), h0, steps, idx0)
        Yh = rk4(case.rhs, case.t_start, case.y0(), h0, steps, idx0)
        res["rounding"] = errors(Ya.reshape(len(Ya), case.n, 4), Yh.reshape(len(Yh), case.n, 4))
    else:
        res["rounding"] = None
    # the 2005 scheme's step coupling at the same h, as a scheme the test must reject
    with np.errstate(all="ignore"):
        Ys = rk4_step_coupled(case, h0, steps, idx0)
    res["step_coupling"] = None if Ys is None else errors(Ys.reshape(len(Ys), case.n, 4), S_ref)
    eh, vh = out[0][0], out[0][1]
    res["tol"] = nice_ceil(max(FACTOR * eh, FLOOR))
    res["vtol"] = nice_ceil(max(FACTOR * vh, FLOOR))
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="*")
    ap.add_argument("--write", action="store_true", help="rewrite tolerances.txt")
    a = ap.parse_args()
    cases = [c for c in gen.CASES if not a.cases or c[0] in a.cases]
    results = []
    for name, cfg, ranks, every in cases:
        r = analyse(name, cfg, every)
        r["ranks"], r["every"], r["config"] = ranks, every or 1, cfg
        results.append(r)
        (e1, v1, w1), (e2, v2, w2), (e3, v3, w3) = r["rk4"]
        print(f"{name}: steps {r['steps']}, h = {r['h']:g}")
        print(f"  RK4 h    : max |dq| {e1:.3e}  max |dv| {v1:.3e}  ({w1:.1f} s)")
        print(f"  RK4 h/2  : max |dq| {e2:.3e}  max |dv| {v2:.3e}  ratio q {e1 / e2:.2f} v {v1 / v2:.2f}")
        print(f"  RK4 h/4  : max |dq| {e3:.3e}  max |dv| {v3:.3e}  ratio q {e2 / e3:.2f} v {v2 / v3:.2f}")
        print(f"  reference (DOP853 1e-12 vs 1e-13): max |dq| {r['ref_err'][0]:.2e}  max |dv| {r['ref_err'][1]:.2e}")
        if r["rounding"] is not None:
            print(f"  RK4 h, log-space vs SymPy gradient: max |dq| {r['rounding'][0]:.2e}  max |dv| {r['rounding'][1]:.2e}")
        sc = r["step_coupling"]
        print("  step coupling (the 2005 scheme) at h: " +
              ("non-finite" if sc is None else f"max |dq| {sc[0]:.2e}  max |dv| {sc[1]:.2e}"))
        print(f"  recommended: tol {r['tol']:g}  vtol {r['vtol']:g}", flush=True)
    if a.write:
        if a.cases:
            sys.exit("--write needs all cases")
        with open(os.path.join(HERE, "tolerances.txt"), "w") as fh:
            fh.write(HEADER)
            for r in results:
                fh.write(f"{r['case']} {r['steps']} {r['tol']:g} {r['vtol']:g} {r['ranks']} {r['every']} "
                         f"{r['config']}\n")
        print("wrote tests/reference/tolerances.txt")


if __name__ == "__main__":
    main()
