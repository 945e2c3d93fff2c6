"""The one reader of apfsim runs, for both output formats (docs/output.md).

- text: DIR/Robot<name>.dat per robot (rows t x vx y vy; a 3-D run's t x vx y vy z vz) and
  DIR/run.cfg; the robots and
  edges from DIR/robots.dat and DIR/edges.dat when the run has them (generated robots),
  else from run.cfg. A file whose last line is cut (an interrupted run) is read up to its
  last complete row, with a warning.
- hdf5: DIR/trajectory.h5 (or the file itself): /time (T), /state (T, N, 4) with columns
  x vx y vy (a 3-D run: (T, N, 6), x vx y vy z vz), /robots/name, /robots/mass, /formation/edges (E, 2), /formation/rest_length,
  and the resolved configuration as the root attribute `config`. /state is read lazily,
  a selection of rows and robots at a time, so that a run far larger than memory plots.

- diagnostics: DIR/diagnostics.dat (the energy budget, one row per output row; columns
  by name, the documented ones first) with the control law from DIR/run.cfg:
  read_diagnostics().

open_run() returns a Run whose states are read through Run.states() / positions() /
velocities() / iter_rows(); Run.q and Run.v read everything (small runs, tests).
Run.dimension is 2 or 3 (simulation.dimension): positions and velocities have that many
components, x, y (, z).
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np

from .cli import ApfsimError, one_line, warn
from .params import (Params, Robots, case_name, load_params, make_params, parse_config,
                     read_config)

DATA_COLUMNS = ("t", "x", "vx", "y", "vy")
# a unicycle run's Robot*.dat (docs/output.md): the heading last; its states hold the heading
# in the vx column (as HDF5's /state does) and 0 in vy
UNICYCLE_DATA_COLUMNS = DATA_COLUMNS + ("heading",)
STATE_COLUMNS = ("x", "vx", "y", "vy")
# a 3-D run (docs/model.md, "3-D"): the plane's columns, then z and vz
SPACE_DATA_COLUMNS = DATA_COLUMNS + ("z", "vz")
SPACE_STATE_COLUMNS = STATE_COLUMNS + ("z", "vz")
UNICYCLE_STATE_COLUMNS = ("x", "heading", "y", "unused")
HDF5_NAME = "trajectory.h5"
DIAGNOSTICS_NAME = "diagnostics.dat"
DIAGNOSTICS_COLUMNS = ("t", "E", "dissipation", "dissipated", "max_edge_error",
                       "min_obstacle_clearance", "min_workspace_clearance", "centroid_distance",
                       "input_power", "input_work", "budget_residual")
HDF5_SUFFIXES = (".h5", ".hdf5")
BLOCK_ELEMENTS = 2_000_000      # doubles of /state read at once (16 MB)


# ---------------------------------------------------------------------------------------
# Text format
# ---------------------------------------------------------------------------------------

_ROBOT_LINE = re.compile(r"^(?P<name>.*) \(index (?P<index>\d+) of (?P<count>\d+)\)$")


class RobotFile:
    """One Robot<name>.dat file: its header and its rows (rows, 5): t x vx y vy."""

    def __init__(self, path, name, index, count, version, config, data, cut, cut_at=None):
        self.path, self.name, self.index, self.count = path, name, index, count
        self.version, self.config, self.data = version, config, data
        self.cut = cut                   # line number of a dropped partial line, or None
        self.cut_at = cut_at             # the file's length in bytes when cut, or None


def _parse_rows(body: list[str], fname: str, n_header: int, ncol: int) -> np.ndarray:
    body_text = "\n".join(body) + "\n"
    # Fast path for apfsim's own layout (ncol numbers separated by single spaces on
    # each line), vectorized for large runs; anything else is checked line by line.
    chars = np.frombuffer(body_text.encode("utf-8"), dtype=np.uint8)
    starts = np.concatenate(([0], np.flatnonzero(chars == 10)[:-1] + 1))
    spaces = np.add.reduceat(chars == 32, starts, dtype=np.int64)
    if bool(np.all(spaces == ncol - 1)) and chars[0] != 32:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                values = np.fromstring(body_text, dtype=float, sep=" ")
            except (ValueError, DeprecationWarning):
                values = None
        if values is not None and values.size == ncol * len(body):
            return values.reshape(-1, ncol)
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
    return np.array(body_text.split(), dtype=float).reshape(-1, ncol)


def _read_data_file(path, columns: tuple, extra: bool = False):
    """The parts of one of apfsim's data files (a Robot<name>.dat file, diagnostics.dat):
    a first line "# apfsim VERSION", "# key: value" header lines, one of them "columns:"
    naming exactly `columns` (with extra, `columns` then any more), then rows of numbers.
    Returns (version, header dict, column names, data (rows, columns), cut, complete
    rows): cut is the line number of a last line without its end of line (a run stopped
    while writing it), dropped, else None. Times (column 0) must increase."""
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
    names = tuple(header.get("columns", "").split())
    if (names[:len(columns)] if extra else names) != tuple(columns):
        raise ApfsimError(f"{fname}: columns are {' '.join(names) or '(none)'!r}, "
                          f"expected {' '.join(columns)!r} (a file of another format)")

    body = lines[n_header:]
    cut = None
    if body and body[-1] == "":
        body = body[:-1]
    elif body:
        body.pop()
        cut = n_header + len(body) + 1
    if not body:
        raise ApfsimError(f"{fname}: no {'complete ' if cut else ''}data rows after the header")
    data = _parse_rows(body, fname, n_header, len(names))
    t = data[:, 0]
    if len(t) > 1 and not np.all(np.diff(t) > 0):
        k = int(np.argmax(~(np.diff(t) > 0))) + 1
        raise ApfsimError(f"{fname}: time does not increase at line {n_header + k + 1}")
    return version, header, names, data, cut, len(body)


def _cut_warning(fname: str, cut: int, rows: int, cut_at: int):
    warn(f"{fname}: line {cut} is incomplete (cut at byte {cut_at}, no end of line: the run "
         f"stopped while writing it): dropped it, kept the {rows} complete rows")


def read_robot_file(path, warn_cut: bool = True) -> RobotFile:
    """Read one Robot<name>.dat file, checking its header and the shape of its rows.
    A last line without its end of line (a run stopped while writing it) is dropped
    (RobotFile.cut is its line number), with a warning when warn_cut; every other line
    must be a complete row."""
    path = Path(path)
    fname = path.name
    version, header, names, data, cut, rows = _read_data_file(path, DATA_COLUMNS, extra=True)
    if names not in (DATA_COLUMNS, UNICYCLE_DATA_COLUMNS, SPACE_DATA_COLUMNS):
        raise ApfsimError(f"{fname}: columns are {' '.join(names)!r}, expected "
                          f"{' '.join(DATA_COLUMNS)!r} (a file of another format)")
    if names == UNICYCLE_DATA_COLUMNS:  # x heading y 0: the HDF5 layout of a unicycle's state
        data = np.column_stack([data[:, 0], data[:, 1], data[:, 5], data[:, 3], data[:, 4]])
    cut_at = path.stat().st_size if cut else None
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
    if cut and warn_cut:
        _cut_warning(fname, cut, rows, cut_at)
    rf = RobotFile(path, name, index, count, version, header.get("config"), data, cut, cut_at)
    rf.unicycle = names == UNICYCLE_DATA_COLUMNS
    rf.dimension = 3 if names == SPACE_DATA_COLUMNS else 2
    return rf


class Diagnostics:
    """DIR/diagnostics.dat (docs/output.md): the energy budget and the run's health, one
    row per output row. Diagnostics.columns maps each column's name to its values; law
    is the control law of run.cfg beside it ("normalized" or "gradient")."""

    def __init__(self, path, version, config, columns, law, cut):
        self.path, self.version, self.config = path, version, config
        self.columns, self.law, self.cut = columns, law, cut

    def __getitem__(self, name) -> np.ndarray:
        return self.columns[name]

    @property
    def n_rows(self) -> int:
        return len(self.columns["t"])


def read_diagnostics(path) -> Diagnostics:
    """An output directory's diagnostics.dat (or that file), with the control law from
    the run.cfg beside it. A last line cut by an interrupted run is dropped, with a
    warning, as in the robot files."""
    path = Path(path)
    if not path.exists():
        raise ApfsimError(f"{path}: no such file or directory")
    file = path / DIAGNOSTICS_NAME if path.is_dir() else path
    if not file.is_file() and path.is_dir() and (path / "run.cfg").is_file():
        run_cfg = read_config(path / "run.cfg")
        simulation = run_cfg.get("simulation") if isinstance(run_cfg.get("simulation"), dict) else {}
        if simulation.get("diagnostics") is False:
            raise ApfsimError(f"{path}: no {DIAGNOSTICS_NAME}: the run had simulation.diagnostics "
                              f"= false (set it true for the energy budget)")
    if not file.is_file():
        raise ApfsimError(f"{path}: no {DIAGNOSTICS_NAME} (apfsim writes it into every "
                          f"output directory)")
    version, header, names, data, cut, rows = _read_data_file(file, DIAGNOSTICS_COLUMNS,
                                                              extra=True)
    if cut:
        _cut_warning(file.name, cut, rows, file.stat().st_size)
    cfg_path = file.parent / "run.cfg"
    if not cfg_path.is_file():
        raise ApfsimError(f"{file.parent}: no run.cfg beside {file.name} (its control.law "
                          f"says what the budget holds)")
    cfg = read_config(cfg_path)
    law = cfg.get("control", {}).get("law") if isinstance(cfg.get("control"), dict) else None
    if law not in ("normalized", "gradient"):
        raise ApfsimError(f"{cfg_path}: control.law: expected \"normalized\" or \"gradient\", "
                          f"got {law!r}")
    return Diagnostics(file, version, header.get("config"),
                       {name: data[:, k] for k, name in enumerate(names)}, law, cut)


def _table_rows(path: Path, ncol: int, what: str):
    """(line number, fields) of a whitespace-separated table; '#' lines are comments."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ApfsimError(f"{path.name}: not a text file") from None
    except OSError as exc:
        raise ApfsimError(f"{path}: cannot read: {exc.strerror}") from None
    lines = text.split("\n")
    if lines and lines[-1] != "":
        raise ApfsimError(f"{path.name}: truncated file (line {len(lines)} has no end of line)")
    out = []
    for k, line in enumerate(lines[:-1]):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        fields = s.split()
        if len(fields) != ncol:
            raise ApfsimError(f"{path.name}: line {k + 1} has {len(fields)} fields, "
                              f"expected {ncol} ({what})")
        out.append((k + 1, fields))
    return out


