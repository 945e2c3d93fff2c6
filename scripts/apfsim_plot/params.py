"""A run's parameters, read from its resolved configuration.

apfsim writes the resolved configuration (every key of its settings table, defaults
filled in) as DIR/run.cfg, as the `config` attribute of DIR/trajectory.h5, and prints it
for any config file with `apfsim --check CONFIG`. This module reads that text (libconf)
and knows no defaults of its own: a key missing from it is an error. A hand-written
config file is resolved by apfsim itself (`apfsim --check`), found as --apfsim, $APFSIM,
`apfsim` on PATH, or the build tree's build/release/apfsim.

Robots and edges may come from elsewhere than the configuration (a run of generated
robots lists them in DIR/robots.dat and DIR/edges.dat, an HDF5 run in /robots and
/formation): make_params() takes them as arguments then.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .cli import ApfsimError, one_line

NOT_RESOLVED = ("not a resolved configuration: give a run's run.cfg, or a config file "
                "with apfsim available to resolve it")


@dataclass
class Disc:
    center: np.ndarray   # (2,); a 3-D run's balls: (3,)
    radius: float


@dataclass
class Robots:
    """The robots of a run, in index order."""
    names: list[str]
    positions: np.ndarray            # (N, 2) at t_start
    velocities: np.ndarray           # (N, 2) at t_start
    masses: np.ndarray               # (N,)


@dataclass
class Params:
    """The parameters of one run that the plots need."""
    source: str                      # where they were read
    case: str                        # a short name for titles
    potential: str                   # "quadratic" or "navigation"
    target: np.ndarray               # (2,)
    kappa: float | None              # navigation only
    workspace: Disc | None           # None: unbounded
    obstacles: list[Disc]
    names: list[str]                 # robot names, in index order
    positions: np.ndarray            # (N, 2) initial positions
    velocities: np.ndarray           # (N, 2) initial velocities
    masses: np.ndarray               # (N,)
    edges: np.ndarray                # (E, 2) robot indices
    rest_lengths: np.ndarray         # (E,)
    t_start: float
    t_end: float
    law: str
    gradient: str
    coupling: str
    integrator: str
    body_radii: np.ndarray = field(default_factory=lambda: np.zeros(0))   # (N,); 0: a point
    contact: str = "ignore"          # simulation.contact: "stop", "count" or "ignore"
    dimension: int = 2               # simulation.dimension: 3 gives every vector above 3 components
    raw: dict = field(default_factory=dict, repr=False)   # the parsed configuration

    @property
    def n_robots(self) -> int:
        return len(self.names)

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    @property
    def has_bodies(self) -> bool:
        return bool(len(self.body_radii) and np.any(self.body_radii > 0))


# ---------------------------------------------------------------------------------------
# Reading the configuration text
# ---------------------------------------------------------------------------------------

def parse_config(text: str, source: str, includedir: str | None = None) -> dict:
    """Parse libconfig text with libconf; any problem is an ApfsimError naming source."""
    import io

    import libconf
    try:
        return libconf.load(io.StringIO(text), includedir=includedir)
    except Exception as exc:     # libconf raises several types on bad input
        msg = one_line(exc) or type(exc).__name__
        raise ApfsimError(f"{source}: not a valid libconfig file: {msg}") from None


def read_config(path) -> dict:
    """Parse a libconfig file (as it is, without resolving it)."""
    path = Path(path)
    if not path.exists():
        raise ApfsimError(f"{path}: no such file")
    if not path.is_file():
        raise ApfsimError(f"{path}: not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ApfsimError(f"{path}: not a text file (not a libconfig configuration)") from None
    except OSError as exc:
        raise ApfsimError(f"{path}: cannot read: {exc.strerror}") from None
    return parse_config(text, str(path), str(path.parent))


def find_apfsim(explicit=None) -> Path | None:
    """The apfsim program: explicit, $APFSIM, `apfsim` on PATH, or build/release/apfsim
    of the source tree this package lives in; None when there is none."""
    if explicit:
        p = Path(explicit)
        if not (p.is_file() and os.access(p, os.X_OK)):
            raise ApfsimError(f"{p}: not an executable apfsim program")
        return p
    env = os.environ.get("APFSIM")
    if env:
        p = Path(env)
        if not (p.is_file() and os.access(p, os.X_OK)):
            raise ApfsimError(f"APFSIM={env}: not an executable apfsim program")
        return p
    found = shutil.which("apfsim")
    if found:
        return Path(found)
    tree = Path(__file__).resolve().parents[2] / "build" / "release" / "apfsim"
    return tree if tree.is_file() and os.access(tree, os.X_OK) else None


def resolve_config(path, apfsim=None) -> dict:
    """A config file resolved by apfsim (`apfsim --check PATH`): every key present.
    Without an apfsim program the file is read as it is (a run.cfg has every key)."""
    path = Path(path)
    if not path.exists():
        raise ApfsimError(f"{path}: no such file")
    if not path.is_file():
        raise ApfsimError(f"{path}: not a file")
    program = find_apfsim(apfsim)
    if program is None:
        return read_config(path)
    try:
        done = subprocess.run([str(program), "--check", str(path)], capture_output=True,
                              text=True, timeout=300, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise ApfsimError(f"{program} --check {path} failed: {one_line(exc)}") from None
    if done.returncode != 0:
        msgs = [ln.removeprefix("apfsim: error: ").strip()
                for ln in done.stderr.splitlines() if ln.strip()]
        raise ApfsimError(f"{path}: apfsim --check refused it: "
                          + ("; ".join(msgs) or f"exit status {done.returncode}"))
    return parse_config(done.stdout, f"{path} (resolved by {program} --check)",
                        str(path.parent))


# ---------------------------------------------------------------------------------------
# From the parsed configuration to Params, without defaults
# ---------------------------------------------------------------------------------------

def _group(cfg, key, src):
    value = cfg.get(key) if hasattr(cfg, "get") else None
    if value is None:
        raise ApfsimError(f"{src}: no '{key}' group ({NOT_RESOLVED})")
    if not hasattr(value, "keys"):
        raise ApfsimError(f"{src}: '{key}' must be a group")
    return value


def _key(group, name, where, src):
    if name not in group:
        raise ApfsimError(f"{src}: {where}.{name} is missing ({NOT_RESOLVED})")
    return group[name]


def _vec2(value, name, src) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (2,):
        raise ApfsimError(f"{src}: {name} must be a pair of numbers, got {value!r}")
    return arr


def _vec(value, name, src, dimension: int = 2) -> np.ndarray:
    """A vector of the run's dimension: [x, y] (the plane's message), or [x, y, z] in 3-D."""
    if dimension == 2:
        return _vec2(value, name, src)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (3,):
        raise ApfsimError(f"{src}: {name} must be [x, y, z] (simulation.dimension = 3), "
                          f"got {value!r}")
    return arr


def dimension_of(cfg: dict, src: str) -> int:
    """simulation.dimension of a resolved configuration: 2 or 3; a run written before the
    key existed is 2-D."""
    sim = cfg.get("simulation", {}) if hasattr(cfg, "get") else {}
    dim = sim.get("dimension", 2) if hasattr(sim, "get") else 2
    if isinstance(dim, bool) or dim not in (2, 3):
        raise ApfsimError(f"{src}: simulation.dimension must be 2 or 3, got {dim!r}")
    return int(dim)


def _num(value, name, src) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ApfsimError(f"{src}: {name} must be a number, got {value!r}")
    return float(value)


def _disc(group, name, src, dimension: int = 2) -> Disc:
    if not hasattr(group, "keys"):
        raise ApfsimError(f"{src}: {name} must be a group with center and radius")
    radius = _num(_key(group, "radius", name, src), f"{name}.radius", src)
    if not radius > 0:
        raise ApfsimError(f"{src}: {name}.radius must be > 0, got {radius!r}")
    return Disc(_vec(_key(group, "center", name, src), f"{name}.center", src, dimension), radius)


def case_name(config_path: str | None, fallback: str | None = None) -> str:
    """A short name for titles: the config file's stem, or the fallback (a dir name)."""
    for cand in (config_path, fallback):
        if cand:
            stem = Path(str(cand).rstrip("/")).name
            if stem.endswith(".cfg"):
                stem = stem[:-4]
            if stem and stem not in ("run", "trajectory.h5"):
                return stem
    return "apfsim run"


