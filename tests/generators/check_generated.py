#!/usr/bin/env python3
"""Checks the robots and edges apfsim generated (RUN_DIR/robots.dat, RUN_DIR/edges.dat)
against an independent computation from the configuration (read with libconf):

- layouts: grid and polygon from their formulas; random tile by tile (README) from
  xoshiro256** / splitmix64 written here from their published definitions, and a
  brute-force check of the disc and of min_separation; file from Python's csv module;
- edges: radius by brute force over all pairs (and scipy's cKDTree as a second opinion),
  nearest by brute force with ties to the lower index, delaunay from scipy.spatial.Delaunay
  with co-circular triangles merged back into their polygon and fanned from the lowest
  index (apfsim's documented rule), collinear points as the path along the line;
- rest lengths: hypot of the initial positions, or the configured number.

Usage: check_generated.py CONFIG RUN_DIR"""
import csv
import math
import os
import sys

import libconf
import numpy as np
from scipy.spatial import Delaunay, cKDTree

MASK = (1 << 64) - 1


class Xoshiro256ss:
    """xoshiro256** 1.0 (Blackman and Vigna), seeded by splitmix64."""

    def __init__(self, seed):
        state = seed & MASK
        self.s = []
        for _ in range(4):
            state = (state + 0x9E3779B97F4A7C15) & MASK
            z = state
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
            self.s.append(z ^ (z >> 31))

    @staticmethod
    def rotl(x, k):
        return ((x << k) | (x >> (64 - k))) & MASK

    def next(self):
        s = self.s
        result = (self.rotl((s[1] * 5) & MASK, 7) * 9) & MASK
        t = (s[1] << 17) & MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = self.rotl(s[3], 45)
        return result

    def uniform(self):
        return (self.next() >> 11) * 2.0**-53