def read_robots_table(path, dimension: int = 2) -> Robots:
    """DIR/robots.dat: one robot a row, index order: name x y vx vy mass (a 3-D run:
    name x y z vx vy vz mass)."""
    path = Path(path)
    if dimension == 3:
        return _read_space_robots_table(path)
    rows = _table_rows(path, 6, "name x y vx vy mass")
    if not rows:
        raise ApfsimError(f"{path.name}: no robots")
    names = [f[0] for _, f in rows]
    try:
        vals = np.array([[float(v) for v in f[1:]] for _, f in rows]).reshape(-1, 5)
    except ValueError:
        bad = next(n for n, f in rows if not _all_float(f[1:]))
        raise ApfsimError(f"{path.name}: line {bad} is not numeric") from None
    if len(set(names)) != len(names):
        raise ApfsimError(f"{path.name}: duplicate robot names")
    return Robots(names, vals[:, [0, 1]].copy(), vals[:, [2, 3]].copy(), vals[:, 4].copy())


def _read_space_robots_table(path: Path) -> Robots:
    """A 3-D run's robots.dat: name x y z vx vy vz mass."""
    rows = _table_rows(path, 8, "name x y z vx vy vz mass (simulation.dimension = 3)")
    if not rows:
        raise ApfsimError(f"{path.name}: no robots")
    names = [f[0] for _, f in rows]
    bad = next((n for n, f in rows if not _all_float(f[1:])), None)
    if bad is not None:
        raise ApfsimError(f"{path.name}: line {bad} is not numeric")
    vals = np.array([[float(v) for v in f[1:]] for _, f in rows]).reshape(-1, 7)
    if len(set(names)) != len(names):
        raise ApfsimError(f"{path.name}: duplicate robot names")
    return Robots(names, vals[:, 0:3].copy(), vals[:, 3:6].copy(), vals[:, 6].copy())


