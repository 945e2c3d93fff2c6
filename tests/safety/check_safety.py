#!/usr/bin/env python3
"""The safety filter's arithmetic (src/model/safety.c) against independent computations.

Usage: check_safety.py TEST_SAFETY PART [--instances N] [--seed S]

PART:
  qp       random QPs  min |a - g|^2  s.t.  n_k . a <= r_k,  |a| <= limit  in 2-D and 3-D
           (feasible and infeasible, with and without the limit, and degenerate ones:
           repeated and opposite rows, the optimum at a vertex, g feasible; each also with
           its rows reversed: the same answer to 1e-9, the fallback's to 1e-4)
           solved by test_safety's `qp` mode and by quadprog (Goldfarb-Idnani). The ball is
           not linear: with the limit active the reference is quadprog's projection of s g,
           s in (0, 1] found by bisection on |a(s)| = limit (the KKT conditions of the ball
           make a = proj(g / (1 + mu)); |a(s)| is monotone: the dual function is concave).
           (Repeated rows and opposite pairs that leave a hyperplane are merged for quadprog,
           whose active-set method fails on them.) Feasible: the C answer within 1e-9
           (relative to max(|g|, |a|, the limit)) of the reference.
           Infeasible: the largest violation min_a max_k (n_k . a - r_k) from scipy's
           linprog (no limit) or from bisection on t with quadprog (the limit: feasible iff
           the projection of 0 on {n . a <= r + t} lies in the ball), within 1e-9; the point
           inside the limit, and near the reference QP on the rows relaxed by that t.
  barrier  the rows and h of pairs, obstacles and the workspace against numpy from the
           issue's formulas (the pair's b_ij as written there), and the meaning of the rows:
           for random states and accelerations, the slack r - n . a (the pair: the sum of
           both robots' slacks) equals dh/dt + gamma h^3, dh/dt by finite differences of h
           along the motion (the derivation of every row, the workspace's included).
  loop     closed loops (robots that would collide, an obstacle, the workspace) with each
           robot's acceleration from test_safety's `filter` mode: wherever the QPs were
           feasible, dh/dt + gamma h^3 >= 0 for every barrier (dh/dt by finite differences
           along the motion), no gap below 0, each robot's smallest h (the ledger's) as
           numpy's; the same loop unfiltered breaks the certificate (the check can fail).
Prints "check_safety PART: N passed, M failed" and exits 1 on any failure.
"""
import argparse
import math
import subprocess
import sys

import numpy as np
import quadprog
from scipy.optimize import linprog

failures = []
passed = 0


def check(condition, message):
    """message: a string, or a function that makes it (only for a failure)"""
    global passed
    if condition:
        passed += 1
    else:
        message = message() if callable(message) else message
        failures.append(message)
        print("FAIL:", message)


def fmt(values):
    return " ".join(repr(float(x)) for x in values)


# ------------------------------------------------------------------------------------------
# QP references
# ------------------------------------------------------------------------------------------
def project(target, normals, bounds, equalities=0):
    """The point of {normals a <= bounds} (the first `equalities` rows as =) nearest target
    (quadprog); None if empty."""
    d = len(target)
    if len(bounds) == 0:
        return np.array(target, dtype=float)
    try:
        x = quadprog.solve_qp(np.eye(d), np.asarray(target, float), -normals.T.copy(), -bounds.copy(),
                              equalities)[0]
    except ValueError:
        return None
    return x


def merge_rows(normals, bounds, scale, opposite=True):
    """The same polyhedron without repeated rows (the tightest bound kept) and, with
    opposite, each pair of opposite rows that leaves a hyperplane as one equality:
    quadprog's active-set method fails on such degenerate sets. (rows, bounds, number of
    equalities, first), or None for an empty strip."""
    m = len(bounds)
    same = np.linalg.norm(normals[:, None, :] - normals[None, :, :], axis=2) <= 1e-14
    first = np.argmax(same, axis=1)  # each row's first copy
    keep = first == np.arange(m)
    tight = np.full(m, np.inf)
    np.minimum.at(tight, first, bounds)
    normals, bounds = normals[keep], tight[keep]
    if not opposite:
        return normals, bounds, 0
    facing = np.linalg.norm(normals[:, None, :] + normals[None, :, :], axis=2) <= 1e-14
    width = bounds[:, None] + bounds[None, :]
    if np.any(facing & (width < -1e-13 * scale)):
        return None
    flat = np.triu(facing & (width <= 1e-13 * scale), 1)
    i, j = np.nonzero(flat)
    paired = np.zeros(len(bounds), bool)
    equal_rows, equal_bounds = [], []
    for a, b in zip(i, j):
        if not paired[a] and not paired[b]:
            paired[a] = paired[b] = True
            equal_rows.append(normals[a])
            equal_bounds.append(0.5 * (bounds[a] - bounds[b]))
    rows = np.vstack([np.array(equal_rows).reshape(-1, normals.shape[1]), normals[~paired]])
    return rows, np.concatenate([equal_bounds, bounds[~paired]]), len(equal_rows)


