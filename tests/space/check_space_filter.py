#!/usr/bin/env python3
"""The safety filter in 3-D (control.safety with simulation.dimension = 3; issue 24 with
issue 23's filter; docs/model.md, "Safety filter" and "3-D"), checked against references
written here from docs/model.md's equations, never against apfsim's output alone.

    check_space_filter.py qp --test-safety EXE [--instances N] ...
        random 3-D QPs  min |a - g|^2  s.t.  n_k . a <= r_k,  |a| <= limit  (the ball;
        some without it) solved by test_safety's `qp` mode (model/safety.c) and by scipy's
        SLSQP, which takes the ball as the nonlinear constraint it is (not quadprog's
        bisection of tests/safety/check_safety.py): feasible ones (the ball binding alone,
        the ball and rows binding together, a vertex of three rows, g inside) within 1e-6
        of SLSQP's optimum, no worse in the objective (to 1e-7: SLSQP meets its constraints to
        1e-8), and certified by the KKT conditions
        (g - a a non-negative combination of the active rows' normals and a / |a| when the
        ball is active, scipy's NNLS, residual <= 1e-7); infeasible ones flagged, their
        largest violation max_k (n_k . a - r_k) the smallest SLSQP finds over the ball
        (within 1e-6, never above it by more than 1e-7), the point in the ball and within
        1e-3 of SLSQP's nearest point to g among those of that violation.
    check_space_filter.py loop [--obstacle] --apfsim EXE --mpiexec MPIEXEC --np-flag FLAG --out DIR
        six robots on the axes of R^3 swapping to their antipodes (3 s, 600 RK4 steps,
        every step written) against this file's closed loop: numpy's RK4 with each robot's
        QP solved by quadprog (tests/safety/check_safety.py's reference) at every stage,
        its rows from issue 23's formulas with |.| in R^3 (pairs within range by index, the
        obstacle sphere and the workspace ball with --obstacle): every row of every
        Robot*.dat within 1e-7.
    check_space_filter.py headon ...
        the same six robots over 10 s: without the filter (its limit kept) two robots
        come closer than D_s (the swap meets at the centre); with it every pair's
        separation |q_i - q_j| - D_s >= -1e-9 at every row (scipy cKDTree's pairs), no
        infeasible stage, summary.json's ledger (filtered > 0, min_h >= 0) the last row of
        safety.dat; and four robots head-on in pairs on skew lines, the same.
    check_space_filter.py obstacle ...
        three robots driven by the quadratic well straight through an obstacle sphere and
        one fast towards the workspace ball's surface: without the filter the run stops
        with collision (the three) and left_workspace (the fourth); with it no
        robot's centre is ever within rho of the sphere's centre or beyond the ball (every
        row, 1e-9; body radius 0).
    check_space_filter.py ranks ...
        the filtered swap (whole: neighbor and allgather exchange) and a contracting
        5 x 4 x 4 grid with radius-1.5 edges (80 robots: spread from 65, with the neighbor
        exchange; whole with allgather) on 1, 2, 3 and 4 ranks: Robot*.dat and safety.dat
        byte-identical, summary.json's ledger the same; the grid's pairs all >= D_s - 1e-9
        (cKDTree), where without the filter (its limit kept) the springs (rest 0.4) pull
        them closer than D_s = 0.6.
    check_space_filter.py bodies ...
        the swap with bodies of radius 0.3 (D_s = "bodies": r_i + r_j) and the 3-D contact
        search counting: without the filter it counts contacts; with it (3 ranks) none, every
        pair's |q_i - q_j| - r_i - r_j >= -1e-9 (cKDTree), and with an obstacle sphere and
        the workspace ball each body kept off the sphere by rho + r and within R - r.
    check_space_filter.py tetrahedra ...
        configs/3d/two_tetrahedra.cfg: without the filter and its limit robot_collision; as
        shipped no contact, the bodies apart at every row (cKDTree), at rest apart at t = 6.
    check_space_filter.py restart ...
        the filtered swap on 2 ranks, uninterrupted and with a checkpoint every 280 steps
        restarted from the last (step 560) on 3 ranks: Robot*.dat, safety.dat and
        summary.json's ledger byte-identical (the ledger is a checkpoint section).
    check_space_filter.py arkode ...
        the filtered swap under ARKode's explicit table on 1 and 3 ranks: the same files, every
        pair >= D_s; with the energy budget on (simulation.diagnostics), its balance closes
        (largest relative residual <= 1e-7: the filter's force counted in the input power).
Prints one line per check and "check_space_filter MODE: P passed, F failed"; exit 1 on a
failure.
"""
import argparse
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import minimize, nnls
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "safety"))
from check_harness import ROOT, check, rows, run, same_files, summary_line  # noqa: E402
from check_safety import pair_h_b, reference_qp, right_hand_turn  # noqa: E402  issue 23's h_ij, b_ij; quadprog's QP; the turn

ALPHA, GAMMA, RANGE, DISTANCE, GAIN, DAMPING = 4.0, 1.0, 2.0, 0.6, 2.0, 2.0
# six robots on the axes, each to its antipode (small offsets: no exactly symmetric meeting)
SWAP_Q = np.array([[3.0, 0.0, 0.01], [-3.0, 0.02, 0.0], [0.0, 3.0, -0.01], [0.03, -3.0, 0.0],
                   [0.0, -0.02, 3.0], [0.01, 0.0, -3.0]])
SWAP_GOALS = -SWAP_Q
OBSTACLE = (np.zeros(3), 0.4)
WORKSPACE = (np.zeros(3), 6.0)


def vec(x):
    return "[" + ", ".join(repr(float(c)) for c in x) + "]"


