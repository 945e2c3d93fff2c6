"""Shared reading code for apfsim's plotting scripts.

Owns: reading an apfsim output directory (the Robot<name>.dat files and run.cfg, see
docs/output.md), resolving the run's parameters (docs/model.md), the formation's edges
and rest lengths, a numpy evaluation of the potential phi and of obstacle clearance, and
the few helpers every CLI shares (one error type printed as one line, output formats,
colours). Units are the run's own (free units, see docs/model.md).

No script parses an apfsim file by hand: they all go through read_run() / load_params().
"""

from __future__ import annotations

import math
import os
import re
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

DATA_COLUMNS = ("t", "x", "vx", "y", "vy")
IMAGE_FORMATS = (".png", ".pdf", ".svg")

# Colour-blind-safe qualitative palette (Okabe & Ito 2008); more robots than colours
# fall back to samples of the perceptually uniform, colour-blind-safe 'viridis' map.
OKABE_ITO = ("#0072B2", "#D55E00", "#009E73", "#CC79A7",
             "#E69F00", "#56B4E9", "#000000", "#F0E442")


class ApfsimError(Exception):
    """Anything wrong with the inputs; the CLIs print the message as one line, exit 1."""


# ---------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------

@dataclass
class Disc:
    center: np.ndarray   # (2,)
    radius: float


@dataclass
class Params:
    """The parameters of one run that the plots need, defaults filled in."""
    source: str                      # path of the config file read
    case: str                        # a short name for titles
    potential: str                   # "quadratic" or "navigation"
    target: np.ndarray               # (2,)
    kappa: float | None              # navigation only
    workspace: Disc | None           # None when not given
    obstacles: list[Disc]
    names: list[str]                 # robot names, in the order of `robots`
    positions: np.ndarray            # (N, 2) initial positions
    velocities: np.ndarray           # (N, 2) initial velocities
    masses: np.ndarray               # (N,)
    edges: np.ndarray                # (E, 2) robot indices, i < j for "complete"
    rest_lengths: np.ndarray         # (E,)
    t_start: float
    t_end: float
    law: str = "gradient"
    gradient: str = "analytic"
    coupling: str = "stage"
    integrator: str = "rk4"
    raw: dict = field(default_factory=dict, repr=False)   # the parsed config itself

    @property
    def n_robots(self) -> int:
        return len(self.names)

    @property
    def n_edges(self) -> int:
        return len(self.edges)


def read_config(path) -> dict:
    """Parse a libconfig file with libconf; any problem is an ApfsimError."""
    path = Path(path)
    try:
        import libconf
    except ImportError as exc:   # pragma: no cover - the venv has it
        raise ApfsimError("the Python package 'libconf' is missing "
                          "(install scripts/requirements.txt)") from exc
    if not path.exists():
        raise ApfsimError(f"{path}: no such file")
    if not path.is_file():
        raise ApfsimError(f"{path}: not a file")
    try:
        with open(path, encoding="utf-8") as fh:
            return libconf.load(fh, includedir=str(path.parent))
    except UnicodeDecodeError:
        raise ApfsimError(f"{path}: not a text file (not a libconfig configuration)") from None
    except Exception as exc:     # libconf raises several types on bad input
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise ApfsimError(f"{path}: not a valid libconfig file: {msg}") from None


def _get(section, key, default=None, where=""):
    if section is None:
        return default
    try:
        return section[key] if key in section else default
    except TypeError:
        raise ApfsimError(f"{where}: expected a group") from None


def _vec2(value, name, src) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (2,):
        raise ApfsimError(f"{src}: {name} must be a pair of numbers, got {value!r}")
    return arr


def _num(value, name, src) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ApfsimError(f"{src}: {name} must be a number, got {value!r}")
    return float(value)


def _disc(group, name, src, default_center: bool = False) -> Disc:
    if group is None or not hasattr(group, "keys"):
        raise ApfsimError(f"{src}: {name} must be a group with center and radius")
    if "radius" not in group:
        raise ApfsimError(f"{src}: {name}.radius is missing")
    radius = _num(group["radius"], f"{name}.radius", src)
    if not radius > 0:
        raise ApfsimError(f"{src}: {name}.radius must be > 0, got {radius!r}")
    if "center" not in group and not default_center:
        raise ApfsimError(f"{src}: {name}.center is missing")
    center = group["center"] if "center" in group else [0.0, 0.0]
    return Disc(_vec2(center, f"{name}.center", src), radius)


