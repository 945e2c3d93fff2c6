"""The model in numpy (docs/model.md): the potential phi, free space, clearances, edge
lengths, and the plane area the plots show; a 3-D run's phi, its slices and its box. Units are the run's own (free units)."""

from __future__ import annotations

import numpy as np

from .params import Params


def betas(params: Params, x, y):
    """[beta_0 (workspace, when bounded), beta_1..beta_M] as arrays like x."""
    out = []
    if params.workspace is not None:
        c, r = params.workspace.center, params.workspace.radius
        dx, dy = x - c[0], y - c[1]
        out.append(r * r - (dx * dx + dy * dy))
    for ob in params.obstacles:
        c, r = ob.center, ob.radius
        dx, dy = x - c[0], y - c[1]
        out.append((dx * dx + dy * dy) - r * r)
    return out


def free_space(params: Params, x, y) -> np.ndarray:
    """True where every beta_k > 0: inside the workspace (when given), outside every
    obstacle. Either potential: a run stops when a robot leaves free space."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    free = np.ones(np.broadcast(x, y).shape, dtype=bool)
    for b in betas(params, x, y):
        free &= b > 0
    return free


def phi(params: Params, x, y, outside: float | None = None) -> np.ndarray:
    """phi at points (x, y), as in docs/model.md.

    outside=None gives apfsim's own values: the quadratic potential everywhere, the
    navigation function 1 outside free space (its value on every boundary). A number
    (np.nan to mask a plot) replaces phi outside free space, for either potential.

    The navigation function is evaluated in logarithms like apfsim does:
    L = sum_k ln beta_k, A = logaddexp(kappa ln gamma, L), phi = exp(ln gamma - A/kappa),
    so that many obstacles neither underflow nor overflow.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    tx, ty = params.target
    dx, dy = x - tx, y - ty
    gamma = dx * dx + dy * dy
    if params.potential == "quadratic":
        val = 0.5 * gamma
        if outside is None:
            return val
        return np.where(free_space(params, x, y), val, outside)
    kappa = params.kappa
    shape = np.broadcast(x, y).shape
    L = np.zeros(shape)
    free = np.ones(shape, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for b in betas(params, x, y):
            ok = b > 0
            free &= ok
            L = L + np.log(np.where(ok, b, 1.0))
        lg = np.log(gamma)                         # -inf at the target: phi = 0 there
        A = np.logaddexp(kappa * lg, L)
        val = np.exp(lg - A / kappa)
    return np.where(free, val, 1.0 if outside is None else outside)


def clearance(params: Params, q: np.ndarray):
    """Clearances of points q (..., 2): (to obstacles (..., M), to workspace boundary (...)).

    Obstacle k: |q - c_k| - rho_k; workspace: rho_0 - |q - c_0| (None without one).
    Negative means inside an obstacle / outside the workspace.
    """
    q = np.asarray(q, dtype=float)
    if q.shape[-1] == 3:                 # a 3-D run: balls
        return _clearance_space(params, q)
    obs = np.stack([np.hypot(q[..., 0] - o.center[0], q[..., 1] - o.center[1]) - o.radius
                    for o in params.obstacles], axis=-1) if params.obstacles \
        else np.zeros(q.shape[:-1] + (0,))
    ws = None
    if params.workspace is not None:
        c = params.workspace.center
        ws = params.workspace.radius - np.hypot(q[..., 0] - c[0], q[..., 1] - c[1])
    return obs, ws


def _clearance_space(params: Params, q: np.ndarray):
    def dist(c):
        d = q - c
        return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
    obs = np.stack([dist(o.center) - o.radius for o in params.obstacles], axis=-1) \
        if params.obstacles else np.zeros(q.shape[:-1] + (0,))
    ws = params.workspace.radius - dist(params.workspace.center) \
        if params.workspace is not None else None
    return obs, ws


def distances(d: np.ndarray) -> np.ndarray:
    """|d| over the last axis of d (..., 2) or (..., 3): np.hypot in the plane (the
    figures' numbers, bit for bit), the sum of squares in R^3."""
    if d.shape[-1] == 3:
        return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
    return np.hypot(d[..., 0], d[..., 1])


def edge_lengths(q: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """|r_ij| for positions q (..., N, 2): shape (..., E)."""
    # np.take on contiguous coordinates and indices: 3 to 4 times faster than fancy
    # indexing of q (10^6 edges), the same numbers
    return edge_lengths_ij(q, np.ascontiguousarray(edges[:, 0]), np.ascontiguousarray(edges[:, 1]))


def edge_lengths_ij(q: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """edge_lengths for the edges (i[k], j[k]), i and j contiguous (a caller that asks
    for many blocks of rows splits its edges once)."""
    q = np.asarray(q)
    if q.shape[-1] == 3:                 # a 3-D run
        d = np.take(q, i, axis=-2) - np.take(q, j, axis=-2)
        return distances(d)
    x, y = np.ascontiguousarray(q[..., 0]), np.ascontiguousarray(q[..., 1])
    dx = np.take(x, i, axis=-1)
    dx -= np.take(x, j, axis=-1)
    dy = np.take(y, i, axis=-1)
    dy -= np.take(y, j, axis=-1)
    dx *= dx                             # in place: sqrt(dx * dx + dy * dy), bit for bit
    dy *= dy
    dx += dy
    return np.sqrt(dx, out=dx)


def plot_extent(params: Params, points: np.ndarray | None = None, grow: float = 0.15):
    """(xmin, xmax, ymin, ymax) for the plots.

    Navigation function with a workspace: the workspace disc's box, a little margin. The
    quadratic potential, or no workspace: the bounding box of the given points
    (trajectories or initial positions), the target and any obstacles, grown by `grow`
    of its size.
    """
    if params.potential == "navigation" and params.workspace is not None:
        c, r = params.workspace.center, params.workspace.radius
        m = 1.04 * r
        return tuple(float(v) for v in (c[0] - m, c[0] + m, c[1] - m, c[1] + m))
    pts = [params.target.reshape(1, 2), params.positions.reshape(-1, 2)]
    if points is not None:
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        pts.append(p[np.all(np.isfinite(p), axis=1)])
    for o in params.obstacles:
        pts.append(o.center.reshape(1, 2) + np.array([[-1, -1], [1, 1]]) * o.radius)
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    size = max(float(np.max(hi - lo)), 1e-9)
    pad = grow * size + 1e-9
    cx, cy = (lo + hi) / 2
    half = (hi - lo) / 2 + pad
    return tuple(float(v) for v in (cx - half[0], cx + half[0], cy - half[1], cy + half[1]))


def potential_grid(params: Params, extent, n: int = 250, outside: float = np.nan):
    """X, Y, PHI on an n x n grid over extent; values outside free space = `outside`."""
    xs = np.linspace(extent[0], extent[1], n)
    ys = np.linspace(extent[2], extent[3], n)
    X, Y = np.meshgrid(xs, ys)
    return X, Y, phi(params, X, Y, outside=outside)


# ---------------------------------------------------------------------------------------
# 3-D runs (docs/model.md, "3-D"): the same formulas with |.| in R^3, balls for discs
# ---------------------------------------------------------------------------------------

def betas_space(params: Params, x, y, z):
    """[beta_0 (workspace ball, when bounded), beta_1..beta_M (obstacle balls)] at (x, y, z)."""
    out = []
    if params.workspace is not None:
        c, r = params.workspace.center, params.workspace.radius
        dx, dy, dz = x - c[0], y - c[1], z - c[2]
        out.append(r * r - (dx * dx + dy * dy + dz * dz))
    for ob in params.obstacles:
        c, r = ob.center, ob.radius
        dx, dy, dz = x - c[0], y - c[1], z - c[2]
        out.append((dx * dx + dy * dy + dz * dz) - r * r)
    return out


def phi_space(params: Params, x, y, z, outside: float | None = None) -> np.ndarray:
    """phi at points (x, y, z) of a 3-D run, as phi() in the plane (the same logarithms;
    outside as there)."""
    x, y, z = (np.asarray(v, dtype=float) for v in (x, y, z))
    tx, ty, tz = params.target
    dx, dy, dz = x - tx, y - ty, z - tz
    gamma = dx * dx + dy * dy + dz * dz
    shape = np.broadcast(x, y, z).shape
    free = np.ones(shape, dtype=bool)
    bs = betas_space(params, x, y, z)
    for b in bs:
        free &= b > 0
    if params.potential == "quadratic":
        val = np.broadcast_to(0.5 * gamma, shape)
        return val.copy() if outside is None else np.where(free, val, outside)
    L = np.zeros(shape)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for b in bs:
            L = L + np.log(np.where(b > 0, b, 1.0))
        lg = np.log(gamma)
        val = np.exp(lg - np.logaddexp(params.kappa * lg, L) / params.kappa)
    return np.where(free, val, 1.0 if outside is None else outside)


def parse_slice(text: str | None, params: Params):
    """The plane of a 3-D potential figure: "AXIS=VALUE" (AXIS x, y or z), or None for
    z = the target's z. Returns (axis index, value)."""
    if text is None:
        return 2, float(params.target[2])
    axis, sep, value = text.partition("=")
    axis = axis.strip().lower()
    if not sep or axis not in ("x", "y", "z"):
        raise ValueError(f"--slice {text!r}: expected AXIS=VALUE with AXIS x, y or z (e.g. z=1.0)")
    try:
        v = float(value)
    except ValueError:
        raise ValueError(f"--slice {text!r}: {value.strip()!r} is not a number") from None
    if not np.isfinite(v):
        raise ValueError(f"--slice {text!r}: the value must be finite")
    return "xyz".index(axis), v


def slice_axes(axis: int):
    """The plane's two in-plane axes (u, v), in x, y, z order."""
    return tuple(k for k in range(3) if k != axis)


def slice_discs(params: Params, axis: int, value: float):
    """The balls cut by the plane coordinate[axis] = value: [(kind, k, centre (2,) in the
    plane's (u, v), radius)], kind "workspace" or "obstacle"; a ball the plane misses is
    left out (radius sqrt(rho^2 - d^2), d the centre's distance to the plane)."""
    u, v = slice_axes(axis)
    out = []
    balls = ([("workspace", 0, params.workspace)] if params.workspace is not None else []) + \
        [("obstacle", k, ob) for k, ob in enumerate(params.obstacles)]
    for kind, k, ball in balls:
        d = value - float(ball.center[axis])
        if abs(d) < ball.radius:
            out.append((kind, k, np.array([ball.center[u], ball.center[v]]),
                        float(np.sqrt(ball.radius ** 2 - d * d))))
    return out


def slice_grid(params: Params, axis: int, value: float, extent, n: int = 250,
               outside: float = np.nan):
    """U, V, PHI on an n x n grid of the plane coordinate[axis] = value over extent
    (umin, umax, vmin, vmax) of its in-plane axes; values outside free space = outside."""
    U, V = np.meshgrid(np.linspace(extent[0], extent[1], n), np.linspace(extent[2], extent[3], n))
    xyz = [None, None, None]
    a, b = slice_axes(axis)
    xyz[a], xyz[b], xyz[axis] = U, V, np.full_like(U, value)
    return U, V, phi_space(params, *xyz, outside=outside)


def plot_box(params: Params, points: np.ndarray | None = None, grow: float = 0.15):
    """(xmin, xmax, ymin, ymax, zmin, zmax) of a 3-D figure: a cube (equal aspect). The
    workspace ball's box when bounded, else the box of the points, the target, the
    robots' start and the obstacle balls, grown by `grow` of its size."""
    if params.workspace is not None:
        c, r = params.workspace.center, 1.04 * params.workspace.radius
        return tuple(float(v) for k in range(3) for v in (c[k] - r, c[k] + r))
    pts = [params.target.reshape(1, 3), params.positions.reshape(-1, 3)]
    if points is not None:
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        pts.append(p[np.all(np.isfinite(p), axis=1)])
    for o in params.obstacles:
        pts.append(o.center.reshape(1, 3) + np.array([[-1, -1, -1], [1, 1, 1]]) * o.radius)
    allp = np.concatenate(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    half = max(float(np.max(hi - lo)), 1e-9) * (0.5 + grow)
    mid = (lo + hi) / 2
    return tuple(float(v) for k in range(3) for v in (mid[k] - half, mid[k] + half))