def robots_block(q, goals, velocities=None, body=0.0):
    velocities = np.zeros_like(q) if velocities is None else velocities
    radius = f" body_radius = {body!r};" if body > 0 else ""
    return "robots = ( " + ",\n           ".join(
        f'{{ name = "R{k}"; position = {vec(p)}; velocity = {vec(v)}; target = {vec(t)};{radius} }}'
        for k, (p, v, t) in enumerate(zip(q, velocities, goals))) + " );\n"


def scene_cfg(path, q, goals, t_end, steps, filtered=True, obstacle=False, workspace=False, extra_potential="",
              velocities=None, body=0.0):
    """the scene's file: with body > 0 bodies of that radius, D_s = "bodies" (r_i + r_j)
    and the contact search counting; else points, D_s = DISTANCE, no contact search."""
    potential = 'type = "quadratic"; target = [0.0, 0.0, 0.0];'
    if obstacle:
        potential += f" obstacles = ( {{ center = {vec(OBSTACLE[0])}; radius = {OBSTACLE[1]!r}; }} );"
    if workspace:
        potential += f" workspace = {{ center = {vec(WORKSPACE[0])}; radius = {WORKSPACE[1]!r}; }};"
    potential += extra_potential
    distance = '"bodies"' if body > 0 else repr(DISTANCE)
    safety = (f'safety = {{ type = "barrier"; gamma = {GAMMA!r}; range = {RANGE!r}; distance = {distance}; }};'
              if filtered else "")
    contact = "count" if body > 0 else "ignore"
    text = (f"simulation: {{ dimension = 3; t_end = {t_end!r}; steps = {steps}; output_every = 1; "
            f'contact = "{contact}"; stability = "ignore"; }};\n'
            f"potential:  {{ {potential} }};\n"
            f"control:    {{ law = \"gradient\"; gain = {GAIN!r}; damping = {DAMPING!r}; "
            f"max_acceleration = {ALPHA!r}; {safety} }};\n"
            "formation:  { edges = (); };\n" + robots_block(q, goals, velocities, body))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def trajectories(out):
    """states [rows, robots, 6] (x, y, z, vx, vy, vz) of Robot*.dat, robots by index."""
    def index(path):  # "# robot: NAME (index K of N)", the third line
        with open(path) as f:
            head = [next(f) for _ in range(3)]
        return int(re.search(r"\(index (\d+) of", head[2]).group(1))

    states = []
    for path in sorted(Path(out).glob("Robot*.dat"), key=index):
        data = rows(path)  # t x vx y vy z vz
        states.append(data[:, [1, 3, 5, 2, 4, 6]])
    return np.stack(states, axis=1)


def smallest_pair_gap(states, distance):
    """min over rows and pairs within RANGE of |q_i - q_j| - distance (cKDTree's pairs)."""
    best = math.inf
    for row in states[..., :3]:
        pairs = cKDTree(row).query_pairs(RANGE, output_type="ndarray")
        if len(pairs):
            best = min(best, float(np.min(np.linalg.norm(row[pairs[:, 0]] - row[pairs[:, 1]], axis=1))) - distance)
    return best


def summary(out):
    return json.loads((Path(out) / "summary.json").read_text())


# ---- qp --------------------------------------------------------------------------------

def unit(rng, m):
    n = rng.normal(size=(m, 3))
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def make_qp(rng, kind):
    """(g, normals, bounds, limit) at scale 1 (the caller scales)."""
    limit = rng.uniform(0.5, 1.5)
    m = int(rng.integers(1, 12))
    point = rng.normal(size=3)
    point *= limit * rng.uniform(0.0, 0.8) / np.linalg.norm(point)
    if kind == "ball":  # g beyond the ball, the rows loose: the ball binds alone
        g = rng.normal(size=3)
        g *= limit * rng.uniform(1.2, 4.0) / np.linalg.norm(g)
        n = unit(rng, m)
        r = np.abs(n @ g) + limit * rng.uniform(0.1, 1.0, size=m)
        r = np.maximum(r, limit * 1.05)
    elif kind == "ball_rows":  # g beyond the ball, rows cutting its surface near g's direction
        g = rng.normal(size=3)
        g *= limit * rng.uniform(1.2, 4.0) / np.linalg.norm(g)
        n = unit(rng, m) * 0.5 + g / np.linalg.norm(g)
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        r = n @ point + limit * rng.uniform(0.0, 0.6, size=m)
    elif kind == "feasible":
        g = rng.normal(size=3) * rng.uniform(0.2, 3.0)
        n = unit(rng, m)
        r = n @ point + rng.uniform(0.0, 1.0, size=m) * (rng.random(m) < 0.7)
    elif kind == "vertex":  # three rows through a point, g in their normals' cone from it
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        n = unit(rng, 3) * 0.4 + direction
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        r = n @ point
        g = point + direction * rng.uniform(0.3, 2.0)
        extra = unit(rng, int(rng.integers(0, 5)))
        n = np.vstack([n, extra])
        r = np.concatenate([r, extra @ point + rng.uniform(0.1, 1.0, size=len(extra))])
    elif kind == "inside":
        n = unit(rng, m)
        r = n @ point + rng.uniform(0.01, 1.0, size=m)
        g = point.copy()
    elif kind == "infeasible":  # rows that leave nothing of the ball (or nothing at all)
        n = unit(rng, m + 2)
        r = n @ point - rng.uniform(0.05, 1.0, size=m + 2)
        g = rng.normal(size=3) * rng.uniform(0.2, 3.0)
    elif kind == "outside":  # a half-space beyond the ball's reach, with others
        n = unit(rng, m)
        r = n @ point + rng.uniform(0.0, 1.0, size=m)
        far = unit(rng, 1)[0]
        n = np.vstack([n, -far])
        r = np.concatenate([r, [-limit * rng.uniform(1.05, 2.0)]])
        g = rng.normal(size=3)
    else:
        raise ValueError(kind)
    if kind in ("feasible", "infeasible") and rng.random() < 0.3:
        limit = math.inf
    return g, np.ascontiguousarray(n), np.asarray(r, float), limit