def complete_edges(n: int) -> np.ndarray:
    """All pairs (i, j), i < j, in the order (0,1), (0,2), ..., (1,2), ..."""
    if n < 2:
        return np.zeros((0, 2), dtype=int)
    i, j = np.triu_indices(n, k=1)
    return np.stack([i, j], axis=1).astype(int)


def robots_from_config(cfg: dict, src: str) -> Robots:
    """The `robots` list of a resolved configuration (positions and velocities (N, 3) in
    a 3-D run)."""
    dim = dimension_of(cfg, src)
    robots = cfg.get("robots") if hasattr(cfg, "get") else None
    if robots is None:
        raise ApfsimError(f"{src}: no 'robots' list (not an apfsim configuration?)")
    if hasattr(robots, "keys"):
        raise ApfsimError(f"{src}: 'robots' is a group (generated robots): their list is "
                          f"in the run's robots.dat (or /robots of trajectory.h5)")
    if not isinstance(robots, (list, tuple)) or len(robots) == 0:
        raise ApfsimError(f"{src}: 'robots' must be a non-empty list of groups")
    names, pos, vel, mass = [], [], [], []
    for k, r in enumerate(robots):
        if not hasattr(r, "keys"):
            raise ApfsimError(f"{src}: robots[{k}] must be a group")
        where = f"robots[{k}]"
        name = _key(r, "name", where, src)
        if not isinstance(name, str) or not name:
            raise ApfsimError(f"{src}: {where}.name must be a non-empty string")
        names.append(name)
        pos.append(_vec(_key(r, "position", where, src), f"{where}.position", src, dim))
        vel.append(_vec(_key(r, "velocity", where, src), f"{where}.velocity", src, dim))
        mass.append(_num(_key(r, "mass", where, src), f"{where}.mass", src))
    if len(set(names)) != len(names):
        seen, dup = set(), set()
        for n in names:
            (dup if n in seen else seen).add(n)
        raise ApfsimError(f"{src}: duplicate robot names: {', '.join(sorted(dup))}")
    return Robots(names, np.array(pos, dtype=float).reshape(-1, dim),
                  np.array(vel, dtype=float).reshape(-1, dim), np.array(mass, dtype=float))


