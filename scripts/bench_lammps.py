#!/usr/bin/env python3
"""The LAMMPS peer of apfsim's grid spring-network benchmark.

Writes a LAMMPS data file and input script for an R x C grid of atoms (spacing s, atom
k = row * cols + col at (col * s, row * s), LAMMPS id k + 1, the order of apfsim's
robots = { layout = "grid"; } where robot k is named r<k>) joined by harmonic bonds, and
runs it with `lmp` on 1..P MPI processes, reporting the loop time as atom-steps/s.

Networks (--edges):
  radius    every pair closer than --radius (default 1.5: on a spacing-1 grid the 4 axis
            and 4 diagonal neighbours, 4 bonds per atom), as apfsim's
            formation.edges = { type = "radius"; radius = 1.5; }
  delaunay  right, up and one diagonal per cell (3 bonds per atom): a Delaunay
            triangulation of the grid. The diagonal is --diagonal ne ((r,c)-(r+1,c+1)) or
            nw ((r,c+1)-(r+1,c)); or --edges-file DIR/edges.dat (apfsim's output,
            "name_i name_j rest_length" rows, names r<k>) takes apfsim's own edges, whatever
            diagonal its triangulation chose in each cell.

The model (2-D, units lj, mass 1): bond_style harmonic E = K (r - r0)^2 with r0 the
initial length and K = stiffness * r0^2 (so 2K matches the linear stiffness 2 k_s d^2 of
apfsim's penalty force k_s (|r|^2 - d^2) r), fix nve (velocity Verlet, one force
evaluation per step), fix viscous (-c v), fix spring/self (-k_f (x - x0), a quadratic well
around each atom's start), fix enforce2d; all atoms start with the same velocity so the
network moves and LAMMPS reneighbours as it would in a real run. No pair style: the
network has only bonds, so LAMMPS builds no pair neighbour list; ghosts come from
comm_modify cutoff (the longest bond plus the skin). Thermo output only at the start and
the end of the run.

Timings: the "Loop time of T on P procs for S steps with N atoms" line of LAMMPS's log,
so setup (read_data, special lists, the first neighbour build) is not in the rate; the
setup time is the process wall time minus the loop time.

3-D (--dimension 3): the spring lattice of configs/3d/lattice_100k.cfg, layers of rows x
cols (atom k = (layer * rows + row) * cols + col at (col, row, layer) s, apfsim's
robots.layers order), each atom bonded to its 6 axis neighbours (apfsim: radius 1.1 s),
run by both programs on --np ranks (one count, default 2) for the same steps (default: 10^8
atom-steps / N, at least 20) at the sizes --sizes (COLSxROWSxLAYERS, default 46x46x48 and
100x100x100: N = 101,568 and 10^6; --small: 6x6x6, 20 steps, one run, a check that both
sides run, not a timing). LAMMPS: dimension 3, boundary f f f, the same bonds, fix nve,
viscous and spring/self, no enforce2d; apfsim: the lattice configuration with the MODEL
parameters (gain, damping, stiffness, dt, the velocity (0.5, 0.25, 0.125)), RK4. Reported:
apfsim's robot-stages/s (summary.json: N x 4 stages x steps / the time loop) against
LAMMPS' atom-steps/s (its loop time), their ratio (the issue's goal: at least 1.5), and
every rank's peak resident memory (each rank under /usr/bin/time -f %M), MB.
"""
import argparse
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

MPI_ENV = {
    "OMPI_ALLOW_RUN_AS_ROOT": "1",
    "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    "OMPI_MCA_rmaps_base_oversubscribe": "1",
}

# The model parameters shared with apfsim's benchmark configuration (bench_scale.py).
MODEL = {
    "dt": 0.01,          # time step (apfsim: simulation.dt)
    "stiffness": 10.0,   # k_s of apfsim's penalty; LAMMPS bond K = k_s * r0^2
    "damping": 0.1,      # c: apfsim control.damping, LAMMPS fix viscous gamma
    "gain": 1.0e-3,      # k_f: apfsim control.gain (quadratic well), LAMMPS fix spring/self K
    "velocity": (0.5, 0.25),  # every atom's initial velocity
}

LOOP_RE = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