def slsqp(objective, gradient, x0, constraints):
    """SLSQP from each start; the best answer that meets the constraints to 1e-8 (SLSQP's
    own status at an optimum is often "positive directional derivative")."""
    best = None
    for start in x0:
        res = minimize(objective, start, jac=gradient, method="SLSQP", constraints=constraints,
                       options={"ftol": 1e-15, "maxiter": 1000})
        met = all(np.min(c["fun"](res.x)) >= -1e-8 for c in constraints)
        if met and np.all(np.isfinite(res.x)) and (best is None or res.fun < best.fun):
            best = res
    return best


def ball_constraint(limit, lifted=False):
    if not math.isfinite(limit):
        return []
    k = 3
    return [{"type": "ineq", "fun": lambda x: limit * limit - x[:k] @ x[:k],
             "jac": lambda x: np.concatenate([-2 * x[:k], np.zeros(len(x) - k)])}]


def reference_point(g, n, r, limit, rng):
    """SLSQP's point of {n a <= r, |a| <= limit} nearest g (None: it found none)."""
    constraints = [{"type": "ineq", "fun": lambda a: r - n @ a, "jac": lambda a: -n}] + ball_constraint(limit)
    starts = [np.zeros(3), g.copy()] + [rng.normal(size=3) * 0.5 for _ in range(2)]
    res = slsqp(lambda a: (a - g) @ (a - g), lambda a: 2 * (a - g), starts, constraints)
    if res is None:
        return None
    return res.x


def reference_violation(n, r, limit, rng):
    """SLSQP's smallest max_k (n_k . a - r_k) over the ball: (t, a)."""
    cap = limit if math.isfinite(limit) else 1e3
    constraints = [{"type": "ineq", "fun": lambda x: r + x[3] - n @ x[:3],
                    "jac": lambda x: np.hstack([-n, np.ones((len(r), 1))])}] + ball_constraint(cap)
    starts = []
    for a in [np.zeros(3)] + [rng.normal(size=3) * 0.3 * min(cap, 1.0) for _ in range(3)]:
        starts.append(np.concatenate([a, [float(np.max(n @ a - r)) + 0.1]]))
    res = slsqp(lambda x: x[3], lambda x: np.array([0.0, 0.0, 0.0, 1.0]), starts, constraints)
    if res is None:
        return None
    return float(np.max(n @ res.x[:3] - r)), res.x[:3]


def kkt_residual(g, n, r, limit, a, scale):
    """the smallest |g - a - sum lambda_k n_k - mu a / |a|| over lambda, mu >= 0 of the rows
    (and the ball) active at a (NNLS), relative to scale."""
    active = [n[k] for k in range(len(r)) if n[k] @ a - r[k] >= -1e-7 * scale]
    if math.isfinite(limit) and np.linalg.norm(a) >= limit * (1 - 1e-7):
        active.append(a / np.linalg.norm(a))
    if not active:
        return float(np.linalg.norm(g - a)) / scale
    _, residual = nnls(np.array(active).T, g - a)
    return residual / scale