def case_name(config_path: str | None, fallback: str | None = None) -> str:
    """A short name for titles: the config file's stem, or the fallback (a dir name)."""
    for cand in (config_path, fallback):
        if cand:
            stem = Path(str(cand).rstrip("/")).name
            if stem.endswith(".cfg"):
                stem = stem[:-4]
            if stem and stem != "run":
                return stem
    return "apfsim run"


def complete_edges(n: int) -> np.ndarray:
    """All pairs (i, j), i < j, in the order (0,1), (0,2), ..., (1,2), ..."""
    if n < 2:
        return np.zeros((0, 2), dtype=int)
    i, j = np.triu_indices(n, k=1)
    return np.stack([i, j], axis=1).astype(int)


def resolve_params(cfg: dict, source: str = "config", case: str | None = None) -> Params:
    """Resolve a parsed config into Params, with docs/model.md's defaults where absent.

    run.cfg (apfsim's resolved configuration) has every key; a hand-written config may
    leave out the ones with defaults (apfsim's settings table, src/settings.c): target
    (0, 0), kappa 2, workspace center (0, 0), no workspace, no obstacles, mass 1,
    velocity 0, gradient "analytic", law "gradient", coupling "stage", integrator "rk4",
    formation.edges "complete", formation.rest_length "initial", t_start 0.
    """
    src = str(source)
    sim = _get(cfg, "simulation", {}, src)
    pot = _get(cfg, "potential", None, src)
    ctl = _get(cfg, "control", {}, src)
    frm = _get(cfg, "formation", {}, src)
    robots = _get(cfg, "robots", None, src)
    if pot is None:
        raise ApfsimError(f"{src}: no 'potential' group (not an apfsim configuration?)")
    if robots is None:
        raise ApfsimError(f"{src}: no 'robots' list (not an apfsim configuration?)")
    if not isinstance(robots, (list, tuple)) or len(robots) == 0:
        raise ApfsimError(f"{src}: 'robots' must be a non-empty list of groups")

    ptype = _get(pot, "type", None, src)
    if ptype not in ("quadratic", "navigation"):
        raise ApfsimError(f"{src}: potential.type must be \"quadratic\" or \"navigation\", "
                          f"got {ptype!r}")
    target = _vec2(_get(pot, "target", [0.0, 0.0], src), "potential.target", src)

    kappa = None
    if ptype == "navigation":
        kappa = _num(_get(pot, "kappa", 2.0, src), "potential.kappa", src)
        if not kappa > 0:
            raise ApfsimError(f"{src}: potential.kappa must be > 0, got {kappa!r}")
    # The workspace and the obstacles bound free space for either potential (a run
    # stops when a robot leaves it); only the navigation function's phi depends on them.
    workspace = None
    ws = _get(pot, "workspace", None, src)
    if ws is not None:
        workspace = _disc(ws, "potential.workspace", src, default_center=True)
    obs = _get(pot, "obstacles", (), src)
    if not isinstance(obs, (list, tuple)):
        raise ApfsimError(f"{src}: potential.obstacles must be a list of groups")
    obstacles = [_disc(o, f"potential.obstacles[{k}]", src) for k, o in enumerate(obs)]

    names, pos, vel, mass = [], [], [], []
    for k, r in enumerate(robots):
        if not hasattr(r, "keys"):
            raise ApfsimError(f"{src}: robots[{k}] must be a group")
        name = r["name"] if "name" in r else None
        if not isinstance(name, str) or not name:
            raise ApfsimError(f"{src}: robots[{k}].name must be a non-empty string")
        if "position" not in r:
            raise ApfsimError(f"{src}: robots[{k}] ({name}) has no position")
        names.append(name)
        pos.append(_vec2(r["position"], f"robots[{k}].position", src))
        vel.append(_vec2(r["velocity"], f"robots[{k}].velocity", src)
                   if "velocity" in r else np.zeros(2))
        mass.append(_num(r["mass"], f"robots[{k}].mass", src) if "mass" in r else 1.0)
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ApfsimError(f"{src}: duplicate robot names: {', '.join(dup)}")
    positions = np.array(pos, dtype=float).reshape(-1, 2)

    edges_cfg = _get(frm, "edges", "complete", src)
    if isinstance(edges_cfg, str):
        if edges_cfg != "complete":
            raise ApfsimError(f"{src}: formation.edges must be \"complete\" or a list of "
                              f"name pairs, got {edges_cfg!r}")
        edges = complete_edges(len(names))
    elif isinstance(edges_cfg, (list, tuple)):
        index = {n: i for i, n in enumerate(names)}
        rows = []
        for k, pair in enumerate(edges_cfg):
            if not isinstance(pair, (list, tuple)) or len(pair) != 2:
                raise ApfsimError(f"{src}: formation.edges[{k}] must be a pair of robot "
                                  f"names, got {pair!r}")
            ij = []
            for end in pair:
                if isinstance(end, str) and end in index:
                    ij.append(index[end])
                elif isinstance(end, int) and not isinstance(end, bool) \
                        and 0 <= end < len(names):
                    ij.append(int(end))
                else:
                    raise ApfsimError(f"{src}: formation.edges[{k}]: unknown robot {end!r}")
            rows.append(ij)
        edges = np.array(rows, dtype=int).reshape(-1, 2)
    else:
        raise ApfsimError(f"{src}: formation.edges must be \"complete\" or a list of pairs")

    rest = _get(frm, "rest_length", "initial", src)
    initial = (np.linalg.norm(positions[edges[:, 0]] - positions[edges[:, 1]], axis=1)
               if len(edges) else np.zeros(0))
    if isinstance(rest, str):
        if rest != "initial":
            raise ApfsimError(f"{src}: formation.rest_length must be a number or "
                              f"\"initial\", got {rest!r}")
        rest_lengths = initial
    elif isinstance(rest, (list, tuple)):
        rest_lengths = np.array([_num(v, "formation.rest_length", src) for v in rest])
        if len(rest_lengths) != len(edges):
            raise ApfsimError(f"{src}: formation.rest_length has {len(rest_lengths)} "
                              f"values for {len(edges)} edges")
    else:
        rest_lengths = np.full(len(edges), _num(rest, "formation.rest_length", src))

    t_start = _num(_get(sim, "t_start", 0.0, src), "simulation.t_start", src)
    t_end = _num(_get(sim, "t_end", t_start, src), "simulation.t_end", src)

    return Params(
        source=src, case=case or case_name(src), potential=ptype, target=target,
        kappa=kappa, workspace=workspace, obstacles=obstacles, names=names,
        positions=positions, velocities=np.array(vel, dtype=float).reshape(-1, 2),
        masses=np.array(mass, dtype=float), edges=edges, rest_lengths=rest_lengths,
        t_start=t_start, t_end=t_end,
        law=str(_get(ctl, "law", "gradient", src)),
        gradient=str(_get(pot, "gradient", "analytic", src)),
        coupling=str(_get(sim, "coupling", "stage", src)),
        integrator=str(_get(sim, "integrator", "rk4", src)),
        raw=cfg)


