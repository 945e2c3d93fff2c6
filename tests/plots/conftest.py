"""Shared fixtures of the tests of the plotting package apfsim_plot (scripts/apfsim_plot).

The package is imported normally: ctest puts scripts/ on PYTHONPATH (by hand:
`PYTHONPATH=scripts .venv/bin/python -m pytest tests/plots`, or after scripts/bootstrap.sh,
which installs the package into .venv in editable mode, plain `.venv/bin/python -m pytest`).

Inputs come from the environment (tests/plots/CMakeLists.txt sets them from ctest):
  APFSIM_RUN_DIR    output directory of a short apfsim case-2 run (text format)
  APFSIM_RUN_DIR_B  a second run of the same case (step coupling), for compare
  APFSIM_PHI        the apfsim_phi program: `apfsim_phi CONFIG < "x y" lines` prints
                    "x y phi" per point with %.17g (phi = 1 outside free space)
  APFSIM            the apfsim program; apfsim_plot resolves config files with
                    `apfsim --check`, and the tests make resolved run.cfg files with it
A test whose input is missing is skipped, or fails when APFSIM_PLOTS_STRICT=1 (ctest).

apfsim does not write HDF5 yet: write_hdf5_run() is a schema fixture, writing the layout
of issue 9 (docs/output.md, "Reading runs from Python") with h5py.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import apfsim_plot  # noqa: F401  (fail early when the package does not import)

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"
os.environ.setdefault("MPLBACKEND", "Agg")

COMMANDS = ["trajectories", "potential", "formation", "animate", "compare"]


def _env_path(name: str, kind: str) -> Path:
    value = os.environ.get(name)
    if not value:
        msg = f"{name} is not set (the {kind} these tests need)"
        if os.environ.get("APFSIM_PLOTS_STRICT") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    path = Path(value)
    if not path.exists():
        pytest.fail(f"{name}={value}: no such file or directory")
    return path


@pytest.fixture(scope="session")
def run_dir() -> Path:
    return _env_path("APFSIM_RUN_DIR", "output directory of a short case-2 run")


@pytest.fixture(scope="session")
def run_dir_b() -> Path:
    return _env_path("APFSIM_RUN_DIR_B", "second run directory, for compare")


@pytest.fixture(scope="session")
def phi_tool() -> Path:
    return _env_path("APFSIM_PHI", "apfsim_phi program")


@pytest.fixture(scope="session")
def apfsim_tool() -> Path:
    return _env_path("APFSIM", "apfsim program, to resolve configurations")


def run_command(command: str, *args, timeout: float = 300, cwd=None,
                env=None) -> subprocess.CompletedProcess:
    """`python -m apfsim_plot COMMAND ARGS`, headless: its exit status, stdout and stderr.

    Run in this process (apfsim_plot.__main__.main, what `python -m` calls: each command
    in its own process paid matplotlib's import again, 1 to 2 s of CPU, most of the
    plot tests' time), with what a process of its own would show: stdout and stderr
    captured, Python's default warning filters with warnings printed to that stderr,
    argparse's exits as the status, an uncaught exception as status 1 and its traceback,
    matplotlib's settings restored and every figure closed after. The entry point itself
    (`python -m apfsim_plot`) runs as a process in test_outputs.py and test_lazy.py. With
    cwd or env (or APFSIM_PLOT_SUBPROCESS=1), a process of its own."""
    argv = [command, *map(str, args)]
    if cwd is not None or env is not None or os.environ.get("APFSIM_PLOT_SUBPROCESS") == "1":
        env = dict(os.environ if env is None else env, MPLBACKEND="Agg")
        return subprocess.run([sys.executable, "-m", "apfsim_plot", *argv],
                              capture_output=True, text=True, timeout=timeout, env=env,
                              cwd=cwd)
    import contextlib
    import io
    import traceback
    import warnings

    import matplotlib
    import matplotlib.pyplot as plt

    from apfsim_plot.__main__ import main
    out, err = io.StringIO(), io.StringIO()
    with contextlib.ExitStack() as stack:
        stack.enter_context(warnings.catch_warnings())
        stack.enter_context(matplotlib.rc_context())
        stack.enter_context(contextlib.redirect_stdout(out))
        stack.enter_context(contextlib.redirect_stderr(err))
        warnings.resetwarnings()             # Python's defaults, as in a new process
        for category in (DeprecationWarning, PendingDeprecationWarning, ImportWarning,
                         ResourceWarning):
            warnings.simplefilter("ignore", category)
        warnings.showwarning = (lambda message, category, filename, lineno, file=None,
                                line=None: err.write(warnings.formatwarning(
                                    message, category, filename, lineno, line)))
        try:
            status = main(argv)
        except SystemExit as exc:            # argparse: --help, a usage error
            status = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
            if not isinstance(exc.code, (int, type(None))):
                err.write(f"{exc.code}\n")
        except Exception:                    # what the interpreter prints, and its status
            traceback.print_exc(file=err)
            status = 1
        finally:
            plt.close("all")
    return subprocess.CompletedProcess(["apfsim_plot", *argv], status, out.getvalue(),
                                       err.getvalue())


def read_dat(path) -> np.ndarray:
    """A Robot<name>.dat file's complete rows (t x vx y vy), read independently of
    apfsim_plot (a last line without its end of line is left out)."""
    text = Path(path).read_text()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    if not lines:
        return np.empty((0, 5))
    # numpy's own parser (a row of another length is an error), not apfsim_plot's
    return np.loadtxt(lines, ndmin=2).reshape(-1, 5)


def read_cfg(path_or_text) -> dict:
    """A libconfig file or text, read with libconf directly."""
    import io

    import libconf
    text = Path(path_or_text).read_text() if isinstance(path_or_text, Path) else path_or_text
    return libconf.load(io.StringIO(text))


def robot_names(run: Path) -> list[str]:
    """Robot names in the order of `robots` in run.cfg, read with libconf directly."""
    return [r["name"] for r in read_cfg(run / "run.cfg")["robots"]]


def resolved_config(apfsim: Path, text: str, where: Path, name: str = "synthetic.cfg") -> str:
    """The resolved configuration apfsim makes of config text (`apfsim --check`)."""
    where.mkdir(parents=True, exist_ok=True)
    cfg = where / name
    cfg.write_text(text)
    done = subprocess.run([str(apfsim), "--check", str(cfg)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def copy_run(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def assert_image(path: Path, min_bytes: int = 1000):
    """A non-empty image whose pixels are not all the same."""
    from PIL import Image
    path = Path(path)
    assert path.is_file(), f"{path} was not written"
    assert path.stat().st_size >= min_bytes, f"{path} is only {path.stat().st_size} bytes"
    with Image.open(path) as im:
        im.load()
        arr = np.asarray(im.convert("RGB"))
    assert arr.size > 0
    assert arr.shape[0] >= 100 and arr.shape[1] >= 100, f"{path}: tiny image {arr.shape}"
    flat = arr.reshape(-1, 3)
    assert (flat != flat[0]).any(), f"{path}: every pixel has the same colour"
    # More than a couple of colours: something was drawn, not just a blank frame.
    assert len(np.unique(flat[:: max(1, len(flat) // 20000)], axis=0)) > 10


def write_run_dir(path: Path, cfg_text: str, names, t, q, v=None, config="synthetic.cfg"):
    """Write an output directory in apfsim's text format (docs/output.md); cfg_text must
    be a resolved configuration (see resolved_config)."""
    path.mkdir(parents=True, exist_ok=True)
    (path / "run.cfg").write_text(cfg_text)
    n = len(names)
    if v is None:
        v = np.zeros_like(q)
    for i, name in enumerate(names):
        rows = np.column_stack([t, q[:, i, 0], v[:, i, 0], q[:, i, 1], v[:, i, 1]])
        with open(path / f"Robot{name}.dat", "w") as fh:
            fh.write(f"# apfsim 0.1.0\n# config: {config}\n"
                     f"# robot: {name} (index {i} of {n})\n# columns: t x vx y vy\n")
            # what np.savetxt(fh, rows, fmt="%.17g") writes, in one formatting
            fh.write(("%.17g %.17g %.17g %.17g %.17g\n" * len(rows)) % tuple(rows.ravel()))
    return path


# ---------------------------------------------------------------------------------------
# The HDF5 layout of issue 9 (a schema fixture: apfsim does not write it yet)
# ---------------------------------------------------------------------------------------

def write_hdf5_run(path: Path, cfg_text: str, names, t, states, masses, edges, rest_lengths,
                   version: str = "0.1.0", config_file: str | None = None,
                   chunk_rows: int = 16, chunk_robots: int = 4096, time_rows=None) -> Path:
    """Write trajectory.h5 as issue 9 lays it out:
      /time (T) float64, /state (T, N, 4) float64 with columns x vx y vy, both extendible
      and chunked; /robots/name (N) strings, /robots/mass (N); /formation/edges (E, 2)
      robot indices, /formation/rest_length (E); /potential with attributes type and
      kappa and datasets target (2), obstacles (M, 3: center x, center y, radius) and
      workspace (3, only when bounded); root attributes apfsim_version, config (the
      resolved configuration text, run.cfg) and columns ("x", "vx", "y", "vy"), and
      config_file (the config the run was read from).
    states: (T, N, 4), or a function (a, b) -> the states of rows a..b-1, written a
    block of chunk_rows rows at a time. time_rows: how many rows of /time to write (an
    interrupted writer), default all."""
    import h5py

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    cfg = read_cfg(cfg_text)
    pot = cfg["potential"]
    t = np.asarray(t, dtype=float)
    T, N = len(t), len(names)
    text = h5py.string_dtype()
    with h5py.File(path, "w") as f:
        f.attrs["apfsim_version"] = version
        f.attrs["config"] = cfg_text
        f.attrs["columns"] = np.array(["x", "vx", "y", "vy"], dtype=text)
        if config_file is not None:
            f.attrs["config_file"] = config_file
        nt = T if time_rows is None else time_rows
        f.create_dataset("time", data=t[:nt], maxshape=(None,),
                         chunks=(max(1, min(max(nt, 1), 1024)),))
        ds = f.create_dataset("state", shape=(T, N, 4), maxshape=(None, N, 4), dtype="f8",
                              chunks=(max(1, min(chunk_rows, T)), min(chunk_robots, N), 4))
        for a in range(0, T, chunk_rows):
            b = min(T, a + chunk_rows)
            ds[a:b] = states(a, b) if callable(states) else states[a:b]
        g = f.create_group("robots")
        g.create_dataset("name", data=np.array(list(names), dtype=object), dtype=text)
        g.create_dataset("mass", data=np.asarray(masses, dtype=float))
        g = f.create_group("formation")
        g.create_dataset("edges", data=np.asarray(edges, dtype=np.int64).reshape(-1, 2))
        g.create_dataset("rest_length", data=np.asarray(rest_lengths, dtype=float))
        g = f.create_group("potential")
        g.attrs["type"] = pot["type"]
        g.attrs["kappa"] = float(pot["kappa"])
        g.create_dataset("target", data=np.asarray(pot["target"], dtype=float))
        g.create_dataset("obstacles", data=np.array(
            [[o["center"][0], o["center"][1], o["radius"]] for o in pot["obstacles"]],
            dtype=float).reshape(-1, 3))
        if "workspace" in pot:
            w = pot["workspace"]
            g.create_dataset("workspace", data=np.array(
                [w["center"][0], w["center"][1], w["radius"]], dtype=float))
    return path


def text_run_to_hdf5(run: Path, path: Path) -> Path:
    """The HDF5 file of a text run, made from its files read independently of apfsim_plot
    (read_dat, libconf): the same numbers in issue 9's layout."""
    cfg_text = (run / "run.cfg").read_text()
    cfg = read_cfg(cfg_text)
    names = [r["name"] for r in cfg["robots"]]
    data = [read_dat(run / f"Robot{n}.dat") for n in names]
    rows = min(len(d) for d in data)
    states = np.stack([d[:rows, 1:] for d in data], axis=1)        # (T, N, 4)
    n = len(names)
    if cfg["formation"]["edges"] == "complete":
        edges = [(i, j) for i in range(n) for j in range(i + 1, n)]
    else:
        edges = [(names.index(a), names.index(b)) for a, b in cfg["formation"]["edges"]]
    rest = cfg["formation"]["rest_length"]
    if rest == "initial":
        pos = [r["position"] for r in cfg["robots"]]
        rest = [float(np.hypot(pos[i][0] - pos[j][0], pos[i][1] - pos[j][1]))
                for i, j in edges]
    else:
        rest = [float(rest)] * len(edges)
    header = (run / f"Robot{names[0]}.dat").read_text().splitlines()[1]
    return write_hdf5_run(path, cfg_text, names, data[0][:rows, 0], states,
                          [r["mass"] for r in cfg["robots"]], edges, rest,
                          config_file=header.split(":", 1)[1].strip())


@pytest.fixture(scope="session")
def h5_dir(run_dir, tmp_path_factory) -> Path:
    """An output directory holding trajectory.h5 with run_dir's numbers."""
    d = tmp_path_factory.mktemp("h5run") / "case2_h5"
    text_run_to_hdf5(run_dir, d / "trajectory.h5")
    shutil.copy(run_dir / "run.cfg", d / "run.cfg")
    return d