# ------------------------------------------------------------------------------------ #
# The network                                                                            #
# ------------------------------------------------------------------------------------ #

def grid_positions(rows, cols, spacing, origin=(0.0, 0.0)):
    """Positions of robot/atom k = row * cols + col, shape (rows * cols, 2)."""
    col, row = np.meshgrid(np.arange(cols), np.arange(rows))
    return np.column_stack([origin[0] + col.ravel() * spacing, origin[1] + row.ravel() * spacing])


def _offset_pairs(rows, cols, dr, dc):
    """Index pairs (k, k') with k' at (row + dr, col + dc), both inside the grid."""
    r0, r1 = max(0, -dr), rows - max(0, dr)
    c0, c1 = max(0, -dc), cols - max(0, dc)
    if r1 <= r0 or c1 <= c0:
        return np.empty((0, 2), dtype=np.int64)
    col, row = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
    a = (row * cols + col).ravel()
    b = ((row + dr) * cols + col + dc).ravel()
    return np.column_stack([np.minimum(a, b), np.maximum(a, b)])


def grid_edges(rows, cols, spacing=1.0, edges="radius", radius=1.5, diagonal="ne"):
    """Sorted (i, j), i < j, edge array of a grid network (see the module comment)."""
    if edges == "radius":
        reach = int(math.floor(radius / spacing))
        offsets = [(dr, dc) for dr in range(0, reach + 1) for dc in range(-reach, reach + 1)
                   if (dr > 0 or dc > 0) and spacing * math.hypot(dr, dc) < radius]
    elif edges == "delaunay":
        offsets = [(0, 1), (1, 0), (1, 1) if diagonal == "ne" else (1, -1)]
    else:
        raise ValueError(f"unknown network {edges!r}")
    pairs = np.concatenate([_offset_pairs(rows, cols, dr, dc) for dr, dc in offsets])
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order]


def read_edges_dat(path):
    """apfsim's DIR/edges.dat: '#' comments, rows 'name_i name_j rest_length', names r<k>."""
    i, j = [], []
    with open(path) as f:
        for lineno, line in enumerate(f, 1):
            if not line.strip() or line.startswith("#"):
                continue
            fields = line.split()
            if len(fields) < 2 or not (fields[0].startswith("r") and fields[1].startswith("r")):
                sys.exit(f"{path}:{lineno}: expected 'r<i> r<j> rest_length', got {line.strip()!r}")
            i.append(int(fields[0][1:]))
            j.append(int(fields[1][1:]))
    pairs = np.column_stack([np.minimum(i, j), np.maximum(i, j)]).astype(np.int64)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def diagonal_of(pairs, cols):
    """Which diagonals an edge set of a grid has: a dict {'ne': count, 'nw': count}."""
    d = pairs[:, 1] - pairs[:, 0]
    return {"ne": int(np.count_nonzero(d == cols + 1)), "nw": int(np.count_nonzero(d == cols - 1))}


# ------------------------------------------------------------------------------------ #
# LAMMPS files                                                                           #
# ------------------------------------------------------------------------------------ #

def _write_rows(f, fmt, table, chunk=200000):
    """Writes integer/float rows fast: one %-format per chunk instead of one per row."""
    for start in range(0, len(table), chunk):
        part = table[start:start + chunk]
        f.write((fmt * len(part)) % tuple(part.ravel().tolist()))


