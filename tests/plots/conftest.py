"""Shared fixtures of the plotting-script tests.

Inputs come from the environment (tests/plots/CMakeLists.txt sets them from ctest):
  APFSIM_RUN_DIR    output directory of a short apfsim case-2 run
  APFSIM_RUN_DIR_B  a second run of the same case (e.g. step coupling), for compare_runs
  APFSIM_PHI        the apfsim_phi program: `apfsim_phi CONFIG < "x y" lines` prints
                    "x y phi" per point with %.17g (phi = 1 outside free space)
A test whose input is missing is skipped, or fails when APFSIM_PLOTS_STRICT=1 (ctest).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"
CONFIGS = ROOT / "configs"
sys.path.insert(0, str(SCRIPTS))
os.environ.setdefault("MPLBACKEND", "Agg")

import apfsim_io  # noqa: E402,F401  (fail early when the module does not import)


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
    return _env_path("APFSIM_RUN_DIR_B", "second run directory, for compare_runs")


@pytest.fixture(scope="session")
def phi_tool() -> Path:
    return _env_path("APFSIM_PHI", "apfsim_phi program")


def run_script(name: str, *args, timeout: float = 300, cwd=None) -> subprocess.CompletedProcess:
    """Run scripts/<name>.py with the test's Python, headless."""
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, str(SCRIPTS / f"{name}.py"), *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=env, cwd=cwd)


def read_dat(path) -> np.ndarray:
    """A Robot<name>.dat file's rows (t x vx y vy), read independently of apfsim_io."""
    return np.loadtxt(path, comments="#", ndmin=2)


def robot_names(run: Path) -> list[str]:
    """Robot names in the order of `robots` in run.cfg, read with libconf directly."""
    import libconf
    with open(run / "run.cfg") as fh:
        return [r["name"] for r in libconf.load(fh)["robots"]]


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
    """Write an output directory in apfsim's documented format (docs/output.md)."""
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
            np.savetxt(fh, rows, fmt="%.17g")
    return path