def mode_qp(args):
    rng = np.random.default_rng(args.seed)
    kinds = ["ball", "ball_rows", "feasible", "vertex", "inside", "infeasible", "outside"]
    instances = []
    for k in range(args.instances):
        kind = kinds[k % len(kinds)]
        g, n, r, limit = make_qp(rng, kind)
        scale = 10.0 ** rng.uniform(-2, 2)
        instances.append((kind, g * scale, n, r * scale, limit * scale, scale))
    text = []
    for _, g, n, r, limit, _ in instances:
        text.append(f"3 {len(r)} {float(limit)!r} " + " ".join(repr(float(x)) for x in g))
        text.extend(" ".join(repr(float(x)) for x in list(row) + [b]) for row, b in zip(n, r))
    done = subprocess.run([args.test_safety, "qp"], input="\n".join(text) + "\n", capture_output=True, text=True,
                          timeout=300)
    check("test_safety qp exits 0", done.returncode == 0, done.stderr[-500:])
    answers = [line.split() for line in done.stdout.splitlines()]
    check(f"{len(answers)} answers for {len(instances)} instances", len(answers) == len(instances))
    worst = {"point": 0.0, "kkt": 0.0, "violation": 0.0, "fallback": 0.0}
    counts = {"feasible": 0, "saturated": 0, "infeasible": 0, "no reference": 0}
    failed = 0
    for index, ((kind, g, n, r, limit, s), answer) in enumerate(zip(instances, answers)):
        infeasible, saturated = int(answer[0]), int(answer[1])
        violation = float(answer[3])
        a = np.array([float(x) for x in answer[4:7]])
        # solve at scale 1 (SLSQP's tolerances are absolute), compare relative to the scale
        g1, r1, limit1, a1 = g / s, r / s, limit / s, a / s
        scale = max(np.linalg.norm(g1), np.linalg.norm(a1), limit1 if math.isfinite(limit1) else 0.0, 1.0)
        where = f"qp {index} ({kind}, m = {len(r)}, limit {limit:.3g})"
        ok = True
        if math.isfinite(limit) and np.linalg.norm(a) > limit * (1 + 1e-12):
            ok = False
            print(f"FAIL  {where}: |a| = {np.linalg.norm(a)!r} > limit")
        ref = reference_point(g1, n, r1, limit1, rng)
        if ref is not None and not infeasible:
            counts["feasible"] += 1
            counts["saturated"] += bool(saturated)
            error = float(np.linalg.norm(a1 - ref)) / scale
            kkt = kkt_residual(g1, n, r1, limit1, a1, scale)
            worst["point"], worst["kkt"] = max(worst["point"], error), max(worst["kkt"], kkt)
            objective_c, objective_ref = (a1 - g1) @ (a1 - g1), (ref - g1) @ (ref - g1)
            bad = [f"|a - a_slsqp| = {error:.3g}"] if error > 1e-6 else []
            if objective_c > objective_ref + 1e-7 * scale * scale:  # SLSQP meets its rows to 1e-8
                bad.append(f"objective {objective_c!r} > SLSQP's {objective_ref!r}")
            if kkt > 1e-7:
                bad.append(f"KKT residual {kkt:.3g}")
            if violation > 1e-9 * scale * s:
                bad.append(f"violation {violation:.3g}")
            if kind == "inside" and not np.array_equal(a, g):
                bad.append("a feasible g changed")
            if kind == "ball" and not saturated:
                bad.append("the ball binds alone but saturated = 0")
            ok &= not bad
            if bad:
                print(f"FAIL  {where}: " + "; ".join(bad) + f"; a = {a1}, SLSQP {ref}")
        elif infeasible:
            counts["infeasible"] += 1
            reference = reference_violation(n, r1, limit1, rng)
            if reference is None:
                counts["no reference"] += 1
                print(f"note  {where}: SLSQP found no least violation")
                continue
            t_star, _ = reference
            t_c = violation / s
            if t_star <= 1e-9 * scale:
                counts["no reference"] += 1  # feasible to rounding: SLSQP's set is a point
                print(f"note  {where}: feasible to rounding (SLSQP's violation {t_star:.3g})")
                continue
            diff = abs(t_c - t_star) / scale
            worst["violation"] = max(worst["violation"], diff)
            bad = [f"largest violation {t_c!r}, SLSQP's {t_star!r}"] if diff > 1e-6 or t_c > t_star + 1e-7 * scale else []
            point = reference_point(g1, n, r1 + t_c + 1e-9 * scale, limit1, rng)
            if point is not None:
                far = float(np.linalg.norm(point - a1)) / scale
                worst["fallback"] = max(worst["fallback"], far)
                if far > 1e-3:
                    bad.append(f"the fallback point {a1} is {far:.3g} from SLSQP's nearest {point}")
            ok &= not bad
            if bad:
                print(f"FAIL  {where}: " + "; ".join(bad))
        else:
            # C solved it, SLSQP found no feasible point: C's answer must be feasible then
            counts["no reference"] += 1
            print(f"note  {where}: SLSQP found no feasible point, C's violation {violation:.3g}")
            if not (violation <= 1e-9 * scale * s):
                ok = False
                print(f"FAIL  {where}: C says feasible with violation {violation:.3g}, SLSQP found no point")
        failed += not ok
    check(f"{len(instances)} 3-D QPs against SLSQP (feasible {counts['feasible']}, the ball active in "
          f"{counts['saturated']}, infeasible {counts['infeasible']}, no reference {counts['no reference']}; "
          f"largest |a - a_ref| {worst['point']:.2g}, KKT residual {worst['kkt']:.2g}, violation difference "
          f"{worst['violation']:.2g}, fallback point {worst['fallback']:.2g})", failed == 0, f"{failed} failed")
    enough = counts["no reference"] <= 0.02 * len(instances) and counts["saturated"] >= len(instances) // 10 \
        and counts["infeasible"] >= len(instances) // 10
    check("the instances cover the ball binding and infeasible QPs, SLSQP answered nearly all", enough, str(counts))


# ---- the closed loop -------------------------------------------------------------------

BINDING = {"stages": 0}  # the reference loop's robot-stages where some row moved the answer


def filtered_derivative(y, goals, obstacle, workspace, deflection=None):
    """dy/dt of every robot (state q, v in R^3), each commanded acceleration through its QP;
    with a deflection, the QP's target turned by the deadlock rule first."""
    n = len(y)
    d = np.zeros_like(y)
    friction = DAMPING / 1.0
    for i in range(n):
        q, v = y[i, :3], y[i, 3:]
        a_des = -GAIN * (q - goals[i])
        if deflection is not None:
            a_des = right_hand_turn(a_des, q, [y[j, :3] for j in range(n) if j != i], DISTANCE, RANGE, deflection)
        normals, bounds = [], []
        for j in range(n):  # by increasing index, as the filter appends them
            dp, dv = q - y[j, :3], v - y[j, 3:]
            norm = np.linalg.norm(dp)
            if j == i or not norm < RANGE:
                continue
            _, b = pair_h_b(dp, dv, 2 * ALPHA, DISTANCE, GAMMA)
            row = -dp / norm
            normals.append(row)
            bounds.append(0.5 * b / norm + friction * row @ v)  # the share alpha_i / (alpha_i + alpha_j)
        if obstacle is not None:
            center, rho = obstacle
            dp = q - center
            norm = np.linalg.norm(dp)
            if norm - rho < RANGE:
                _, b = pair_h_b(dp, v, ALPHA, rho, GAMMA)  # alpha_j = 0: the whole margin; body 0
                row = -dp / norm
                normals.append(row)
                bounds.append(b / norm + friction * row @ v)
        if workspace is not None:
            center, reach = workspace
            e = q - center
            rho = np.linalg.norm(e)
            u = e / rho
            gap = reach - rho
            h = math.sqrt(2 * ALPHA * gap) - e @ v / rho
            vt2 = v @ v - (u @ v) ** 2
            b = GAMMA * h ** 3 * rho - ALPHA * (e @ v) / math.sqrt(2 * ALPHA * gap) - vt2
            normals.append(u)
            bounds.append(b / rho + friction * u @ v)
        a = reference_qp(a_des, np.array(normals).reshape(-1, 3), np.array(bounds), ALPHA)
        if a is None:
            raise RuntimeError("infeasible QP in the reference loop")
        limited = a_des * min(1.0, ALPHA / np.linalg.norm(a_des))
        BINDING["stages"] += float(np.linalg.norm(a - limited)) > 1e-9 * ALPHA  # a row moved it
        d[i, :3] = v
        d[i, 3:] = a - friction * v
    return d


