"""The model in numpy (docs/model.md): the potential phi, free space, clearances, edge
lengths, and the plane area the plots show. Units are the run's own (free units)."""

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
    obs = np.stack([np.hypot(q[..., 0] - o.center[0], q[..., 1] - o.center[1]) - o.radius
                    for o in params.obstacles], axis=-1) if params.obstacles \
        else np.zeros(q.shape[:-1] + (0,))
    ws = None
    if params.workspace is not None:
        c = params.workspace.center
        ws = params.workspace.radius - np.hypot(q[..., 0] - c[0], q[..., 1] - c[1])
    return obs, ws


def edge_lengths(q: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """|r_ij| for positions q (..., N, 2): shape (..., E)."""
    # np.take on contiguous coordinates and indices: 3 to 4 times faster than fancy
    # indexing of q (10^6 edges), the same numbers
    return edge_lengths_ij(q, np.ascontiguousarray(edges[:, 0]), np.ascontiguousarray(edges[:, 1]))


def edge_lengths_ij(q: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """edge_lengths for the edges (i[k], j[k]), i and j contiguous (a caller that asks
    for many blocks of rows splits its edges once)."""
    q = np.asarray(q)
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