def write_data(path, positions, pairs, margin):
    """A LAMMPS data file (atom_style bond): one bond type per distinct rest length."""
    n = len(positions)
    length = np.hypot(*(positions[pairs[:, 1]] - positions[pairs[:, 0]]).T)
    _, types = np.unique(np.round(length, 9), return_inverse=True)
    types = types.ravel()
    rest = np.array([length[types == t].mean() for t in range(types.max() + 1)])
    lo = positions.min(axis=0) - margin
    hi = positions.max(axis=0) + margin
    with open(path, "w") as f:
        f.write("apfsim benchmark grid spring network (scripts/bench_lammps.py)\n\n")
        f.write(f"{n} atoms\n{len(pairs)} bonds\n1 atom types\n{len(rest)} bond types\n\n")
        f.write(f"{lo[0]:.6f} {hi[0]:.6f} xlo xhi\n{lo[1]:.6f} {hi[1]:.6f} ylo yhi\n-0.5 0.5 zlo zhi\n\n")
        f.write("Masses\n\n1 1.0\n\nAtoms # bond\n\n")
        ids = np.arange(1, n + 1)
        atoms = np.column_stack([ids, np.ones(n, dtype=np.int64), np.ones(n, dtype=np.int64)])
        # id mol type x y z, positions exactly as apfsim's grid generator places them
        for start in range(0, n, 200000):
            a = atoms[start:start + 200000]
            p = positions[start:start + 200000]
            f.write("".join(f"{r[0]} {r[1]} {r[2]} {x!r} {y!r} 0.0\n"
                            for r, x, y in zip(a.tolist(), p[:, 0].tolist(), p[:, 1].tolist())))
        f.write("\nBonds\n\n")
        bonds = np.column_stack([np.arange(1, len(pairs) + 1), types + 1, pairs[:, 0] + 1, pairs[:, 1] + 1])
        _write_rows(f, "%d %d %d %d\n", bonds)
    return rest


def write_input(path, data, rest, steps, model=MODEL, skin=0.3):
    """The LAMMPS input script; every setting is explained in docs/performance.md."""
    # LAMMPS's own estimate for bonded systems without a pair style (1.5 r0 + skin)
    cutoff = 1.5 * float(rest.max()) + skin + 1e-3
    lines = [
        "# apfsim benchmark peer (scripts/bench_lammps.py); settings: docs/performance.md",
        "units           lj",
        "dimension       2",
        "boundary        f f p",
        "atom_style      bond",
        "atom_modify     map array sort 0 0.0",
        "special_bonds   lj/coul 1.0 1.0 1.0",
        f"read_data       {data}",
        "bond_style      harmonic",
    ]
    for t, r0 in enumerate(rest, 1):
        lines.append(f"bond_coeff      {t} {float(model['stiffness'] * r0 * r0)!r} {float(r0)!r}")
    lines += [
        f"neighbor        {skin} bin",
        "neigh_modify    delay 0 every 1 check yes",
        f"comm_modify     cutoff {cutoff:.3f}",
        f"velocity        all set {model['velocity'][0]} {model['velocity'][1]} 0.0",
        "fix             integrate all nve",
        f"fix             friction all viscous {model['damping']}",
        f"fix             well all spring/self {model['gain']}",
        "fix             plane all enforce2d",
        f"timestep        {model['dt']}",
        "thermo          0",
        "thermo_style    custom step pe ke",
        f"run             {steps}",
    ]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def prepare(workdir, rows, cols, spacing=1.0, edges="radius", radius=1.5, diagonal="ne",
            edges_file=None, steps=100, model=MODEL):
    """Writes data + input into workdir (data reused when already there); returns the
    input path, the number of bonds and the seconds spent writing the data file."""
    os.makedirs(workdir, exist_ok=True)
    tag = f"{rows}x{cols}_s{spacing:g}_{edges}" + (f"_r{radius:g}" if edges == "radius" else
                                                     ("_file" if edges_file else f"_{diagonal}"))
    data = os.path.join(workdir, f"grid_{tag}.data")
    started = time.perf_counter()
    if edges_file:
        pairs = read_edges_dat(edges_file)
    else:
        pairs = grid_edges(rows, cols, spacing, edges, radius, diagonal)
    positions = grid_positions(rows, cols, spacing)
    if not os.path.exists(data) or edges_file:
        margin = 5.0 * spacing + 2.0 * max(abs(v) for v in model["velocity"]) / max(model["damping"], 0.1)
        rest = write_data(data + ".tmp", positions, pairs, margin)
        os.replace(data + ".tmp", data)
    else:
        length = np.hypot(*(positions[pairs[:, 1]] - positions[pairs[:, 0]]).T)
        _, types = np.unique(np.round(length, 9), return_inverse=True)
        types = types.ravel()
        rest = np.array([length[types == t].mean() for t in range(types.max() + 1)])
    written = time.perf_counter() - started
    script = os.path.join(workdir, f"in_{tag}_{steps}.lmp")
    write_input(script, os.path.basename(data), rest, steps, model)
    return script, len(pairs), written