def formation_from_config(cfg: dict, robots: Robots, src: str):
    """(edges (E, 2), rest_lengths (E,)) from formation.edges and formation.rest_length
    of a resolved configuration ("complete" and "initial" are values, not defaults)."""
    frm = _group(cfg, "formation", src)
    names = robots.names
    edges_cfg = _key(frm, "edges", "formation", src)
    if isinstance(edges_cfg, str):
        if edges_cfg != "complete":
            raise ApfsimError(f"{src}: formation.edges must be \"complete\" or a list of "
                              f"name pairs, got {edges_cfg!r}")
        edges = complete_edges(len(names))
    elif hasattr(edges_cfg, "keys"):
        raise ApfsimError(f"{src}: formation.edges is a group (generated edges): their list "
                          f"is in the run's edges.dat (or /formation of trajectory.h5)")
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
                else:
                    raise ApfsimError(f"{src}: formation.edges[{k}]: unknown robot {end!r}")
            rows.append(ij)
        edges = np.array(rows, dtype=int).reshape(-1, 2)
    else:
        raise ApfsimError(f"{src}: formation.edges must be \"complete\" or a list of pairs")

    rest = _key(frm, "rest_length", "formation", src)
    if isinstance(rest, str):
        if rest != "initial":
            raise ApfsimError(f"{src}: formation.rest_length must be a number or "
                              f"\"initial\", got {rest!r}")
        p = robots.positions
        rest_lengths = (np.linalg.norm(p[edges[:, 0]] - p[edges[:, 1]], axis=1)
                        if len(edges) else np.zeros(0))
    else:
        rest_lengths = np.full(len(edges), _num(rest, "formation.rest_length", src))
    return edges, rest_lengths


def body_radii_from_config(cfg: dict, n: int, src: str) -> np.ndarray:
    """Each robot's body radius (N,): robots[i].body_radius of a list, robots.body_radius
    of a layout (every robot). A configuration without the key (a run written before
    bodies existed) has points: radius 0."""
    robots = cfg.get("robots") if hasattr(cfg, "get") else None
    if hasattr(robots, "keys"):
        r = robots.get("body_radius", 0.0)
        return np.full(n, _radius(r, "robots.body_radius", src))
    if isinstance(robots, (list, tuple)) and len(robots) == n:
        return np.array([_radius(g.get("body_radius", 0.0) if hasattr(g, "get") else 0.0,
                                 f"robots[{k}].body_radius", src)
                         for k, g in enumerate(robots)], dtype=float)
    return np.zeros(n)