def mode_loop(args):
    out = Path(args.out)
    with_obstacle = args.obstacle
    steps, t_end = 600, 3.0
    deflection = 1.0 if args.deadlock else None
    cfg = scene_cfg(out / "loop.cfg", SWAP_Q, SWAP_GOALS, t_end, steps, obstacle=with_obstacle,
                    workspace=with_obstacle)
    extra = ['control.safety.deadlock="right_hand"', "control.safety.deflection=1.0"] if args.deadlock else []
    if run(args, 1, cfg, out / "run", *extra).returncode != 0:
        return
    states = trajectories(out / "run")
    obstacle = OBSTACLE if with_obstacle else None
    workspace = WORKSPACE if with_obstacle else None
    y = np.hstack([SWAP_Q, np.zeros_like(SWAP_Q)])
    h = t_end / steps
    worst = 0.0
    for step in range(steps):
        k1 = filtered_derivative(y, SWAP_GOALS, obstacle, workspace, deflection)
        k2 = filtered_derivative(y + h / 2 * k1, SWAP_GOALS, obstacle, workspace, deflection)
        k3 = filtered_derivative(y + h / 2 * k2, SWAP_GOALS, obstacle, workspace, deflection)
        k4 = filtered_derivative(y + h * k3, SWAP_GOALS, obstacle, workspace, deflection)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        worst = max(worst, float(np.max(np.abs(states[step + 1] - y))))
    moved = float(np.max(np.abs(states[-1, :, :3] - SWAP_Q)))
    what = " with the obstacle sphere and the workspace ball" if with_obstacle else ""
    what += " and the right-hand rule about z" if args.deadlock else ""
    check(f"loop{what}: every row within 1e-7 of numpy's RK4 with quadprog's QP in R^3 at each stage "
          f"(largest difference {worst:.3g}; robots moved {moved:.3g}; rows bound at {BINDING['stages']} of "
          f"{4 * steps * len(SWAP_Q)} robot-stages)", worst <= 1e-7 and moved > 1.0 and BINDING["stages"] > 100)
    ledger = summary(out / "run")["safety"]
    check(f"loop: the filter changed accelerations ({ledger['filtered_stages']} robot-stages), none infeasible",
          ledger["filtered_stages"] > 0 and ledger["infeasible_stages"] == 0)


# ---- head-on, obstacle -----------------------------------------------------------------

def ledger_matches_file(out):
    ledger = summary(out)["safety"]
    last = (Path(out) / "safety.dat").read_text().splitlines()[-1].split()
    return [int(x) for x in last[2:5]] == [ledger["filtered_stages"], ledger["saturated_stages"],
                                           ledger["infeasible_stages"]]


def filtered_and_not(args, name, q, goals, t_end, steps, **scene):
    out = Path(args.out)
    off = scene_cfg(out / f"{name}_off.cfg", q, goals, t_end, steps, filtered=False, **scene)
    on = scene_cfg(out / f"{name}_on.cfg", q, goals, t_end, steps, filtered=True, **scene)
    ok = run(args, 1, off, out / f"{name}_off").returncode == 0
    ok = run(args, 2, on, out / f"{name}_on").returncode == 0 and ok
    if not ok:
        return None, None
    return trajectories(out / f"{name}_off"), trajectories(out / f"{name}_on")


def mode_headon(args):
    out = Path(args.out)
    # the six-robot swap, and two pairs head-on on skew lines (they would meet at the middle)
    skew_q = np.array([[-2.5, 0.0, 0.15], [2.5, 0.0, 0.15], [0.0, -2.5, -0.15], [0.0, 2.5, -0.15]])
    skew_goals = np.array([[2.5, 0.0, 0.15], [-2.5, 0.0, 0.15], [0.0, 2.5, -0.15], [0.0, -2.5, -0.15]])
    for name, q, goals in (("swap", SWAP_Q, SWAP_GOALS), ("skew", skew_q, skew_goals)):
        off, on = filtered_and_not(args, name, q, goals, 10.0, 2000)
        if off is None:
            continue
        gap_off, gap_on = smallest_pair_gap(off, DISTANCE), smallest_pair_gap(on, DISTANCE)
        check(f"{name}: without the filter two robots come closer than D_s = {DISTANCE} (smallest "
              f"|q_i - q_j| - D_s {gap_off:.4g})", gap_off < -0.1)
        check(f"{name}: with the filter every pair's separation |q_i - q_j| - D_s >= -1e-9 at every row "
              f"(smallest {gap_on:.6g}; cKDTree)", gap_on >= -1e-9)
        ledger = summary(out / f"{name}_on")["safety"]
        check(f"{name}: the ledger (filtered {ledger['filtered_stages']}, infeasible {ledger['infeasible_stages']}, "
              f"min_h {ledger['min_h']:.4g}): some filtered, none infeasible, min_h >= 0, safety.dat's last row",
              ledger["filtered_stages"] > 0 and ledger["infeasible_stages"] == 0 and ledger["min_h"] >= 0
              and ledger_matches_file(out / f"{name}_on"))
        moved = float(np.min(np.linalg.norm(on[-1, :, :3] - q, axis=1)))
        check(f"{name}: every robot moved (at least {moved:.3g}) in R^3 with a z part", moved > 1.0
              and float(np.ptp(on[:, :, 2])) > 0.05)