def run(script, ranks, lmp="lmp", mpiexec="mpiexec", rss=False, mpi_args=()):
    """Runs LAMMPS once; returns a dict: loop s, steps, atoms, procs, wall s, setup s
    (wall - loop), rss_kb (peak resident memory of the largest rank, with rss=True)."""
    wrap = ["/usr/bin/time", "-f", "bench-maxrss-kb %M"] if rss and os.path.exists("/usr/bin/time") else []
    command = [mpiexec, *mpi_args, "-n", str(ranks)] + wrap + [lmp, "-in", os.path.basename(script), "-log", "none", "-nocite"]
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=os.path.dirname(script) or ".",
                          env={**os.environ, **MPI_ENV})
    wall = time.perf_counter() - started
    match = LOOP_RE.search(done.stdout)
    if done.returncode != 0 or not match:
        sys.exit(f"bench_lammps: {' '.join(command)} failed (exit {done.returncode}):\n"
                 f"{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    loop, procs, steps, atoms = float(match.group(1)), int(match.group(2)), int(match.group(3)), int(match.group(4))
    rss_kb = [int(v) for v in re.findall(r"bench-maxrss-kb (\d+)", done.stderr)]
    cpu = re.search(r"([0-9.]+)% CPU use", done.stdout)  # below 100: the machine was busy
    return {"loop_s": loop, "procs": procs, "steps": steps, "atoms": atoms, "wall_s": wall,
            "setup_s": wall - loop, "atom_steps_per_s": atoms * steps / loop if loop > 0 else float("nan"),
            "rss_kb": max(rss_kb) if rss_kb else None, "cpu_percent": float(cpu.group(1)) if cpu else None, "command": " ".join(command)}


# ------------------------------------------------------------------------------------ #
# 3-D: the spring lattice (--dimension 3)                                                #
# ------------------------------------------------------------------------------------ #

VELOCITY_3D = (0.5, 0.25, 0.125)  # every atom's / robot's initial velocity in 3-D
TIME = "/usr/bin/time"
# each rank writes its own /usr/bin/time file (ranks printing to one stderr interleave)
PER_RANK = 'exec ' + TIME + ' -f "%M" -o "$0/rss.${OMPI_COMM_WORLD_RANK:-$PMI_RANK}" "$@"'


def lattice_positions(cols, rows, layers, spacing=1.0):
    """Positions of atom k = (layer * rows + row) * cols + col, shape (N, 3)."""
    k = np.arange(cols * rows * layers)
    return np.column_stack([(k % cols) * spacing, (k // cols % rows) * spacing, (k // (cols * rows)) * spacing])


def lattice_edges(cols, rows, layers):
    """Sorted (i, j), i < j: every atom to its +x, +y and +z neighbour (6 a bulk atom)."""
    k = np.arange(cols * rows * layers)
    col, row, layer = k % cols, k // cols % rows, k // (cols * rows)
    pairs = np.concatenate([np.column_stack([k[col < cols - 1], k[col < cols - 1] + 1]),
                            np.column_stack([k[row < rows - 1], k[row < rows - 1] + cols]),
                            np.column_stack([k[layer < layers - 1], k[layer < layers - 1] + cols * rows])])
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def write_data_3d(path, positions, pairs, spacing, margin):
    """A 3-D LAMMPS data file (atom_style bond), one bond type (rest length = spacing)."""
    n = len(positions)
    lo, hi = positions.min(axis=0) - margin, positions.max(axis=0) + margin
    with open(path, "w") as f:
        f.write("apfsim benchmark 3-D spring lattice (scripts/bench_lammps.py --dimension 3)\n\n")
        f.write(f"{n} atoms\n{len(pairs)} bonds\n1 atom types\n1 bond types\n\n")
        for a, name in enumerate("xyz"):
            f.write(f"{lo[a]:.6f} {hi[a]:.6f} {name}lo {name}hi\n")
        f.write("\nMasses\n\n1 1.0\n\nAtoms # bond\n\n")
        for start in range(0, n, 200000):
            p = positions[start:start + 200000]
            f.write("".join(f"{start + t + 1} 1 1 {x!r} {y!r} {z!r}\n"
                            for t, (x, y, z) in enumerate(p.tolist())))
        f.write("\nBonds\n\n")
        bonds = np.column_stack([np.arange(1, len(pairs) + 1), np.ones(len(pairs), dtype=np.int64),
                                 pairs[:, 0] + 1, pairs[:, 1] + 1])
        _write_rows(f, "%d %d %d %d\n", bonds)


def write_input_3d(path, data, spacing, steps, model=MODEL, skin=0.3):
    """The 3-D LAMMPS input: write_input's model without enforce2d, the velocity in R^3."""
    cutoff = 1.5 * spacing + skin + 1e-3
    v = VELOCITY_3D
    lines = [
        "# apfsim 3-D benchmark peer (scripts/bench_lammps.py --dimension 3); docs/performance.md",
        "units           lj",
        "dimension       3",
        "boundary        f f f",
        "atom_style      bond",
        "atom_modify     map array sort 0 0.0",
        "special_bonds   lj/coul 1.0 1.0 1.0",
        f"read_data       {data}",
        "bond_style      harmonic",
        f"bond_coeff      1 {float(model['stiffness'] * spacing * spacing)!r} {float(spacing)!r}",
        f"neighbor        {skin} bin",
        "neigh_modify    delay 0 every 1 check yes",
        f"comm_modify     cutoff {cutoff:.3f}",
        f"velocity        all set {v[0]} {v[1]} {v[2]}",
        "fix             integrate all nve",
        f"fix             friction all viscous {model['damping']}",
        f"fix             well all spring/self {model['gain']}",
        f"timestep        {model['dt']}",
        "thermo          0",
        "thermo_style    custom step pe ke",
        f"run             {steps}",
    ]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def run_per_rank(command, ranks, mpi_args=(), cwd=None):
    """mpiexec -n ranks, each rank under /usr/bin/time -f %M: (stdout, every rank's peak RSS
    in kB, largest first, the command shown)."""
    with tempfile.TemporaryDirectory(prefix="bench_lammps_rss_") as rss_dir:
        full = ["mpiexec", *mpi_args, "-n", str(ranks), "sh", "-c", PER_RANK, rss_dir] + command
        done = subprocess.run(full, capture_output=True, text=True, cwd=cwd, env={**os.environ, **MPI_ENV})
        rss = []
        for name in os.listdir(rss_dir):
            with open(os.path.join(rss_dir, name)) as f:
                rss.append(int(f.read().split()[-1]))
    if done.returncode != 0 or len(rss) != ranks:
        sys.exit(f"bench_lammps: {' '.join(full)} failed (exit {done.returncode}):\n"
                 f"{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    shown = ["mpiexec", *mpi_args, "-n", str(ranks), TIME, "-f", "%M"] + command
    return done.stdout, sorted(rss, reverse=True), " ".join(shown)


def lammps_lattice(workdir, lmp, ranks, size, steps, mpi_args=(), model=MODEL):
    """LAMMPS on the 3-D lattice: atom-steps/s of its loop, every rank's peak RSS."""
    cols, rows, layers = size
    tag = f"lattice_{cols}x{rows}x{layers}"
    data = os.path.join(workdir, f"{tag}.data")
    if not os.path.exists(data):
        margin = 5.0 + 2.0 * max(abs(v) for v in VELOCITY_3D) / max(model["damping"], 0.1)
        write_data_3d(data + ".tmp", lattice_positions(cols, rows, layers), lattice_edges(cols, rows, layers), 1.0,
                      margin)
        os.replace(data + ".tmp", data)
    script = os.path.join(workdir, f"in_{tag}_{steps}.lmp")
    write_input_3d(script, os.path.basename(data), 1.0, steps, model)
    stdout, rss, command = run_per_rank([lmp, "-in", os.path.basename(script), "-log", "none", "-nocite"], ranks,
                                        mpi_args, cwd=workdir)
    match = LOOP_RE.search(stdout)
    if not match:
        sys.exit(f"bench_lammps: no loop time in LAMMPS's output:\n{stdout[-2000:]}")
    loop, atoms, done_steps = float(match.group(1)), int(match.group(4)), int(match.group(3))
    bonds = re.search(r"(\d+) bonds", stdout)
    return {"program": "LAMMPS", "robots": atoms, "ranks": ranks, "steps": done_steps, "loop_s": loop,
            "rate": atoms * done_steps / loop if loop > 0 else float("nan"), "rss_kb": rss,
            "edges": int(bonds.group(1)) if bonds else None, "command": command}


def apfsim_lattice(apfsim, root, outdir, ranks, size, steps, mpi_args=(), model=MODEL):
    """apfsim on configs/3d/lattice_100k.cfg at the size and the MODEL's parameters:
    robot-stages/s (summary.json), every rank's peak RSS."""
    cols, rows, layers = size
    v = VELOCITY_3D
    sets = {"robots.cols": cols, "robots.rows": rows, "robots.layers": layers, "simulation.steps": steps,
            "simulation.t_end": repr(steps * model["dt"]), "control.gain": repr(model["gain"]),
            "control.damping": repr(model["damping"]), "formation.stiffness": repr(model["stiffness"]),
            "robots.velocity": f"[{v[0]!r}, {v[1]!r}, {v[2]!r}]", "simulation.output_format": '"none"'}
    command = [apfsim, "-q", os.path.join(root, "configs/3d/lattice_100k.cfg"), "--overwrite", "-o", outdir]
    command += [x for key, value in sets.items() for x in ("--set", f"{key}={value}")]
    _, rss, shown = run_per_rank(command, ranks, mpi_args)
    with open(os.path.join(outdir, "summary.json")) as f:
        summary = json.load(f)
    return {"program": "apfsim", "robots": summary["robots"], "ranks": ranks, "steps": summary["steps_done"],
            "loop_s": summary["wall_seconds"], "rate": summary["robot_stages_per_second"], "rss_kb": rss,
            "edges": summary["setup"]["edges"], "swarm": summary["setup"]["swarm"], "command": shown}


def main_3d(args):
    """--dimension 3: apfsim against LAMMPS on the 3-D spring lattice (module comment)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    apfsim = args.apfsim or os.path.join(root, "build/release/apfsim")
    sizes = [tuple(int(v) for v in s.split("x")) for s in ("6x6x6" if args.small else args.sizes).split(",")]
    repeat = 1 if args.small else args.repeat
    workdir = args.workdir or tempfile.mkdtemp(prefix="bench_lammps_3d_")
    os.makedirs(workdir, exist_ok=True)
    mpi_args = args.mpi_args.split()
    ranks = int(args.np or 2)  # one rank count
    records = []
    for size in sizes:
        n = size[0] * size[1] * size[2]
        steps = 20 if args.small and not args.steps else (args.steps or max(20, int(1e8 // n)))
        runs = {"apfsim": [], "LAMMPS": []}
        for _ in range(repeat):  # interleaved
            runs["apfsim"].append(apfsim_lattice(apfsim, root, os.path.join(workdir, "apfsim"), ranks, size, steps,
                                                 mpi_args))
            runs["LAMMPS"].append(lammps_lattice(workdir, args.lmp, ranks, size, steps, mpi_args))
        a, b = runs["apfsim"][0], runs["LAMMPS"][0]
        if a["robots"] != n or b["robots"] != n or a["edges"] != b["edges"] or a["steps"] != b["steps"]:
            sys.exit(f"bench_lammps: the two networks differ: apfsim {a['robots']} robots, {a['edges']} edges, "
                     f"{a['steps']} steps; LAMMPS {b['robots']} atoms, {b['edges']} bonds, {b['steps']} steps")
        record = {"size": list(size), "robots": n, "edges": a["edges"], "steps": steps, "ranks": ranks,
                  "apfsim_swarm": a["swarm"], "runs": runs}
        records.append(record)
        ra = statistics.median(r["rate"] for r in runs["apfsim"])
        rb = statistics.median(r["rate"] for r in runs["LAMMPS"])
        mem = {p: max(max(r["rss_kb"]) for r in runs[p]) / 1024.0 for p in runs}
        print(f"{size[0]}x{size[1]}x{size[2]} lattice: {n:,} robots/atoms, {a['edges']:,} bonds (6 axis "
              f"neighbours), {steps} steps, {ranks} ranks, apfsim swarm {a['swarm']}")
        print(f"  apfsim {ra / 1e6:10.3f} M robot-stages/s   LAMMPS {rb / 1e6:10.3f} M atom-steps/s   "
              f"ratio {ra / rb:.2f} (goal >= 1.5)")
        print(f"  peak RSS per rank (MB): apfsim "
              + " + ".join(f"{v / 1024:.0f}" for v in runs["apfsim"][0]["rss_kb"])
              + "   LAMMPS " + " + ".join(f"{v / 1024:.0f}" for v in runs["LAMMPS"][0]["rss_kb"])
              + f"   (largest: apfsim {mem['apfsim']:.0f}, LAMMPS {mem['LAMMPS']:.0f}; goal: apfsim below)")
        if args.small:
            print("  --small: a check that both sides run the same network, not a timing")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(records, f, indent=1)
    print(f"files in {workdir}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rows", type=int, default=100)
    parser.add_argument("--cols", type=int, default=None, help="default: --rows")
    parser.add_argument("--spacing", type=float, default=1.0)
    parser.add_argument("--edges", choices=["radius", "delaunay"], default="radius")
    parser.add_argument("--radius", type=float, default=1.5)
    parser.add_argument("--diagonal", choices=["ne", "nw"], default="ne")
    parser.add_argument("--edges-file", help="apfsim's DIR/edges.dat (overrides --edges)")
    parser.add_argument("--steps", type=int, default=0, help="default: 1e8 atom-steps / N, at least 20")
    parser.add_argument("--np", default=None, help="comma-separated process counts (default 1,2; 3-D: one, default 2)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--workdir", default=None, help="where data and input go (default: a temp dir)")
    parser.add_argument("--lmp", default="lmp")
    parser.add_argument("--mpi-args", default="", help="extra mpiexec options, e.g. '--bind-to none'")
    parser.add_argument("--write-only", action="store_true", help="write the files, run nothing")
    parser.add_argument("--dimension", type=int, choices=[2, 3], default=2,
                        help="3: apfsim against LAMMPS on the 3-D lattice (see above)")
    parser.add_argument("--sizes", default="46x46x48,100x100x100", help="3-D: COLSxROWSxLAYERS,...")
    parser.add_argument("--small", action="store_true", help="3-D: a 6x6x6 lattice, 20 steps, one run")
    parser.add_argument("--apfsim", default=None, help="3-D: apfsim (default: build/release/apfsim)")
    parser.add_argument("--json", default=None, help="3-D: every run here")
    args = parser.parse_args()
    if args.dimension == 3:
        main_3d(args)
        return
    cols = args.cols or args.rows
    n = args.rows * cols
    steps = args.steps or max(20, int(1e8 // n))
    workdir = args.workdir or tempfile.mkdtemp(prefix="bench_lammps_")
    script, n_bonds, written = prepare(workdir, args.rows, cols, args.spacing, args.edges, args.radius,
                                       args.diagonal, args.edges_file, steps)
    print(f"{args.rows} x {cols} grid, {n} atoms, {n_bonds} bonds ({n_bonds / n:.3f} per atom), "
          f"{steps} steps; files in {workdir} (data written in {written:.2f} s)")
    if args.write_only:
        print(script)
        return
    procs = [int(p) for p in (args.np or "1,2").split(",")]
    results = {p: [] for p in procs}
    for _ in range(args.repeat):
        for p in procs:
            results[p].append(run(script, p, args.lmp, mpi_args=args.mpi_args.split()))
    print(f"{'procs':>5} {'median Matom-steps/s':>21} {'min':>8} {'max':>8} {'setup s':>8} {'CPU %':>6}  loop s")
    for p in procs:
        rates = [r["atom_steps_per_s"] / 1e6 for r in results[p]]
        print(f"{p:5d} {statistics.median(rates):21.2f} {min(rates):8.2f} {max(rates):8.2f} "
              f"{statistics.median(r['setup_s'] for r in results[p]):8.2f} "
              f"{statistics.median(r['cpu_percent'] or 0 for r in results[p]):6.1f}  "
              + " ".join(f"{r['loop_s']:.3f}" for r in results[p]))
    print(f"command: {results[procs[-1]][0]['command']} (in {workdir})")


if __name__ == "__main__":
    main()