def load_params(path, case: str | None = None) -> Params:
    """Read and resolve one config file (a run's run.cfg or any apfsim config)."""
    return resolve_params(read_config(path), str(path), case)


# ---------------------------------------------------------------------------------------
# Data files
# ---------------------------------------------------------------------------------------

@dataclass
class RobotFile:
    path: Path
    name: str
    index: int | None                # from the header's "robot:" line
    count: int | None
    version: str
    config: str | None               # the header's "config:" line
    data: np.ndarray                 # (rows, 5): t x vx y vy


_ROBOT_LINE = re.compile(r"^(?P<name>.*) \(index (?P<index>\d+) of (?P<count>\d+)\)$")


def read_robot_file(path) -> RobotFile:
    """Read one Robot<name>.dat file, checking its header and the shape of its rows."""
    path = Path(path)
    fname = path.name
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ApfsimError(f"{path}: cannot read: {exc.strerror}") from None
    if not raw:
        raise ApfsimError(f"{fname}: empty file (no header, no data)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ApfsimError(f"{fname}: not an apfsim data file (binary content)") from None
    lines = text.split("\n")
    first = lines[0].strip()
    m = re.match(r"^#\s*apfsim\s+(\S+)\s*$", first)
    if not m:
        shown = first if len(first) <= 40 else first[:37] + "..."
        raise ApfsimError(f"{fname}: not an apfsim data file (first line {shown!r}, "
                          f"expected '# apfsim <version>')")
    version = m.group(1)

    header = {}
    n_header = 0
    for line in lines:
        if not line.startswith("#"):
            break
        n_header += 1
        key, sep, value = line[1:].strip().partition(":")
        if sep:
            header[key.strip()] = value.strip()
    columns = tuple(header.get("columns", "").split())
    if columns != DATA_COLUMNS:
        raise ApfsimError(f"{fname}: columns are {' '.join(columns) or '(none)'!r}, "
                          f"expected {' '.join(DATA_COLUMNS)!r} (a file of another format)")
    name = fname[len("Robot"):-len(".dat")]
    index = count = None
    if "robot" in header:
        rm = _ROBOT_LINE.match(header["robot"])
        if not rm:
            raise ApfsimError(f"{fname}: malformed header line 'robot: {header['robot']}'")
        if rm.group("name") != name:
            raise ApfsimError(f"{fname}: header names robot {rm.group('name')!r}, "
                              f"the file name says {name!r}")
        index, count = int(rm.group("index")), int(rm.group("count"))

    body = lines[n_header:]
    if body and body[-1] == "":
        body = body[:-1]
    elif body:
        raise ApfsimError(f"{fname}: truncated file (line {n_header + len(body)} "
                          f"is incomplete: no end of line)")
    if not body:
        raise ApfsimError(f"{fname}: no data rows after the header")
    ncol = len(DATA_COLUMNS)
    body_text = "\n".join(body) + "\n"
    # Fast path for apfsim's own layout (ncol numbers separated by single spaces on
    # each line), vectorized for large runs; anything else is checked line by line.
    chars = np.frombuffer(body_text.encode("utf-8"), dtype=np.uint8)
    starts = np.concatenate(([0], np.flatnonzero(chars == 10)[:-1] + 1))
    spaces = np.add.reduceat(chars == 32, starts, dtype=np.int64)
    data = None
    if bool(np.all(spaces == ncol - 1)) and chars[0] != 32:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                values = np.fromstring(body_text, dtype=float, sep=" ")
            except (ValueError, DeprecationWarning):
                values = None
        if values is not None and values.size == ncol * len(body):
            data = values.reshape(-1, ncol)
    if data is None:
        for k, line in enumerate(body):
            fields = line.split()
            if len(fields) != ncol or line.startswith("#"):
                what = "a comment" if line.startswith("#") else f"{len(fields)} fields"
                raise ApfsimError(f"{fname}: line {n_header + k + 1} has {what}, expected "
                                  f"{ncol} numbers (truncated or ragged file)")
            try:
                [float(v) for v in fields]
            except ValueError:
                raise ApfsimError(f"{fname}: line {n_header + k + 1} is not numeric: "
                                  f"{line[:40]!r}") from None
        data = np.array(body_text.split(), dtype=float).reshape(-1, ncol)
    t = data[:, 0]
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        k = int(np.argmax(~(np.diff(t) > 0))) + 1
        raise ApfsimError(f"{fname}: time does not increase at line {n_header + k + 1}")
    return RobotFile(path=path, name=name, index=index, count=count, version=version,
                     config=header.get("config"), data=data)


@dataclass
class Run:
    """One output directory: robots in the order of `robots` in run.cfg."""
    path: Path
    params: Params
    robots: list[RobotFile]
    t: np.ndarray                    # (T,) common output times
    q: np.ndarray                    # (T, N, 2) positions x, y
    v: np.ndarray                    # (T, N, 2) velocities vx, vy

    @property
    def names(self) -> list[str]:
        return self.params.names

    @property
    def case(self) -> str:
        return self.params.case

    @property
    def stopped_early(self) -> bool:
        """True when the last row is before t_end (the run stopped on an error)."""
        return bool(self.t[-1] < self.params.t_end
                    and not math.isclose(self.t[-1], self.params.t_end,
                                         rel_tol=1e-12, abs_tol=1e-12))


def read_run(outdir) -> Run:
    """Read an apfsim output directory: every Robot*.dat and run.cfg."""
    outdir = Path(outdir)
    if not outdir.exists():
        raise ApfsimError(f"{outdir}: no such directory")
    if not outdir.is_dir():
        raise ApfsimError(f"{outdir}: not a directory (expected an apfsim output directory)")
    files = sorted(p for p in outdir.glob("Robot*.dat") if p.is_file())
    if not files:
        raise ApfsimError(f"{outdir}: no Robot*.dat data files (not an apfsim output "
                          f"directory, or the run wrote nothing)")
    cfg_path = outdir / "run.cfg"
    if not cfg_path.is_file():
        raise ApfsimError(f"{outdir}: no run.cfg beside the data files (the resolved "
                          f"configuration apfsim writes)")
    by_name = {p.name[len("Robot"):-len(".dat")]: p for p in files}
    first = read_robot_file(files[0])
    case = case_name(first.config, str(outdir.resolve()))
    params = load_params(cfg_path, case)

    missing = [n for n in params.names if n not in by_name]
    if missing:
        raise ApfsimError(f"{outdir}: robot {missing[0]} of run.cfg has no file "
                          f"Robot{missing[0]}.dat" + (f" (and {len(missing) - 1} more)"
                                                      if len(missing) > 1 else ""))
    extra = sorted(set(by_name) - set(params.names))
    if extra:
        raise ApfsimError(f"{outdir}: Robot{extra[0]}.dat: robot {extra[0]} is not in "
                          f"run.cfg (files of another run?)")

    robots = []
    n = params.n_robots
    for i, name in enumerate(params.names):
        rf = first if by_name[name] == files[0] else read_robot_file(by_name[name])
        if rf.index is not None and (rf.index != i or rf.count != n):
            raise ApfsimError(f"Robot{name}.dat: header says index {rf.index} of "
                              f"{rf.count}, run.cfg has it at index {i} of {n}")
        robots.append(rf)

    rows = min(len(r.data) for r in robots)
    t = robots[0].data[:rows, 0]
    for r in robots[1:]:
        if not np.array_equal(r.data[:rows, 0], t):
            k = int(np.argmax(r.data[:rows, 0] != t))
            raise ApfsimError(f"Robot{r.name}.dat: output times differ from "
                              f"Robot{robots[0].name}.dat at row {k + 1}")
    data = np.stack([r.data[:rows] for r in robots], axis=1)      # (T, N, 5)
    q = data[:, :, [1, 3]]
    v = data[:, :, [2, 4]]
    return Run(path=outdir, params=params, robots=robots, t=t.copy(),
               q=np.ascontiguousarray(q), v=np.ascontiguousarray(v))


def load_params_or_run(path) -> tuple[Params, Run | None]:
    """A config file, or an output directory (its run.cfg, and its data when present)."""
    path = Path(path)
    if path.is_dir():
        if any(path.glob("Robot*.dat")):
            run = read_run(path)
            return run.params, run
        if (path / "run.cfg").is_file():
            return load_params(path / "run.cfg", case_name(None, str(path.resolve()))), None
        raise ApfsimError(f"{path}: neither Robot*.dat files nor run.cfg (not an apfsim "
                          f"output directory)")
    return load_params(path), None


# ---------------------------------------------------------------------------------------
# The model: potential, free space, clearance, formation
# ---------------------------------------------------------------------------------------

def _betas(params: Params, x, y):
    """[beta_0 (workspace, when given), beta_1..beta_M] as arrays like x."""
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
    for b in _betas(params, x, y):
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
        for b in _betas(params, x, y):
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
    r = q[..., edges[:, 0], :] - q[..., edges[:, 1], :]
    return np.sqrt(r[..., 0] * r[..., 0] + r[..., 1] * r[..., 1])


def edge_errors(run: Run) -> np.ndarray:
    """Each edge's formation error |r_ij| - d_ij over time: (T, E)."""
    return edge_lengths(run.q, run.params.edges) - run.params.rest_lengths


def target_distance(run: Run) -> np.ndarray:
    """Each robot's distance to the target over time: (T, N)."""
    d = run.q - run.params.target
    return np.hypot(d[..., 0], d[..., 1])


def plot_extent(params: Params, points: np.ndarray | None = None, grow: float = 0.15):
    """(xmin, xmax, ymin, ymax) for the plots.

    Navigation function with a workspace: the workspace disc's box, a little margin. The
    quadratic potential, or no workspace: the
    bounding box of the given points (trajectories or initial positions), the target and
    any obstacles, grown by `grow` of its size.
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
# CLI helpers
# ---------------------------------------------------------------------------------------

def robot_colors(n: int) -> list:
    """n colour-blind-safe colours, one per robot."""
    if n <= len(OKABE_ITO):
        return list(OKABE_ITO[:n])
    import matplotlib
    cmap = matplotlib.colormaps["viridis"]
    return [cmap(v) for v in np.linspace(0.0, 0.95, n)]


def check_output(path, allowed=IMAGE_FORMATS) -> Path:
    """The output file's path, after checking its extension picks a known format."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in allowed:
        raise ApfsimError(f"{path}: unknown output format {ext or '(no extension)'!r}; "
                          f"use one of {', '.join(allowed)}")
    if path.parent and not path.parent.exists():
        raise ApfsimError(f"{path}: directory {path.parent} does not exist")
    return path


def setup_matplotlib():
    """Headless backend unless the user chose one."""
    if not os.environ.get("MPLBACKEND"):
        import matplotlib
        matplotlib.use("Agg")


def run_cli(main, argv=None) -> int:
    """Run a script's main(argv); an ApfsimError is one line on stderr and exit 1."""
    prog = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "apfsim"
    try:
        main(argv)
    except ApfsimError as exc:
        print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    except BrokenPipeError:      # pragma: no cover
        return 1
    except OSError as exc:       # e.g. the output file cannot be written
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"{prog}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    return 0