def mode_obstacle(args):
    out = Path(args.out)
    # straight at the sphere (radius 1 at the origin) from three sides, and one fast towards
    # the workspace ball's surface (radius 6) to a goal just inside it, which it overshoots
    q = np.array([[-4.0, 0.05, 0.1], [0.1, -4.0, -0.05], [0.02, 0.03, 4.0], [0.3, 4.0, 0.2]])
    goals = np.array([[4.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, -4.0], [0.3, 5.9, 0.2]])
    velocities = np.zeros_like(q)
    velocities[3] = [0.0, 3.9, 0.0]
    global OBSTACLE
    OBSTACLE = (np.zeros(3), 1.0)
    # without the filter the run stops where a robot hits the sphere or leaves the ball (the
    # checks of docs/model.md): the three at the sphere alone, then the fourth alone
    for name, pick, failure in (("sphere", slice(0, 3), "collision"), ("ball", slice(3, 4), "left_workspace")):
        cfg = scene_cfg(out / f"{name}_off.cfg", q[pick], goals[pick], 8.0, 1600, filtered=False, obstacle=True,
                        workspace=True, velocities=velocities[pick])
        run(args, 1, cfg, out / f"{name}_off", expect=1)
        got = summary(out / f"{name}_off").get("failure")
        check(f"obstacle: without the filter the run stops with {failure} (got {got})", got == failure)
    cfg = scene_cfg(out / "obstacle_on.cfg", q, goals, 8.0, 1600, obstacle=True, workspace=True, velocities=velocities)
    if run(args, 2, cfg, out / "obstacle_on").returncode != 0:
        return
    on = trajectories(out / "obstacle_on")

    def margins(states):
        pos = states[..., :3]
        inside = float(np.min(np.linalg.norm(pos - OBSTACLE[0], axis=2))) - OBSTACLE[1]
        outside = WORKSPACE[1] - float(np.max(np.linalg.norm(pos - WORKSPACE[0], axis=2)))
        return inside, outside

    inside_on, outside_on = margins(on)
    check(f"obstacle: with the filter no centre enters the sphere (smallest |q - c| - rho {inside_on:.6g} >= -1e-9)",
          inside_on >= -1e-9)
    check(f"obstacle: with the filter every centre stays in the workspace ball (R - largest |q - c| "
          f"{outside_on:.6g} >= -1e-9)", outside_on >= -1e-9)
    ledger = summary(out / "obstacle_on")["safety"]
    check(f"obstacle: filtered {ledger['filtered_stages']}, none infeasible, safety.dat's last row the ledger",
          ledger["filtered_stages"] > 0 and ledger["infeasible_stages"] == 0 and ledger_matches_file(out / "obstacle_on"))


# ---- ranks -----------------------------------------------------------------------------

GRID_CFG = f"""simulation = {{ dimension = 3; t_end = 2.0; steps = 200; output_every = 1; stability = "ignore";
               exchange = "neighbor"; contact = "ignore"; }};
potential = {{ type = "quadratic"; target = [0.0, 0.0, 0.0]; }};
control = {{ law = "gradient"; gain = 0.2; damping = 2.0; max_acceleration = 1.0;
             safety = {{ type = "barrier"; gamma = 1.0; range = 1.2; distance = {DISTANCE!r}; }}; }};
formation = {{ stiffness = 4.0; damping = 0.0; edges = {{ type = "radius"; radius = 1.5; }}; rest_length = 0.4; }};
robots = {{ layout = "grid"; rows = 4; cols = 5; layers = 4; spacing = 1.0; origin = [-2.0, -1.5, -1.5]; }};
"""


def same_ledger(a, b):
    return summary(a)["safety"] == summary(b)["safety"] and \
        (Path(a) / "safety.dat").read_bytes() == (Path(b) / "safety.dat").read_bytes()


def ranks_case(args, name, cfg, sets, swarm):
    out = Path(args.out)
    first = out / f"{name}_np1"
    if run(args, 1, cfg, first, *sets).returncode != 0:
        return None
    for n in (2, 3, 4):
        d = out / f"{name}_np{n}"
        if run(args, n, cfg, d, *sets).returncode != 0:
            continue
        s = summary(d)
        check(f"{name} on {n} ranks: a {swarm} swarm, Robot*.dat and safety.dat byte-identical to 1 rank, the "
              "same ledger", s["setup"]["swarm"] == swarm and same_files(first, d) and same_ledger(first, d),
              f"swarm {s['setup']['swarm']}")
    return first


def mode_ranks(args):
    out = Path(args.out)
    swap = scene_cfg(out / "swap.cfg", SWAP_Q, SWAP_GOALS, 3.0, 600)
    for exchange in ("neighbor", "allgather"):
        ranks_case(args, f"swap_{exchange}", swap, [f'simulation.exchange="{exchange}"'], "whole")
    grid = out / "grid.cfg"
    grid.write_text(GRID_CFG)
    spread = ranks_case(args, "grid_spread", grid, [], "spread")
    whole = ranks_case(args, "grid_whole", grid, ['simulation.exchange="allgather"'], "whole")
    if spread is None or whole is None:
        return
    check("the grid spread and whole: the same files", same_files(spread, whole) and same_ledger(spread, whole))
    states = trajectories(spread)
    gap = smallest_pair_gap(states, DISTANCE)
    ledger = summary(spread)["safety"]
    check(f"the contracting grid: every pair >= D_s - 1e-9 at every row (smallest |q_i - q_j| - D_s {gap:.6g}), "
          f"{ledger['filtered_stages']} robot-stages filtered", gap >= -1e-9 and ledger["filtered_stages"] > 0)
    if run(args, 2, grid, out / "grid_off", 'control.safety.type="none"').returncode == 0:
        gap = smallest_pair_gap(trajectories(out / "grid_off"), DISTANCE)
        check(f"the grid without the filter (its limit kept) contracts below D_s (smallest |q_i - q_j| - D_s "
              f"{gap:.4g})", gap < -0.1)