def _all_float(fields) -> bool:
    try:
        [float(v) for v in fields]
        return True
    except ValueError:
        return False


def read_edges_table(path, names) -> tuple[np.ndarray, np.ndarray]:
    """DIR/edges.dat: one edge a row, edge order: name_i name_j rest_length."""
    path = Path(path)
    index = {n: i for i, n in enumerate(names)}
    edges, rest = [], []
    for line, f in _table_rows(path, 3, "name_i name_j rest_length"):
        for end in f[:2]:
            if end not in index:
                raise ApfsimError(f"{path.name}: line {line}: unknown robot {end!r}")
        if not _all_float(f[2:]):
            raise ApfsimError(f"{path.name}: line {line}: rest length {f[2]!r} is not a number")
        edges.append((index[f[0]], index[f[1]]))
        rest.append(float(f[2]))
    return np.array(edges, dtype=int).reshape(-1, 2), np.array(rest, dtype=float)


# ---------------------------------------------------------------------------------------
# The states, in memory (text) or in the HDF5 file (read lazily)
# ---------------------------------------------------------------------------------------

def _as_index(sel, n: int, what: str):
    """None, a slice or an integer array of indices into range(n), as a slice or a
    sorted unique array plus the inverse that restores the order asked for."""
    if sel is None:
        return slice(0, n), None
    if isinstance(sel, slice):
        start, stop, step = sel.indices(n)
        if step > 0:
            return slice(start, stop, step), None
        sel = np.arange(start, stop, step)
    idx = np.asarray(sel)
    if idx.dtype == bool:
        if idx.shape != (n,):
            raise IndexError(f"{what} mask of shape {idx.shape} for {n} {what}")
        idx = np.flatnonzero(idx)
    idx = idx.astype(np.int64).reshape(-1)
    idx = np.where(idx < 0, idx + n, idx)
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise IndexError(f"{what} index out of range 0..{n - 1}")
    uniq, inv = np.unique(idx, return_inverse=True)
    if uniq.size and uniq.size == idx.size and np.array_equal(uniq, idx):
        inv = None
    if uniq.size > 1:
        d = np.diff(uniq)
        if np.all(d == d[0]):
            return slice(int(uniq[0]), int(uniq[-1]) + 1, int(d[0])), inv
    elif uniq.size == 1:
        return slice(int(uniq[0]), int(uniq[0]) + 1), inv
    return uniq, inv