def reference_qp(g, normals, bounds, limit):
    """The QP's optimum with the ball, or None if infeasible."""
    scale = max(np.linalg.norm(g), np.max(np.abs(bounds)) if len(bounds) else 0.0, 1e-300)
    merged = merge_rows(normals, bounds, scale) if len(bounds) else (normals, bounds, 0)
    if merged is None:
        return None
    normals, bounds, equalities = merged
    return reference_qp_merged(g, normals, bounds, limit, equalities)


def reference_qp_merged(g, normals, bounds, limit, equalities):
    a = project(g, normals, bounds, equalities)
    if a is None:
        return None
    if not math.isfinite(limit) or np.linalg.norm(a) <= limit:
        return a
    z = project(np.zeros_like(g), normals, bounds, equalities)
    if z is None or np.linalg.norm(z) > limit:
        return None
    lo, hi = 0.0, 1.0  # |proj(s g)| <= limit at lo, > limit at hi
    best = z
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            break
        a = project(mid * g, normals, bounds, equalities)
        if a is None:
            break
        if np.linalg.norm(a) <= limit:
            lo, best = mid, a
        else:
            hi = mid
    return best


def reference_violation(normals, bounds, limit, scale):
    """min over the ball of max_k (n_k . a - r_k), for an infeasible instance."""
    m, d = normals.shape
    if not math.isfinite(limit):
        c = np.zeros(d + 1)
        c[-1] = 1.0
        lp = linprog(c, A_ub=np.hstack([normals, -np.ones((m, 1))]), b_ub=bounds,
                     bounds=[(None, None)] * d + [(0.0, None)], method="highs",
                     options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10})
        return lp.fun if lp.status == 0 else None

    normals, bounds, _ = merge_rows(normals, bounds, scale, opposite=False)

    def feasible(t):
        z = project(np.zeros(d), normals, bounds + t)
        return z is not None and np.linalg.norm(z) <= limit

    lo, hi = 0.0, max(0.0, float(np.max(-bounds))) + 1e-300  # a = 0 is in the ball
    if not feasible(hi):
        hi = 2.0 * hi + scale
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if not lo < mid < hi:
            break
        if feasible(mid):
            hi = mid
        else:
            lo = mid
    return hi