def mode_bodies(args):
    out = Path(args.out)
    body = 0.3  # D_s = r_i + r_j = 0.6
    ok = True
    for name, obstacle in (("swap", False), ("swap_obstacle", True)):
        global OBSTACLE
        OBSTACLE = (np.zeros(3), 0.4)
        off = scene_cfg(out / f"{name}_off.cfg", SWAP_Q, SWAP_GOALS, 10.0, 2000, filtered=False, obstacle=False,
                        workspace=obstacle, body=body)
        on = scene_cfg(out / f"{name}_on.cfg", SWAP_Q, SWAP_GOALS, 10.0, 2000, obstacle=obstacle, workspace=obstacle,
                       body=body)
        if name == "swap":  # without the filter the bodies meet (the contact search counts them)
            if run(args, 1, off, out / f"{name}_off").returncode == 0:
                contacts = summary(out / f"{name}_off")["robot_contact"]["contacts"]
                check(f"bodies: without the filter the 3-D contact search counts contacts ({contacts})", contacts > 0)
        if run(args, 3, on, out / f"{name}_on").returncode != 0:
            ok = False
            continue
        s = summary(out / f"{name}_on")
        states = trajectories(out / f"{name}_on")
        gap = smallest_pair_gap(states, 2 * body)
        what = "with an obstacle sphere and the workspace ball" if obstacle else "alone"
        check(f"bodies ({name}, {what}): D_s = r_i + r_j, no contact counted ({s['robot_contact']['contacts']}), every "
              f"pair's |q_i - q_j| - r_i - r_j >= -1e-9 ({gap:.6g}), none infeasible",
              s["robot_contact"]["contacts"] == 0 and gap >= -1e-9 and s["safety"]["infeasible_stages"] == 0
              and s["safety"]["distance"] == "bodies")
        if obstacle:
            pos = states[..., :3]
            inside = float(np.min(np.linalg.norm(pos - OBSTACLE[0], axis=2))) - OBSTACLE[1] - body
            outside = WORKSPACE[1] - body - float(np.max(np.linalg.norm(pos - WORKSPACE[0], axis=2)))
            check(f"bodies: each body kept off the sphere (|q - c| - rho - r >= -1e-9: {inside:.6g}) and inside "
                  f"the ball (R - r - |q - c| >= -1e-9: {outside:.6g})", inside >= -1e-9 and outside >= -1e-9)
    return ok


def plane_swap_in_space(path, z, deadlock):
    """configs/safety/antipodal_swap_filter.cfg (the plane's eight-robot swap under the
    filter) written in 3-D in the plane z = const: every position and target with that z
    (as floats: libconfig's arrays take one type)."""
    text = (ROOT / "configs/safety/antipodal_swap_filter.cfg").read_text()
    text = re.sub(r"position = \[([^,\]]+), ([^,\]]+)\]", lambda m: f"position = [{float(m[1])!r}, {float(m[2])!r}, {z!r}]", text)
    text = re.sub(r"target = \[([^,\]]+), ([^,\]]+)\]", lambda m: f"target = [{float(m[1])!r}, {float(m[2])!r}, {z!r}]", text)
    text = text.replace("simulation: {", "simulation: { dimension = 3;", 1)
    text = text.replace('deadlock = "right_hand"', f'deadlock = "{deadlock}"')
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text)
    return path


def mode_deadlock(args):
    """the plane's deadlocked swap lifted to z = 0.7: the right-hand rule about z gets every
    robot to its goal as in the plane (the same x, y rows to 1e-6, z kept), without it
    they stay short; the same files on 1 and 3 ranks."""
    out = Path(args.out)
    z = 0.7
    plane = ROOT / "configs/safety/antipodal_swap_filter.cfg"
    if run(args, 1, plane, out / "plane").returncode != 0:
        return
    lifted = plane_swap_in_space(out / "swap3d.cfg", z, "right_hand")
    check("deadlock: the plane's swap written in 3-D (8 positions, 8 targets and the well's target with z)",
          lifted.read_text().count(f", {z!r}]") == 17)
    if run(args, 1, lifted, out / "space").returncode != 0 or run(args, 3, lifted, out / "space3").returncode != 0:
        return
    flat = np.stack([rows(p) for p in sorted((out / "plane").glob("Robot*.dat"))])  # t x vx y vy
    space = np.stack([rows(p) for p in sorted((out / "space").glob("Robot*.dat"))])  # t x vx y vy z vz
    xy = float(np.max(np.abs(space[..., 1:5] - flat[..., 1:5])))
    zs = float(np.max(np.abs(space[..., 5] - z))) + float(np.max(np.abs(space[..., 6])))
    check(f"deadlock: the 3-D rows in z = {z} are the plane's (x, y, vx, vy within 1e-6: {xy:.3g}; z, vz kept: {zs:.3g})",
          xy <= 1e-6 and zs == 0.0)
    goals = -space[:, 0, [1, 3, 5]] + np.array([0.0, 0.0, 2 * z])  # each robot's goal: its antipode in the plane
    miss = float(np.max(np.linalg.norm(space[:, -1, [1, 3, 5]] - goals, axis=1)))
    s = summary(out / "space")
    check(f"deadlock: with the rule every robot within 0.05 of its goal at the end ({miss:.3g}), no contact, none "
          f"infeasible", miss <= 0.05 and s["robot_contact"]["contacts"] == 0 and s["safety"]["infeasible_stages"] == 0)
    check("deadlock: 3 ranks' Robot*.dat and safety.dat those of 1 rank", same_files(out / "space", out / "space3")
          and same_ledger(out / "space", out / "space3"))
    stuck = plane_swap_in_space(out / "stuck.cfg", z, "none")
    if run(args, 1, stuck, out / "stuck").returncode != 0:
        return
    held = np.stack([rows(p) for p in sorted((out / "stuck").glob("Robot*.dat"))])
    short = float(np.min(np.linalg.norm(held[:, -1, [1, 3, 5]] - goals, axis=1)))
    check(f"deadlock: without the rule (deadlock = \"none\") the swap stays short of its goals (every robot "
          f"> 1 away: {short:.3g})", short > 1.0)