def random_tiles(layout):
    """The random layout, tile by tile, from README's description (brute force within the
    3 x 3 tiles around a candidate)."""
    n, R = layout["count"], float(layout["radius"])
    cx, cy = (float(v) for v in layout.get("center", [0.0, 0.0]))
    d = float(layout.get("min_separation", 0.0))
    seed = layout.get("seed", 1)
    m = max(1, math.floor(2 * R / max(d, math.sqrt(64 * math.pi * R * R / n))))
    T = 2 * R / m
    x0, y0 = cx - R, cy - R
    step = T / 16

    def weight(tx, ty):
        bx, by = x0 + tx * T, y0 + ty * T
        count = 0
        for j in range(16):
            for i in range(16):
                ex, ey = bx + (i + 0.5) * step - cx, by + (j + 0.5) * step - cy
                count += ex * ex + ey * ey <= R * R
        return count

    w = [weight(t % m, t // m) for t in range(m * m)]
    W = sum(w)
    counts = [n * wt // W for wt in w]
    order = sorted((t for t in range(m * m) if w[t] > 0), key=lambda t: (-(n * w[t] % W), t))
    for t in order[: n - sum(counts)]:
        counts[t] += 1
    placed = {}
    for color in range(4):
        for t in range(m * m):
            tx, ty = t % m, t // m
            if tx % 2 + 2 * (ty % 2) != color:
                continue
            rng = Xoshiro256ss((seed + 0x9E3779B97F4A7C15 * (t + 1)) & MASK)
            near = [q for dy in (-1, 0, 1) for dx in (-1, 0, 1)
                    if 0 <= tx + dx < m and 0 <= ty + dy < m
                    for q in placed.get((ty + dy) * m + tx + dx, [])]
            mine = []
            bx, by = x0 + tx * T, y0 + ty * T
            while len(mine) < counts[t]:
                x = bx + T * rng.uniform()
                y = by + T * rng.uniform()
                if (x - cx) * (x - cx) + (y - cy) * (y - cy) > R * R:
                    continue
                if any((x - q[0]) * (x - q[0]) + (y - q[1]) * (y - q[1]) < d * d for q in near + mine):
                    continue
                mine.append((x, y))
            placed[t] = mine
    return [q for t in range(m * m) for q in placed.get(t, [])]


def expected_robots(layout, config_dir):
    """[(name, x, y, vx, vy, mass)] in index order."""
    velocity = list(layout.get("velocity", [0.0, 0.0]))
    mass = float(layout.get("mass", 1.0))
    kind = layout["layout"]
    positions = []
    if kind == "grid":
        origin = layout.get("origin", [0.0, 0.0])
        s = float(layout["spacing"])
        for row in range(layout["rows"]):
            for col in range(layout["cols"]):
                positions.append((origin[0] + col * s, origin[1] + row * s))
    elif kind == "polygon":
        n, r = layout["count"], float(layout["radius"])
        c, a0 = layout.get("center", [0.0, 0.0]), float(layout.get("angle", 0.0))
        for k in range(n):
            a = a0 + 2 * math.pi * k / n
            positions.append((c[0] + r * math.cos(a), c[1] + r * math.sin(a)))
    elif kind == "random":
        positions = random_tiles(layout)
    elif kind == "file":
        rows = []
        with open(os.path.join(config_dir, layout["path"]), newline="") as handle:
            reader = csv.DictReader(handle, skipinitialspace=True)
            for row in reader:
                if not any((v or "").strip() for v in row.values()):
                    continue
                row = {k.strip(): v.strip() for k, v in row.items()}
                rows.append(
                    (
                        row["name"],
                        float(row["x"]),
                        float(row["y"]),
                        float(row.get("vx", velocity[0])),
                        float(row.get("vy", velocity[1])),
                        float(row.get("mass", mass)),
                    )
                )
        return rows
    else:
        raise ValueError(kind)
    return [(f"r{k}", x, y, velocity[0], velocity[1], mass) for k, (x, y) in enumerate(positions)]


def radius_edges(xy, r):
    d2 = ((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=2)
    n = len(xy)
    brute = {(i, j) for i in range(n) for j in range(i + 1, n) if d2[i, j] < r * r}
    # a second opinion where no distance sits at r itself (cKDTree counts d <= r)
    if not np.any(np.isclose(np.sqrt(d2), r, rtol=1e-12, atol=0)):
        tree = {tuple(sorted(p)) for p in cKDTree(xy).query_pairs(r)}
        assert tree == brute, "cKDTree and brute force disagree"
    return brute


def nearest_edges(xy, k):
    n = len(xy)
    edges = set()
    for i in range(n):
        ex = xy[i, 0] - xy[:, 0]
        ey = xy[i, 1] - xy[:, 1]
        d2 = ex * ex + ey * ey
        order = sorted((d2[j], j) for j in range(n) if j != i)
        for _, j in order[:k]:
            edges.add((min(i, j), max(i, j)))
    # cKDTree's k-th distance agrees (it breaks ties its own way, so compare distances only)
    dist, _ = cKDTree(xy).query(xy, k=k + 1)
    for i in range(n):
        ex = xy[i, 0] - xy[:, 0]
        ey = xy[i, 1] - xy[:, 1]
        mine = sorted(math.sqrt(v) for j, v in enumerate(ex * ex + ey * ey) if j != i)[k - 1]
        assert math.isclose(mine, dist[i, k], rel_tol=1e-12, abs_tol=1e-300), (i, mine, dist[i, k])
    return edges


def delaunay_edges(xy):
    n = len(xy)
    if n < 2:
        return set()
    # collinear: the path in order along the line
    far = int(np.argmax(((xy - xy[0]) ** 2).sum(axis=1)))
    direction = (xy[far] - xy[0]) / np.linalg.norm(xy[far] - xy[0])
    extent = float(np.max(xy.max(axis=0) - xy.min(axis=0)))
    cross = (xy[:, 0] - xy[0, 0]) * direction[1] - (xy[:, 1] - xy[0, 1]) * direction[0]
    if n < 3 or np.all(np.abs(cross) <= 1e-12 * extent):
        order = np.argsort((xy - xy[0]) @ direction, kind="stable")
        return {(min(a, b), max(a, b)) for a, b in zip(order[:-1].tolist(), order[1:].tolist())}
    tri = Delaunay(xy)
    simplices = tri.simplices
    # merge neighbouring triangles that share a circumcircle (co-circular points)
    parent = list(range(len(simplices)))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def incircle(a, b, c, d):
        m = np.array([[*(xy[p] - xy[d]), ((xy[p] - xy[d]) ** 2).sum()] for p in (a, b, c)])
        return np.linalg.det(m)

    scale = extent**4
    for t, neighbours in enumerate(tri.neighbors):
        for side, u in enumerate(neighbours):
            if u < 0 or u < t:
                continue
            opposite = [p for p in simplices[u] if p not in simplices[t]][0]
            if abs(incircle(*simplices[t], opposite)) <= 1e-10 * scale:
                parent[find(u)] = find(t)
    groups = {}
    for t, simplex in enumerate(simplices):
        groups.setdefault(find(t), set()).update(simplex.tolist())
    edges = set()
    for points in groups.values():
        points = sorted(points)
        centre = xy[points].mean(axis=0)
        ring = sorted(points, key=lambda p: (math.atan2(xy[p, 1] - centre[1], xy[p, 0] - centre[0]), p))
        m = len(ring)
        for v in range(m):
            a, b = ring[v], ring[(v + 1) % m]
            edges.add((min(a, b), max(a, b)))
        low = ring.index(min(ring))
        for v in range(2, m - 1):
            a, b = ring[low], ring[(low + v) % m]
            edges.add((min(a, b), max(a, b)))
    return edges


def read_rows(path):
    with open(path) as handle:
        return [line.split() for line in handle if line.strip() and not line.startswith("#")]


def main():
    config_path, run_dir = sys.argv[1], sys.argv[2]
    with open(config_path) as handle:
        config = libconf.load(handle)
    failures = []

    def check(what, ok):
        if not ok:
            failures.append(what)
        print(("ok   " if ok else "FAIL ") + what)

    robots_cfg = config["robots"]
    if isinstance(robots_cfg, dict):
        expected = expected_robots(robots_cfg, os.path.dirname(config_path))
    else:
        expected = [
            (r["name"], *r["position"], *r.get("velocity", [0.0, 0.0]), r.get("mass", 1.0)) for r in robots_cfg
        ]
    got = read_rows(os.path.join(run_dir, "robots.dat"))
    check(f"robots.dat has {len(expected)} rows (got {len(got)})", len(got) == len(expected))
    exact = isinstance(robots_cfg, dict) and robots_cfg["layout"] in ("grid", "random", "file")
    worst = 0.0
    for e, g in zip(expected, got):
        if g[0] != e[0] or len(g) != 6:
            check(f"robot row {g} is named {e[0]}", False)
            break
        values = [float(v) for v in g[1:]]
        if exact and values != list(map(float, e[1:])):
            check(f"robot {e[0]}: {values} == {list(e[1:])} exactly", False)
            break
        worst = max(worst, max(abs(a - b) for a, b in zip(values, e[1:])))
    check(f"robot names, positions, velocities, masses match (largest difference {worst:.3g})",
          worst <= 1e-12 and not failures)
    xy = np.array([[e[1], e[2]] for e in expected])
    if isinstance(robots_cfg, dict) and robots_cfg["layout"] == "random":
        c, r = robots_cfg.get("center", [0.0, 0.0]), robots_cfg["radius"]
        d = robots_cfg.get("min_separation", 0.0)
        inside = np.all(np.hypot(xy[:, 0] - c[0], xy[:, 1] - c[1]) <= r * (1 + 1e-15))
        check("random robots lie in the disc", bool(inside))
        if len(xy) > 1:
            dist = np.sqrt(((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=2))
            np.fill_diagonal(dist, np.inf)
            check(f"random robots at least min_separation = {d} apart (closest {dist.min():.4g})", dist.min() >= d)

    formation = config.get("formation", {})
    edges_cfg = formation.get("edges", "complete")
    n = len(expected)
    if edges_cfg == "complete":
        want = {(i, j) for i in range(n) for j in range(i + 1, n)}
    elif isinstance(edges_cfg, dict):
        kind = edges_cfg["type"]
        if kind == "radius":
            want = radius_edges(xy, float(edges_cfg["radius"]))
        elif kind == "nearest":
            want = nearest_edges(xy, int(edges_cfg["k"]))
        else:
            want = delaunay_edges(xy)
    else:
        raise SystemExit("edge lists are not generated")
    index = {e[0]: i for i, e in enumerate(expected)}
    rows = read_rows(os.path.join(run_dir, "edges.dat"))
    pairs = [(index[a], index[b]) for a, b, _ in rows]
    check(f"edges.dat in sorted (i, j), i < j, order ({len(pairs)} edges)",
          all(i < j for i, j in pairs) and pairs == sorted(set(pairs)))
    missing, extra = sorted(want - set(pairs)), sorted(set(pairs) - want)
    check(f"edge set matches the independent one ({len(want)} edges; missing {missing[:5]}, extra {extra[:5]})",
          not missing and not extra)
    rest = formation.get("rest_length", "initial")
    worst = 0.0
    for (i, j), row in zip(pairs, rows):
        d = math.hypot(xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]) if rest == "initial" else float(rest)
        worst = max(worst, abs(float(row[2]) - d) / max(d, 1e-300))
    check(f"rest lengths (largest relative difference {worst:.3g})", worst <= 1e-14)
    print(f"check_generated: {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