def unit_rows(rng, m, d):
    n = rng.normal(size=(m, d))
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def make_instance(rng, kind, d):
    """(g, normals, bounds, limit) of the given kind, at a random scale."""
    scale = 10.0 ** rng.uniform(-3, 3)
    limit = scale * rng.uniform(0.3, 1.5) if rng.random() < 0.6 else math.inf
    radius = limit if math.isfinite(limit) else scale
    m = int(rng.integers(1, 31))
    g = rng.normal(size=d) * scale * rng.uniform(0.2, 3.0)
    point = rng.normal(size=d)
    point *= radius * rng.uniform(0.0, 0.9) / np.linalg.norm(point)
    if kind == "feasible":
        n = unit_rows(rng, m, d)
        r = n @ point + scale * rng.uniform(0.0, 1.0, size=m) * (rng.random(m) < 0.8)
    elif kind == "infeasible":
        n = unit_rows(rng, m, d)
        r = n @ point - scale * rng.uniform(0.05, 1.0, size=m)
    elif kind == "random":
        n = unit_rows(rng, m, d)
        r = scale * rng.uniform(-1.0, 1.0, size=m)
    elif kind == "parallel":
        # repeated rows (the same or another bound) and opposite ones (strips, empty or not)
        base = unit_rows(rng, max(1, m // 3), d)
        n = np.vstack([base, base, -base])[:m]
        r = n @ point + scale * rng.uniform(-0.5, 1.0, size=len(n)) * (rng.random(len(n)) < 0.7)
    elif kind == "vertex":
        # d rows through one point whose normals' cone holds g - point: the optimum is there
        direction = rng.normal(size=d)
        direction /= np.linalg.norm(direction)
        n = unit_rows(rng, d, d) * 0.4 + direction
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        r = n @ point
        g = point + direction * scale * rng.uniform(0.5, 3.0)
        extra = unit_rows(rng, int(rng.integers(0, 5)), d)
        n = np.vstack([n, extra])
        r = np.concatenate([r, extra @ point + scale * rng.uniform(0.1, 1.0, size=len(extra))])
    elif kind == "inside":
        n = unit_rows(rng, m, d)
        r = n @ point + scale * rng.uniform(0.01, 1.0, size=m)
        g = point.copy()
    else:
        raise ValueError(kind)
    return g, np.ascontiguousarray(n), np.asarray(r, float), limit


def run_program(program, mode, text):
    result = subprocess.run([program, mode], input=text, capture_output=True, text=True, timeout=300)
    if result.returncode != 0:
        sys.exit(f"check_safety: {program} {mode} exited {result.returncode}: {result.stderr.strip()}")
    return [line.split() for line in result.stdout.splitlines()]


def part_qp(program, count, seed):
    rng = np.random.default_rng(seed)
    kinds = ["feasible", "infeasible", "random", "parallel", "vertex", "inside"]
    instances = []
    for k in range(count):
        d = 2 if k % 2 == 0 else 3
        instances.append(make_instance(rng, kinds[(k // 2) % len(kinds)], d) + (kinds[(k // 2) % len(kinds)],))
    # each instance also with its rows in reverse order (the same optimum but for rounding)
    text = []
    for g, n, r, limit, _ in instances:
        for order in (slice(None), slice(None, None, -1)):
            text.append(f"{len(g)} {len(r)} {float(limit)!r} {fmt(g)}")
            text.extend(fmt(list(row) + [bound]) for row, bound in zip(n[order], r[order]))
    out = run_program(program, "qp", "\n".join(text) + "\n")
    check(len(out) == 2 * len(instances), f"qp: {len(out)} answers for {2 * len(instances)} instances")
    tally = {"feasible": 0, "infeasible": 0, "saturated": 0, "at g": 0, "degenerate": 0}
    worst = {"feasible": 0.0, "violation": 0.0, "fallback point": 0.0, "order": 0.0, "order, fallback": 0.0}
    for index, ((g, n, r, limit, kind), answer, reversed_answer) in enumerate(zip(instances, out[0::2], out[1::2])):
        d = len(g)
        infeasible, saturated, changed = (int(x) for x in answer[:3])
        violation = float(answer[3])
        a = np.array([float(x) for x in answer[4:4 + d]])
        a_reversed = np.array([float(x) for x in reversed_answer[4:4 + d]])
        where = f"qp instance {index} ({kind}, d = {d}, m = {len(r)}, limit {limit:.3g})"
        reference = reference_qp(g, n, r, limit)
        scale = max(np.linalg.norm(g), np.linalg.norm(a), limit if math.isfinite(limit) else 0.0, 1e-300)
        # the same optimum in another order; the fallback's point is as near as its stage two
        # allows (docs/model.md: within sqrt(tolerance) where the limit is tangent)
        moved = np.linalg.norm(a - a_reversed) / scale
        worst["order" if not infeasible else "order, fallback"] = max(
            worst["order" if not infeasible else "order, fallback"], moved)
        check(moved <= (1e-4 if infeasible else 1e-9), f"{where}: reversed rows move the answer by "
              f"{moved:.3g} (relative)")
        if math.isfinite(limit):
            check(np.linalg.norm(a) <= limit * (1 + 1e-12), f"{where}: |a| = {np.linalg.norm(a)!r} > limit")
        if reference is not None:
            tally["feasible"] += 1
            error = np.linalg.norm(a - reference) / scale
            worst["feasible"] = max(worst["feasible"], error)
            check(not infeasible, f"{where}: C says infeasible, quadprog solves it")
            check(error <= 1e-9, lambda: f"{where}: |a - a_quadprog| = {error:.3g} (relative), a = {a}, "
                  f"quadprog {reference}")
            check(violation <= 1e-9 * scale, f"{where}: violation {violation:.3g} of a feasible answer")
            if math.isfinite(limit):
                on_ball = np.linalg.norm(reference) >= limit * (1 - 1e-9)
                tally["saturated"] += on_ball
                if abs(np.linalg.norm(reference) - limit) > 1e-7 * limit:
                    check(bool(saturated) == on_ball, f"{where}: saturated {saturated}, reference on ball {on_ball}")
            if kind == "inside":
                tally["at g"] += 1
                check(not changed and np.array_equal(a, g), lambda: f"{where}: feasible g changed to {a}")
        else:
            tally["infeasible"] += 1
            t_star = reference_violation(n, r, limit, scale)
            check(t_star is not None, f"{where}: the reference LP failed")
            if t_star is None:
                continue
            if t_star <= 1e-9 * scale:
                # feasible to rounding (rows through one point): quadprog gave up, C need not
                tally["degenerate"] += 1
                check(violation <= 1e-9 * scale, f"{where}: violation {violation:.3g}, reference {t_star:.3g}")
                continue
            check(infeasible, f"{where}: C says feasible, the reference's least violation is {t_star:.3g}")
            error = abs(violation - t_star) / scale
            worst["violation"] = max(worst["violation"], error)
            check(error <= 1e-9, f"{where}: least violation {float(violation)!r}, reference {float(t_star)!r} "
                  f"(relative difference {error:.3g})")
            # the fallback's point: of least violation, nearest g (reference: the QP relaxed by t*)
            point = reference_qp(g, n, r + t_star + 1e-10 * scale, limit)
            if point is not None:
                error = np.linalg.norm(a - point) / scale
                worst["fallback point"] = max(worst["fallback point"], error)
                check(error <= 1e-4, lambda: f"{where}: fallback point {a}, reference {point} ({error:.3g})")
    print(f"qp: {len(instances)} instances x 2 orders: {tally['feasible']} feasible "
          f"({tally['saturated']} on the limit, {tally['at g']} with g feasible), {tally['infeasible']} infeasible "
          f"({tally['degenerate']} of them feasible to rounding)")
    print("qp: largest relative differences: " + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    check(tally["feasible"] > count // 3 and tally["infeasible"] > count // 10 and tally["saturated"] > count // 20,
          f"qp: the instances cover too little: {tally}")


def right_hand_turn(a_des, q, others, distance, rng, deflection):
    """docs/model.md's deadlock rule: a_des turned clockwise by deflection * max_j w_j, w_j =
    (how much j is ahead) * (how close: 1 from halfway between range and D_s in), with |.|
    in the vectors' dimension; in 3-D the turn is about the z axis (x, y turned, z kept)."""
    size = np.linalg.norm(a_des)
    if size == 0:
        return a_des
    weights = [0.0]
    for p in others:
        e = p - q
        d = np.linalg.norm(e)
        if 0 < d < rng:
            weights.append(max(0.0, e @ a_des / (d * size)) * min(1.0, 2 * (rng - d) / (rng - distance)))
    theta = deflection * max(weights)
    turned = np.array(a_des, dtype=float)
    turned[:2] = np.array([[math.cos(theta), math.sin(theta)], [-math.sin(theta), math.cos(theta)]]) @ a_des[:2]
    return turned


# ------------------------------------------------------------------------------------------
# Barriers: the formulas in numpy
# ------------------------------------------------------------------------------------------
def pair_h_b(dp, dv, alpha_sum, distance, gamma):
    """h_ij and b_ij as issue 23 writes them (the contact form: docs/model.md)."""
    norm = np.linalg.norm(dp)
    gap = norm - distance
    pv = dp @ dv
    if gap > 0:
        root = math.sqrt(2 * alpha_sum * gap)
        h = root + pv / norm
        b = gamma * h ** 3 * norm + alpha_sum * pv / root + dv @ dv - pv ** 2 / norm ** 2
    else:
        h = -math.sqrt(2 * alpha_sum * -gap) + pv / norm
        b = gamma * h ** 3 * norm + dv @ dv - pv ** 2 / norm ** 2
    return h, b


def workspace_h(q, v, center, reach, alpha):
    e = q - center
    rho = np.linalg.norm(e)
    gap = reach - rho
    return math.copysign(math.sqrt(2 * alpha * abs(gap)), gap) - e @ v / rho


def derivative(f, step):
    """df/dt at 0 by the 5-point stencil."""
    return (f(-2 * step) - 8 * f(-step) + 8 * f(step) - f(2 * step)) / (12 * step)


def motion(q, v, a_act):
    """The state at time t under a constant actual acceleration (enough for dh/dt at 0)."""
    return lambda t: (q + v * t + 0.5 * a_act * t * t, v + a_act * t)


def part_barrier(program, count, seed):
    rng = np.random.default_rng(seed)
    cases, text = [], []
    for k in range(count):
        d = 2 if k % 2 == 0 else 3
        kind = k % 3
        scale = 10.0 ** rng.uniform(-1, 1)
        q, v = rng.normal(size=d) * scale, rng.normal(size=d) * scale
        alpha, friction, gamma = rng.uniform(0.2, 3.0), rng.uniform(0.0, 2.0), rng.uniform(0.1, 3.0)
        contact = rng.random() < 0.15
        if kind == 0:
            direction = rng.normal(size=d)
            direction /= np.linalg.norm(direction)
            distance = scale * rng.uniform(0.1, 1.0)
            separation = distance * (rng.uniform(0.3, 1.0) if contact else rng.uniform(1.01, 4.0))
            q_j, v_j = q - direction * separation, rng.normal(size=d) * scale
            alpha_j = rng.uniform(0.2, 3.0)
            extra = f"{fmt(q_j)} {fmt(v_j)} {float(alpha_j)!r} {float(distance)!r}"
            case = (kind, q, v, alpha, friction, gamma, q_j, v_j, alpha_j, distance)
        elif kind == 1:
            direction = rng.normal(size=d)
            direction /= np.linalg.norm(direction)
            distance = scale * rng.uniform(0.1, 1.0)
            center = q - direction * distance * (rng.uniform(0.3, 1.0) if contact else rng.uniform(1.01, 4.0))
            extra = f"{fmt(center)} {float(distance)!r}"
            case = (kind, q, v, alpha, friction, gamma, center, distance)
        else:
            center = q + rng.normal(size=d) * scale
            rho = np.linalg.norm(q - center)
            reach = rho * (rng.uniform(0.5, 1.0) if contact else rng.uniform(1.01, 3.0))
            extra = f"{fmt(center)} {float(reach)!r}"
            case = (kind, q, v, alpha, friction, gamma, center, reach)
        cases.append(case)
        text.append(f"{kind} {d} {fmt(q)} {fmt(v)} {float(alpha)!r} {float(friction)!r} {float(gamma)!r} {extra}")
    # the pair's other robot, for its own row (the certificate splits the margin)
    for case in cases:
        if case[0] == 0:
            _, q, v, alpha, friction, gamma, q_j, v_j, alpha_j, distance = case
            text.append(f"0 {len(q)} {fmt(q_j)} {fmt(v_j)} {float(alpha_j)!r} {float(friction)!r} {float(gamma)!r} "
                        f"{fmt(q)} {fmt(v)} {float(alpha)!r} {float(distance)!r}")
    out = run_program(program, "barrier", "\n".join(text) + "\n")
    check(len(out) == len(text), f"barrier: {len(out)} answers for {len(text)} states")
    pair_cases = [index for index, case in enumerate(cases) if case[0] == 0]
    partner = dict(zip(pair_cases, out[len(cases):]))
    worst_formula = worst_meaning = 0.0
    contacts = 0
    for index, (case, answer) in enumerate(zip(cases, out)):
        kind, q, v, alpha, friction, gamma = case[:6]
        d = len(q)
        h_c, n_rows, n_contact = float(answer[0]), int(answer[1]), int(answer[2])
        normal = np.array([float(x) for x in answer[3:3 + d]])
        bound = float(answer[3 + d])
        where = f"barrier {index} ({['pair', 'obstacle', 'workspace'][kind]}, d = {d})"
        if kind == 0:
            q_j, v_j, alpha_j, distance = case[6:]
            dp, dv = q - q_j, v - v_j
            h, b = pair_h_b(dp, dv, alpha + alpha_j, distance, gamma)
            n_expected = -dp / np.linalg.norm(dp)
            r_expected = (alpha / (alpha + alpha_j) * b - friction * dp @ v) / np.linalg.norm(dp)
            is_contact = np.linalg.norm(dp) <= distance
            magnitude = (gamma * abs(h) ** 3 * np.linalg.norm(dp) + (alpha + alpha_j) * abs(dp @ dv)
                         / math.sqrt(2 * (alpha + alpha_j) * abs(np.linalg.norm(dp) - distance)) + dv @ dv
                         + friction * abs(dp @ v)) / np.linalg.norm(dp)
        elif kind == 1:
            center, distance = case[6:]
            dp = q - center
            h, b = pair_h_b(dp, v, alpha, distance, gamma)  # alpha_j = 0: the whole margin
            n_expected = -dp / np.linalg.norm(dp)
            r_expected = (b - friction * dp @ v) / np.linalg.norm(dp)
            is_contact = np.linalg.norm(dp) <= distance
            magnitude = (gamma * abs(h) ** 3 * np.linalg.norm(dp) + alpha * abs(dp @ v)
                         / math.sqrt(2 * alpha * abs(np.linalg.norm(dp) - distance)) + v @ v
                         + friction * abs(dp @ v)) / np.linalg.norm(dp)
        else:
            center, reach = case[6:]
            e = q - center
            h = workspace_h(q, v, center, reach, alpha)
            n_expected = e / np.linalg.norm(e)
            r_expected = None  # its derivation is checked by its meaning below
            is_contact = np.linalg.norm(e) >= reach
            magnitude = (gamma * abs(h) ** 3 + alpha * abs(e @ v) / np.linalg.norm(e)
                         / math.sqrt(2 * alpha * abs(reach - np.linalg.norm(e))) + v @ v / np.linalg.norm(e)
                         + friction * np.linalg.norm(v))
        contacts += is_contact
        h_scale = abs(h) + math.sqrt(np.linalg.norm(v) ** 2 + 1e-300) + (np.linalg.norm(case[7]) if kind == 0 else 0)
        check(abs(h_c - h) <= 1e-12 * h_scale + 1e-13 * math.sqrt(abs(h)), f"{where}: h {float(h_c)!r}, numpy {float(h)!r}")
        check(n_rows == 1 and n_contact == int(is_contact), f"{where}: {n_rows} rows, contact {n_contact} "
              f"(expected {int(is_contact)})")
        check(np.linalg.norm(normal - n_expected) <= 1e-14, lambda: f"{where}: normal {normal}, numpy {n_expected}")
        if r_expected is not None:
            error = abs(bound - r_expected) / magnitude
            worst_formula = max(worst_formula, error)
            check(error <= 1e-11, f"{where}: bound {float(bound)!r}, numpy {float(r_expected)!r} ({error:.3g})")
        if is_contact:
            continue  # the contact form is not h_dot + gamma h^3 (docs/model.md)
        # the meaning: slack r - n . a = dh/dt + gamma h^3 for any commanded a
        a = rng.normal(size=d) * (1 + np.linalg.norm(v))
        a_act = a - friction * v
        slack = bound - normal @ a
        step = 1e-4 * min(1.0, abs(np.linalg.norm(q - (case[6]))) / (1 + np.linalg.norm(v) + np.linalg.norm(a)))
        if kind == 0:
            other = [float(x) for x in partner[index]]
            n_j, bound_j = np.array(other[3:3 + d]), other[3 + d]
            a_j = rng.normal(size=d) * (1 + np.linalg.norm(v_j))
            slack += bound_j - n_j @ a_j
            mine, theirs = motion(q, v, a_act), motion(q_j, v_j, a_j - friction * v_j)

            def h_of(t):
                (qi, vi), (qj, vj) = mine(t), theirs(t)
                return pair_h_b(qi - qj, vi - vj, alpha + alpha_j, distance, gamma)[0]
        elif kind == 1:
            mine = motion(q, v, a_act)

            def h_of(t):
                qi, vi = mine(t)
                return pair_h_b(qi - center, vi, alpha, distance, gamma)[0]
        else:
            mine = motion(q, v, a_act)

            def h_of(t):
                qi, vi = mine(t)
                return workspace_h(qi, vi, center, reach, alpha)
        h_dot = derivative(h_of, step)
        expected = h_dot + gamma * h ** 3
        error = abs(slack - expected) / (magnitude + np.linalg.norm(a) + (np.linalg.norm(a_j) if kind == 0 else 0))
        worst_meaning = max(worst_meaning, error)
        check(error <= 1e-6, f"{where}: slack {float(slack)!r}, dh/dt + gamma h^3 = {float(expected)!r} ({error:.3g})")
    print(f"barrier: {len(cases)} states ({contacts} in contact); largest relative differences: formulas "
          f"{worst_formula:.2e}, slack against dh/dt + gamma h^3 {worst_meaning:.2e}")
    check(contacts > 0 and contacts < len(cases) // 2, f"barrier: {contacts} contact states")


# ------------------------------------------------------------------------------------------
# Closed loops
# ------------------------------------------------------------------------------------------
def loop_scene(dim):
    """Robots sent to antipodal goals on a circle (they meet in the middle), an obstacle and
    the workspace ball around them: (q, v, goals, radius, obstacles, workspace)."""
    n = 4 if dim == 2 else 3
    q, goals = [], []
    for i in range(n):
        angle = 2 * math.pi * i / n + 0.05 * i
        p = np.zeros(dim)
        p[0], p[1] = 3 * math.cos(angle), 3 * math.sin(angle)
        if dim == 3:
            p[2] = 0.3 * (i - 1)
        q.append(p)
        goals.append(-p)
    obstacles = [(np.array([0.0, 2.0] + [0.0] * (dim - 2)), 0.4)]
    return np.array(q), np.zeros((n, dim)), np.array(goals), 0.25, obstacles, (np.zeros(dim), 4.0)


def barriers(q, v, alpha, radius, gamma, obstacles, workspace):
    """Every barrier's h (numpy): pairs, obstacles per robot, the workspace per robot."""
    n = len(q)
    out = []
    for i in range(n):
        for j in range(i + 1, n):
            out.append(pair_h_b(q[i] - q[j], v[i] - v[j], 2 * alpha, 2 * radius, gamma)[0])
        for center, rho in obstacles:
            out.append(pair_h_b(q[i] - center, v[i], alpha, rho + radius, gamma)[0])
        out.append(workspace_h(q[i], v[i], workspace[0], workspace[1] - radius, alpha))
    return np.array(out)


def smallest_h_per_robot(q, v, alpha, radius, gamma, obstacles, workspace):
    """Each robot's smallest h over its own barriers (its pairs, the obstacles, the workspace)."""
    n = len(q)
    out = []
    for i in range(n):
        hs = [pair_h_b(q[i] - q[j], v[i] - v[j], 2 * alpha, 2 * radius, gamma)[0] for j in range(n) if j != i]
        hs += [pair_h_b(q[i] - c, v[i], alpha, rho + radius, gamma)[0] for c, rho in obstacles]
        hs.append(workspace_h(q[i], v[i], workspace[0], workspace[1] - radius, alpha))
        out.append(min(hs))
    return np.array(out)


def gaps(q, radius, obstacles, workspace):
    n = len(q)
    out = [np.linalg.norm(q[i] - q[j]) - 2 * radius for i in range(n) for j in range(i + 1, n)]
    out += [np.linalg.norm(q[i] - c) - rho - radius for i in range(n) for c, rho in obstacles]
    out += [workspace[1] - radius - np.linalg.norm(q[i] - workspace[0]) for i in range(n)]
    return min(out)


def closed_loop(program, dim, filtered):
    """Returns (worst (dh/dt + gamma h^3) / scale over feasible stages, smallest gap,
    infeasible stages, stages, the largest distance to a goal at the end). Unfiltered, the
    loop stops where the certificate first fails by 1e-3 (all the check needs)."""
    q, v, goals, radius, obstacles, workspace = loop_scene(dim)
    n = len(q)
    alpha, gamma, friction, gain, damping = 2.0, 1.0, 0.3, 1.5, 1.2
    dt, steps = 0.01, 700
    process = subprocess.Popen([program, "filter"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    worst, smallest_gap, infeasible, ledger_error = math.inf, math.inf, 0, 0.0
    try:
        for _ in range(steps):
            a_des = gain * (goals - q) - damping * v
            norms = np.linalg.norm(a_des, axis=1, keepdims=True)
            a_des = np.where(norms > alpha, a_des * alpha / norms, a_des)  # the limit alone
            if filtered:
                lines = [f"{dim} {float(gamma)!r} {float(friction)!r} {n} {len(obstacles)} 1"]
                lines += [f"{fmt(q[i])} {fmt(v[i])} {float(alpha)!r} {float(radius)!r} {fmt(a_des[i])}" for i in range(n)]
                lines += [f"{fmt(c)} {float(rho)!r}" for c, rho in obstacles]
                lines.append(f"{fmt(workspace[0])} {float(workspace[1])!r}")
                process.stdin.write("\n".join(lines) + "\n")
                process.stdin.flush()
                answers = [process.stdout.readline().split() for _ in range(n)]
                a = np.array([[float(x) for x in row[:dim]] for row in answers])
                stage_infeasible = any(int(row[dim]) for row in answers)
                h_min = np.array([float(row[dim + 3]) for row in answers])
                expected = smallest_h_per_robot(q, v, alpha, radius, gamma, obstacles, workspace)
                ledger_error = max(ledger_error, float(np.max(np.abs(h_min - expected) / (1 + np.abs(expected)))))
            else:
                a, stage_infeasible = a_des, False
            infeasible += stage_infeasible
            a_act = a - friction * v

            def h_at(t):
                return barriers(q + v * t + 0.5 * a_act * t * t, v + a_act * t, alpha, radius, gamma,
                                obstacles, workspace)

            h = h_at(0.0)
            h_dot = derivative(h_at, 1e-5)
            if not stage_infeasible and np.min(gaps(q, radius, obstacles, workspace)) > 0:
                scale = 1 + np.abs(gamma * h ** 3) + np.linalg.norm(v) ** 2
                worst = min(worst, float(np.min((h_dot + gamma * h ** 3) / scale)))
                if not filtered and worst < -1e-3:
                    break
            # exact motion under the held actual acceleration's command (friction: linear ODE)
            decay = math.exp(-friction * dt)
            v_next = v * decay + a / friction * (1 - decay)
            q = q + a / friction * dt + (v - a / friction) * (1 - decay) / friction
            v = v_next
            smallest_gap = min(smallest_gap, gaps(q, radius, obstacles, workspace))
    finally:
        process.stdin.close()
        process.wait(timeout=60)
    reached = float(np.max(np.linalg.norm(q - goals, axis=1)))
    if filtered:
        check(ledger_error <= 1e-12, f"loop {dim}-D: each robot's smallest h differs from numpy's by "
              f"{ledger_error:.3g} (relative)")
    return worst, smallest_gap, infeasible, steps, reached


def part_loop(program):
    for dim in (2, 3):
        worst, gap, infeasible, steps, reached = closed_loop(program, dim, True)
        print(f"loop {dim}-D filtered: min (dh/dt + gamma h^3)/scale {worst:.3g}, smallest gap {gap:.4g}, "
              f"infeasible stages {infeasible} of {steps}, farthest from its goal {reached:.3g}")
        check(worst >= -1e-7, f"loop {dim}-D: dh/dt + gamma h^3 = {worst:.3g} (relative) < 0 at a feasible stage")
        check(gap >= 0.0, f"loop {dim}-D: a gap closed to {gap:.4g}")
        check(infeasible < steps // 2, f"loop {dim}-D: {infeasible} infeasible stages of {steps}")
        worst, _, _, _, _ = closed_loop(program, dim, False)
        print(f"loop {dim}-D unfiltered: (dh/dt + gamma h^3)/scale reaches {worst:.3g}")
        check(worst < -1e-3, f"loop {dim}-D unfiltered: the certificate never fails ({worst:.3g}): a check "
              "without teeth")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("program")
    parser.add_argument("part", choices=["qp", "barrier", "loop"])
    parser.add_argument("--instances", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=23)
    args = parser.parse_args()
    if args.part == "qp":
        part_qp(args.program, args.instances, args.seed)
    elif args.part == "barrier":
        part_barrier(args.program, args.instances, args.seed)
    else:
        part_loop(args.program)
    print(f"check_safety {args.part}: {passed} passed, {len(failures)} failed")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