def mode_tetrahedra(args):
    out = Path(args.out)
    cfg = ROOT / "configs/3d/two_tetrahedra.cfg"
    run(args, 2, cfg, out / "off", 'control.safety.type="none"', 'control.max_acceleration="none"', expect=1)
    check("two tetrahedra without the filter and its limit: robot_collision",
          summary(out / "off").get("failure") == "robot_collision")
    if run(args, 2, cfg, out / "on", "simulation.output_every=1").returncode != 0:
        return
    s = summary(out / "on")
    states = trajectories(out / "on")
    gap = smallest_pair_gap(states, 0.3)
    speed = float(np.max(np.linalg.norm(states[-1, :, 3:], axis=1)))
    apart = states[-1, :4, 0].max() < states[-1, 4:, 0].min()
    check(f"two tetrahedra as shipped (the filter on): no contact, bodies apart at every row (smallest "
          f"|q_i - q_j| - r_i - r_j {gap:.6g} >= -1e-9), at rest apart at the end (speed {speed:.3g}, L left of R: "
          f"{apart})", s["robot_contact"]["contacts"] == 0 and gap >= -1e-9 and speed < 0.05 and apart)


def mode_restart(args):
    out = Path(args.out)
    swap = scene_cfg(out / "swap.cfg", SWAP_Q, SWAP_GOALS, 3.0, 600)
    whole, part = out / "whole", out / "restarted"
    if run(args, 2, swap, whole).returncode != 0 or \
            run(args, 2, swap, part, "simulation.checkpoint_every=280").returncode != 0:
        return
    command = [args.mpiexec, args.np_flag, "3", args.apfsim, "-q", "--restart", str(part / "checkpoint.bin")]
    again = subprocess.run(command, capture_output=True, text=True, timeout=300)
    check("restart on 3 ranks from the last checkpoint (step 560): exit 0", again.returncode == 0, again.stderr[-800:])
    if again.returncode != 0:
        return
    check("the restart began at step 560", summary(part)["start_step"] == 560)
    check("restart: Robot*.dat, safety.dat and the ledger the uninterrupted run's, byte for byte",
          same_files(whole, part) and same_ledger(whole, part) and summary(whole)["safety"]["filtered_stages"] > 0)


def mode_arkode(args):
    out = Path(args.out)
    swap = scene_cfg(out / "swap.cfg", SWAP_Q, SWAP_GOALS, 3.0, 600)
    arkode = 'simulation.integrator="arkode"'
    if run(args, 1, swap, out / "np1", arkode).returncode != 0:
        return
    if run(args, 3, swap, out / "np3", arkode).returncode == 0:
        check("ARKode (its explicit RK4 table, the filter in its right-hand side): 3 ranks' Robot*.dat, safety.dat "
              "and ledger those of 1 rank", same_files(out / "np1", out / "np3") and same_ledger(out / "np1", out / "np3"))
    states = trajectories(out / "np1")
    gap = smallest_pair_gap(states, DISTANCE)
    check(f"ARKode: every pair >= D_s - 1e-9 at every row ({gap:.6g})", gap >= -1e-9)
    # the energy budget counts the filter's force m (a - a_des) . v in the input power: the
    # balance closes only with it
    if run(args, 2, swap, out / "budget", "simulation.diagnostics=true").returncode == 0:
        budget = summary(out / "budget")["energy_budget"]
        check(f"the energy budget closes with the filter in 3-D (largest relative residual "
              f"{budget['max_relative_residual']:.3g} <= 1e-7)", budget["max_relative_residual"] <= 1e-7)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("mode", choices=["qp", "loop", "headon", "obstacle", "ranks", "restart", "arkode",
                                             "bodies", "tetrahedra", "deadlock"])
    parser.add_argument("--apfsim")
    parser.add_argument("--mpiexec")
    parser.add_argument("--np-flag", default="-n")
    parser.add_argument("--out")
    parser.add_argument("--test-safety")
    parser.add_argument("--instances", type=int, default=1400)
    parser.add_argument("--seed", type=int, default=24)
    parser.add_argument("--obstacle", action="store_true")
    parser.add_argument("--deadlock", action="store_true")
    args = parser.parse_args()
    modes = {"qp": mode_qp, "loop": mode_loop, "headon": mode_headon, "obstacle": mode_obstacle, "ranks": mode_ranks,
             "restart": mode_restart, "arkode": mode_arkode, "bodies": mode_bodies,
             "tetrahedra": mode_tetrahedra, "deadlock": mode_deadlock}
    modes[args.mode](args)
    return summary_line("check_space_filter", args.mode)


if __name__ == "__main__":
    sys.exit(main())