def _radius(value, name, src) -> float:
    """A body radius: a finite number >= 0 (apfsim refuses others; an edited run.cfg)."""
    r = _num(value, name, src)
    if not (np.isfinite(r) and r >= 0):
        raise ApfsimError(f"{src}: {name} must be a finite number >= 0 (0: a point), got {r!r}")
    return r


def contact_mode(cfg: dict, radii: np.ndarray) -> str:
    """simulation.contact as the run applied it: "auto" is "stop" when some radius is
    > 0, else "ignore" (docs/model.md, "Bodies and contact")."""
    sim = cfg.get("simulation", {}) if hasattr(cfg, "get") else {}
    mode = str(sim.get("contact", "ignore")) if hasattr(sim, "get") else "ignore"
    if mode == "auto":
        mode = "stop" if len(radii) and np.any(radii > 0) else "ignore"
    return mode


def make_params(cfg: dict, source: str, case: str | None = None,
                robots: Robots | None = None, formation=None) -> Params:
    """Params from a resolved configuration; robots and formation (edges, rest_lengths)
    from the configuration unless given."""
    src = str(source)
    sim = _group(cfg, "simulation", src)
    pot = _group(cfg, "potential", src)
    ctl = _group(cfg, "control", src)

    ptype = _key(pot, "type", "potential", src)
    if ptype not in ("quadratic", "navigation"):
        raise ApfsimError(f"{src}: potential.type must be \"quadratic\" or \"navigation\", "
                          f"got {ptype!r}")
    dim = dimension_of(cfg, src)
    target = _vec(_key(pot, "target", "potential", src), "potential.target", src, dim)
    kappa = None
    if ptype == "navigation":
        kappa = _num(_key(pot, "kappa", "potential", src), "potential.kappa", src)
        if not kappa > 0:
            raise ApfsimError(f"{src}: potential.kappa must be > 0, got {kappa!r}")
    # The workspace and the obstacles bound free space for either potential (a run
    # stops when a robot leaves it); only the navigation function's phi depends on them.
    # No workspace group means an unbounded workspace (apfsim's schema).
    workspace = (_disc(pot["workspace"], "potential.workspace", src, dim)
                 if "workspace" in pot else None)
    obs = _key(pot, "obstacles", "potential", src)
    if not isinstance(obs, (list, tuple)):
        raise ApfsimError(f"{src}: potential.obstacles must be a list of groups")
    obstacles = [_disc(o, f"potential.obstacles[{k}]", src, dim) for k, o in enumerate(obs)]

    if robots is None:
        robots = robots_from_config(cfg, src)
    if robots.positions.shape[1:] != (dim,):
        raise ApfsimError(f"{src}: simulation.dimension = {dim}, but the robots' positions have "
                          f"{robots.positions.shape[1]} components (files of another run?)")
    edges, rest_lengths = formation if formation is not None else \
        formation_from_config(cfg, robots, src)

    def text(group, key, where):
        return str(_key(group, key, where, src))

    t_start = _num(_key(sim, "t_start", "simulation", src), "simulation.t_start", src)
    t_end = _num(_key(sim, "t_end", "simulation", src), "simulation.t_end", src)
    return Params(
        source=src, case=case or case_name(src), potential=ptype, target=target,
        kappa=kappa, workspace=workspace, obstacles=obstacles, names=list(robots.names),
        positions=robots.positions, velocities=robots.velocities, masses=robots.masses,
        edges=np.asarray(edges, dtype=int).reshape(-1, 2),
        rest_lengths=np.asarray(rest_lengths, dtype=float), t_start=t_start, t_end=t_end,
        law=text(ctl, "law", "control"), gradient=text(pot, "gradient", "potential"),
        coupling=text(sim, "coupling", "simulation"),
        integrator=text(sim, "integrator", "simulation"),
        body_radii=(radii := body_radii_from_config(cfg, len(robots.names), src)),
        contact=contact_mode(cfg, radii), dimension=dim, raw=cfg)


def load_params(path, case: str | None = None, apfsim=None) -> Params:
    """Params of any apfsim config file, resolved by apfsim (see resolve_config)."""
    return make_params(resolve_config(path, apfsim), str(path), case)