def _count(sel, n):
    return len(range(*sel.indices(n))) if isinstance(sel, slice) else len(sel)


class _MemoryStates:
    """A text run's states, all in memory: (T, N, 4), columns x vx y vy (3-D: (T, N, 6),
    x vx y vy z vz)."""

    def __init__(self, data: np.ndarray):
        self.data = data
        self.shape = data.shape

    def read(self, rows, robots) -> np.ndarray:
        return self.data[rows][:, robots]

    def close(self):
        pass


class _HDF5States:
    """/state of trajectory.h5, read a block of rows at a time."""

    def __init__(self, handle, dataset, n_rows: int):
        self.handle, self.dataset = handle, dataset
        self.shape = (n_rows,) + tuple(dataset.shape[1:])

    def read(self, rows, robots) -> np.ndarray:
        ds = self.dataset
        N = self.shape[1]
        out_rows = _count(rows, self.shape[0])
        if isinstance(robots, slice):
            rsel, pick = robots, None
            width = _count(robots, N)
        else:                            # arbitrary robots: read their span, then pick
            lo, hi = (int(robots[0]), int(robots[-1]) + 1) if len(robots) else (0, 0)
            rsel, pick = slice(lo, hi), robots - lo
            width = hi - lo
        n_robots = _count(robots, N)
        width_state = self.shape[2]      # 4, or 6 in 3-D
        if out_rows == 0 or n_robots == 0:
            return np.empty((out_rows, n_robots, width_state))
        block = max(1, BLOCK_ELEMENTS // max(width_state * width, 1))
        row_list = np.arange(*rows.indices(self.shape[0])) if isinstance(rows, slice) \
            else rows

        def part(chunk):
            if len(chunk) > 1 and np.all(np.diff(chunk) == chunk[1] - chunk[0]):
                rs = slice(int(chunk[0]), int(chunk[-1]) + 1, int(chunk[1] - chunk[0]))
            elif len(chunk) == 1:
                rs = slice(int(chunk[0]), int(chunk[0]) + 1)
            else:
                rs = chunk.tolist()
            got = ds[rs, rsel, :]
            return got if pick is None else got[:, pick]

        if out_rows <= block:                 # one read, no copy
            return part(row_list)
        out = np.empty((out_rows, n_robots, width_state))
        for a in range(0, out_rows, block):
            chunk = row_list[a:a + block]
            out[a:a + len(chunk)] = part(chunk)
        return out

    def close(self):
        try:
            self.handle.close()
        except Exception:        # pragma: no cover - closing twice, or at exit
            pass


# ---------------------------------------------------------------------------------------
# A run
# ---------------------------------------------------------------------------------------

class Run:
    """One apfsim run, either format: parameters, output times, and the states read on
    demand. Robots are in index order (run.cfg's `robots`, robots.dat, /robots)."""

    def __init__(self, path: Path, source: Path, fmt: str, params: Params, t: np.ndarray,
                 states, version: str, unicycle: bool = False):
        self.path = path                 # the output directory
        self.unicycle = unicycle         # unicycles: states' vx column is the heading, vy 0
        self.source = source             # the directory (text) or the .h5 file (hdf5)
        self.format = fmt                # "text" or "hdf5"
        self.params = params
        self.t = t                       # (T,) output times
        self.version = version           # apfsim version that wrote the run
        self._states = states
        self._q = self._v = None

    # -- sizes and names -------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        return self.params.names

    @property
    def case(self) -> str:
        return self.params.case

    @property
    def n_rows(self) -> int:
        return len(self.t)

    @property
    def n_robots(self) -> int:
        return self.params.n_robots

    @property
    def dimension(self) -> int:
        """2, or 3 for a 3-D run (simulation.dimension): the components of a position."""
        return self.params.dimension

    @property
    def stopped_early(self) -> bool:
        """True when the last row is before t_end (the run stopped on an error, or was
        interrupted)."""
        return bool(self.t[-1] < self.params.t_end
                    and not math.isclose(self.t[-1], self.params.t_end,
                                         rel_tol=1e-12, abs_tol=1e-12))

    # -- reading states --------------------------------------------------------------
    def states(self, rows=None, robots=None) -> np.ndarray:
        """States (len(rows), len(robots), 4), columns x vx y vy (a 3-D run: 6, x vx y vy
        z vz). rows and robots: None
        (all), a slice, or integer indices (any order, repeats allowed)."""
        rs, rinv = _as_index(rows, self.n_rows, "rows")
        cs, cinv = _as_index(robots, self.n_robots, "robots")
        out = self._states.read(rs, cs)
        if rinv is not None:
            out = out[rinv]
        if cinv is not None:
            out = out[:, cinv]
        return out

    def positions(self, rows=None, robots=None) -> np.ndarray:
        """Positions (len(rows), len(robots), 2): x, y (a 3-D run: 3, x, y, z)."""
        if self.dimension == 3:
            return np.ascontiguousarray(self.states(rows, robots)[..., [0, 2, 4]])
        return np.ascontiguousarray(self.states(rows, robots)[..., [0, 2]])

    def velocities(self, rows=None, robots=None) -> np.ndarray:
        """Velocities (len(rows), len(robots), 2): vx, vy (a unicycle run's: not in its files, 0)."""
        if self.unicycle:
            return np.zeros(self.states(rows, robots).shape[:-1] + (2,))
        if self.dimension == 3:
            return np.ascontiguousarray(self.states(rows, robots)[..., [1, 3, 5]])
        return np.ascontiguousarray(self.states(rows, robots)[..., [1, 3]])

    def headings(self, rows=None, robots=None) -> np.ndarray | None:
        """A unicycle run's headings (len(rows), len(robots)), radians; None for other runs."""
        if not self.unicycle:
            return None
        return np.ascontiguousarray(self.states(rows, robots)[..., 1])

    def position(self, row: int) -> np.ndarray:
        """Every robot's position (N, 2) at one output row."""
        return self.positions([row])[0]

    def iter_rows(self, rows=None, robots=None, budget: int = BLOCK_ELEMENTS):
        """Yield (start, q) over the rows asked for, q = positions (k, M, 2) of a block of
        consecutive entries rows[start:start + k], with k * M * 4 <= budget (3-D: 6)."""
        rows = np.arange(self.n_rows) if rows is None else np.asarray(rows, dtype=np.int64)
        m = _count(_as_index(robots, self.n_robots, "robots")[0], self.n_robots)
        block = max(1, budget // max((6 if self.dimension == 3 else 4) * m, 1))
        for a in range(0, len(rows), block):
            yield a, self.positions(rows[a:a + block], robots)

    @property
    def q(self) -> np.ndarray:
        """All positions (T, N, 2): reads every state (small runs)."""
        if self._q is None:
            self._q = self.positions()
        return self._q

    @property
    def v(self) -> np.ndarray:
        """All velocities (T, N, 2): reads every state (small runs)."""
        if self._v is None:
            self._v = self.velocities()
        return self._v

    def close(self):
        self._states.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _text_robots_and_formation(outdir: Path, cfg: dict, src: str):
    """Robots and formation of a text run: robots.dat / edges.dat when present."""
    robots = formation = None
    if (outdir / "robots.dat").is_file():
        from .params import dimension_of
        robots = read_robots_table(outdir / "robots.dat", dimension_of(cfg, src))
    if (outdir / "edges.dat").is_file():
        if robots is None:
            from .params import robots_from_config
            robots = robots_from_config(cfg, src)
        formation = read_edges_table(outdir / "edges.dat", robots.names)
    return robots, formation


def read_text_run(outdir) -> Run:
    """Read a text run: every Robot*.dat and run.cfg (robots.dat, edges.dat if there)."""
    outdir = Path(outdir)
    files = sorted(p for p in outdir.glob("Robot*.dat") if p.is_file())
    if not files:
        raise ApfsimError(f"{outdir}: no Robot*.dat data files (not an apfsim output "
                          f"directory, or the run wrote nothing)")
    cfg_path = outdir / "run.cfg"
    if not cfg_path.is_file():
        raise ApfsimError(f"{outdir}: no run.cfg beside the data files (the resolved "
                          f"configuration apfsim writes)")
    by_name = {p.name[len("Robot"):-len(".dat")]: p for p in files}
    first = read_robot_file(files[0], False)
    case = case_name(first.config, str(outdir.resolve()))
    cfg = read_config(cfg_path)
    robots, formation = _text_robots_and_formation(outdir, cfg, str(cfg_path))
    params = make_params(cfg, str(cfg_path), case, robots, formation)

    missing = [n for n in params.names if n not in by_name]
    if missing:
        raise ApfsimError(f"{outdir}: robot {missing[0]} of run.cfg has no file "
                          f"Robot{missing[0]}.dat" + (f" (and {len(missing) - 1} more)"
                                                      if len(missing) > 1 else ""))
    extra = sorted(set(by_name) - set(params.names))
    if extra:
        raise ApfsimError(f"{outdir}: Robot{extra[0]}.dat: robot {extra[0]} is not in "
                          f"run.cfg (files of another run?)")

    rfs = []
    n = params.n_robots
    for i, name in enumerate(params.names):
        rf = first if by_name[name] == files[0] else read_robot_file(by_name[name], False)
        if rf.index is not None and (rf.index != i or rf.count != n):
            raise ApfsimError(f"Robot{name}.dat: header says index {rf.index} of "
                              f"{rf.count}, run.cfg has it at index {i} of {n}")
        if rf.dimension != params.dimension:
            raise ApfsimError(f"Robot{name}.dat: a {rf.dimension}-D run's file (columns "
                              f"{' '.join(SPACE_DATA_COLUMNS if rf.dimension == 3 else DATA_COLUMNS)}), "
                              f"run.cfg has simulation.dimension = {params.dimension}")
        rfs.append(rf)

    # An interrupted run: files cut inside their last line, and files with a row more
    # than others. One warning for the run, not one per file.
    counts = np.array([len(r.data) for r in rfs])
    rows = int(counts.min())
    cut = [r for r in rfs if r.cut is not None]
    notes = []
    if cut:
        shown = ", ".join(f"Robot{r.name}.dat line {r.cut} (cut at byte {r.cut_at})" for r in cut[:3])
        more = f" and {len(cut) - 3} more" if len(cut) > 3 else ""
        notes.append(f"{len(cut)} of {n} data files end in an incomplete line (the run "
                     f"stopped while writing it), dropped: {shown}{more}")
    if counts.max() != rows:
        short = rfs[int(counts.argmin())].name
        notes.append(f"the data files hold {rows} to {int(counts.max())} rows: using the "
                     f"{rows} rows every robot has (Robot{short}.dat has the fewest)")
    if notes:
        warn(f"{outdir}: an interrupted run? " + "; ".join(notes))
    t = rfs[0].data[:rows, 0]
    for r in rfs[1:]:
        if not np.array_equal(r.data[:rows, 0], t):
            k = int(np.argmax(r.data[:rows, 0] != t))
            raise ApfsimError(f"Robot{r.name}.dat: output times differ from "
                              f"Robot{rfs[0].name}.dat at row {k + 1}")
    data = np.empty((rows, n, 2 * params.dimension))
    for i, r in enumerate(rfs):
        data[:, i, :] = r.data[:rows, 1:]
    unicycle = bool(rfs[0].unicycle)
    return Run(outdir, outdir, "text", params, t.copy(), _MemoryStates(data), first.version, unicycle=unicycle)


def _h5_text(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _h5_text(value[()])
    return str(value)


def read_hdf5_run(path) -> Run:
    """Read trajectory.h5 (see the module docstring); /state stays in the file."""
    import h5py

    path = Path(path)
    fname = path.name
    try:
        f = h5py.File(path, "r")
    except (OSError, ValueError) as exc:
        raise ApfsimError(f"{path}: cannot open as HDF5: {one_line(exc)}") from None
    try:
        def need(name, ndim=None, last=None):
            if name not in f or not isinstance(f[name], h5py.Dataset):
                raise ApfsimError(f"{fname}: no dataset {name} (not an apfsim trajectory "
                                  f"file?)")
            ds = f[name]
            if ndim is not None and ds.ndim != ndim or last is not None and \
                    ds.shape[-1] != last:
                raise ApfsimError(f"{fname}: {name} has shape {ds.shape}, expected "
                                  f"{ndim} dimensions" + (f", the last of size {last}"
                                                          if last else ""))
            return ds

        def attr(name):
            if name not in f.attrs:
                raise ApfsimError(f"{fname}: no attribute {name} on / (not an apfsim "
                                  f"trajectory file?)")
            return f.attrs[name]

        cols = attr("columns")
        cols = tuple(_h5_text(c) for c in np.atleast_1d(cols)) if not isinstance(
            cols, (str, bytes)) else tuple(_h5_text(cols).split())
        unicycle = cols == UNICYCLE_STATE_COLUMNS
        space = cols == SPACE_STATE_COLUMNS
        if cols != STATE_COLUMNS and not unicycle and not space:
            raise ApfsimError(f"{fname}: columns are {' '.join(cols)!r}, expected "
                              f"{' '.join(STATE_COLUMNS)!r}")
        version = _h5_text(attr("apfsim_version"))
        cfg_text = _h5_text(attr("config"))
        time = need("/time", 1)
        state = need("/state", 3, 6 if space else 4)
        names_ds = need("/robots/name", 1)
        mass = need("/robots/mass", 1)
        edges_ds = need("/formation/edges", 2, 2)
        rest = need("/formation/rest_length", 1)

        t = np.asarray(time[()], dtype=float)
        n_rows = min(len(t), state.shape[0])
        if len(t) != state.shape[0]:
            warn(f"{fname}: /time has {len(t)} rows and /state {state.shape[0]} (an "
                 f"interrupted run?): using the first {n_rows}")
        t = t[:n_rows]
        if n_rows == 0:
            raise ApfsimError(f"{fname}: no output rows (/time is empty)")
        if not np.all(np.isfinite(t)) or (len(t) > 1 and not np.all(np.diff(t) > 0)):
            k = int(np.argmax(~np.isfinite(t))) if not np.all(np.isfinite(t)) else \
                int(np.argmax(~(np.diff(t) > 0))) + 1
            raise ApfsimError(f"{fname}: /time does not increase at row {k}")
        N = state.shape[1]
        names = [_h5_text(s) for s in names_ds[()]]
        if len(names) != N or mass.shape[0] != N:
            raise ApfsimError(f"{fname}: /state has {N} robots, /robots/name "
                              f"{len(names)} and /robots/mass {mass.shape[0]}")
        if len(set(names)) != N:
            raise ApfsimError(f"{fname}: /robots/name has duplicate names")
        edges = np.asarray(edges_ds[()])
        if edges.size and not np.issubdtype(edges.dtype, np.integer):
            raise ApfsimError(f"{fname}: /formation/edges must hold integers (robot "
                              f"indices), got {edges.dtype}")
        edges = edges.astype(np.int64).reshape(-1, 2)
        if edges.size and (edges.min() < 0 or edges.max() >= N):
            raise ApfsimError(f"{fname}: /formation/edges has robot indices outside "
                              f"0..{N - 1}")
        rest_lengths = np.asarray(rest[()], dtype=float)
        if len(rest_lengths) != len(edges):
            raise ApfsimError(f"{fname}: /formation/rest_length has {len(rest_lengths)} "
                              f"values for {len(edges)} edges")

        src = f"{path} (attribute config)"
        cfg = parse_config(cfg_text, src)
        states = _HDF5States(f, state, n_rows)
        first = states.read(slice(0, 1), slice(0, N))[0]
        pos, vel = ([0, 2, 4], [1, 3, 5]) if space else ([0, 2], [1, 3])
        robots = Robots(names, first[:, pos].copy(), first[:, vel].copy(),
                        np.asarray(mass[()], dtype=float))
        case_file = _h5_text(f.attrs["config_file"]) if "config_file" in f.attrs else None
        outdir = path.parent
        case = case_name(case_file, str(outdir.resolve()))
        params = make_params(cfg, src, case, robots, (edges, rest_lengths))
    except BaseException:
        f.close()
        raise
    return Run(outdir, path, "hdf5", params, t, states, version, unicycle=unicycle)


def _is_hdf5_file(path: Path) -> bool:
    try:
        with open(path, "rb") as fh:
            return fh.read(8) == b"\x89HDF\r\n\x1a\n"
    except OSError:
        return False


def open_run(path) -> Run:
    """Read an apfsim run: an output directory (text or HDF5) or a trajectory.h5 file."""
    path = Path(path)
    if not path.exists():
        raise ApfsimError(f"{path}: no such file or directory")
    if path.is_file():
        if path.suffix.lower() in HDF5_SUFFIXES or _is_hdf5_file(path):
            return read_hdf5_run(path)
        raise ApfsimError(f"{path}: not a directory (expected an apfsim output directory "
                          f"or its {HDF5_NAME})")
    h5 = path / HDF5_NAME
    has_text = any(p.is_file() for p in path.glob("Robot*.dat"))
    if h5.is_file():
        if has_text:
            raise ApfsimError(f"{path}: holds both Robot*.dat files and {HDF5_NAME} (two "
                              f"runs?); give {h5} to read the HDF5 run, or move one away")
        return read_hdf5_run(h5)
    if not has_text:
        raise ApfsimError(f"{path}: no Robot*.dat data files and no {HDF5_NAME} (not an "
                          f"apfsim output directory, or the run wrote nothing)")
    return read_text_run(path)


def load_params_or_run(path, apfsim=None) -> tuple[Params, Run | None]:
    """A run (directory or .h5 file), a directory with only run.cfg, or any config file
    (resolved by apfsim --check)."""
    path = Path(path)
    if path.is_dir():
        if (path / HDF5_NAME).is_file() or any(path.glob("Robot*.dat")):
            run = open_run(path)
            return run.params, run
        if (path / "run.cfg").is_file():
            cfg_path = path / "run.cfg"
            cfg = read_config(cfg_path)
            robots, formation = _text_robots_and_formation(path, cfg, str(cfg_path))
            return make_params(cfg, str(cfg_path), case_name(None, str(path.resolve())),
                               robots, formation), None
        raise ApfsimError(f"{path}: neither Robot*.dat files, {HDF5_NAME} nor run.cfg "
                          f"(not an apfsim output directory)")
    if path.is_file() and (path.suffix.lower() in HDF5_SUFFIXES or _is_hdf5_file(path)):
        run = open_run(path)
        return run.params, run
    return load_params(path, apfsim=apfsim), None
