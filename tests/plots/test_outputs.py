"""Each command runs on a real run, text or HDF5, and writes a non-empty, non-uniform
image; `--help` works on the package and on each command."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from conftest import COMMANDS, CONFIGS, assert_image, run_command


def test_package_help():
    done = subprocess.run([sys.executable, "-m", "apfsim_plot", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    for command in COMMANDS:
        assert command in done.stdout


def test_no_command():
    done = subprocess.run([sys.executable, "-m", "apfsim_plot"], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 2 and "COMMAND" in done.stderr


@pytest.mark.parametrize("command", COMMANDS)
def test_help(command):
    done = run_command(command, "--help")
    assert done.returncode == 0, done.stderr
    assert "usage:" in done.stdout and "-o" in done.stdout
    if command != "potential":
        assert "trajectory.h5" in done.stdout       # every command takes either format


@pytest.fixture(params=["text", "hdf5", "h5file"])
def src(request, run_dir, h5_dir):
    """The same run as a text directory, an HDF5 directory, and the .h5 file itself."""
    return {"text": run_dir, "hdf5": h5_dir, "h5file": h5_dir / "trajectory.h5"}[
        request.param]


@pytest.fixture
def dpi(src, run_dir):
    """The resolution options for a figure of src: none (each command's default) for the
    text run, a low one for the same numbers from HDF5 (what those check is that the
    command reads the file and draws; drawing and encoding the default's millions of
    pixels again was most of their time)."""
    return [] if src == run_dir else ["--dpi", "50"]


def test_trajectories(src, dpi, tmp_path):
    out = tmp_path / "trajectories.png"
    done = run_command("trajectories", src, "-o", out, "--every", "0.25", *dpi)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    assert_image(out)


@pytest.mark.parametrize("ext, magic", [(".pdf", b"%PDF"), (".svg", b"<svg")])
def test_format_from_extension(run_dir, tmp_path, ext, magic):
    out = tmp_path / f"trajectories{ext}"
    done = run_command("trajectories", run_dir, "-o", out)
    assert done.returncode == 0, done.stderr
    head = out.read_bytes()[:4096]
    assert magic in head, f"{out} does not look like {ext}"


# (the HDF5 variants', and the configs', on coarser grids too: the 3-D surface of the
# default 100 x 100 grid was most of the command's time)
COARSE = ["--grid", "100", "--surface-grid", "30"]


def test_potential_from_run(src, dpi, tmp_path):
    out = tmp_path / "potential.png"
    done = run_command("potential", src, "-o", out, *dpi, *(COARSE if dpi else []))
    assert done.returncode == 0, done.stderr
    assert_image(out)


@pytest.mark.parametrize("config", ["case1_quadratic.cfg", "case2_navigation.cfg"])
def test_potential_from_config(config, apfsim_tool, tmp_path):
    out = tmp_path / "potential.png"
    done = run_command("potential", CONFIGS / config, "-o", out, "--grid", "120",
                       "--surface-grid", "30", "--dpi", "50")
    assert done.returncode == 0, done.stderr
    assert_image(out)


def test_formation(src, dpi, tmp_path):
    out = tmp_path / "formation.png"
    done = run_command("formation", src, "-o", out, *dpi)
    assert done.returncode == 0, done.stderr
    assert_image(out)


def test_animate_gif(src, dpi, tmp_path):
    from PIL import Image
    out = tmp_path / "run.gif"
    done = run_command("animate", src, "-o", out, "--fps", "10", "--speed", "0.5", *dpi)
    assert done.returncode == 0, done.stderr
    assert_image(out)
    with Image.open(out) as im:
        assert im.n_frames >= 2
        frames = []
        for k in (0, im.n_frames - 1):
            im.seek(k)
            frames.append(np.asarray(im.convert("RGB")).copy())
    assert (frames[0] != frames[1]).any(), "first and last frames are identical"


def test_animate_mp4_without_ffmpeg(run_dir, tmp_path):
    from matplotlib import animation
    if animation.writers.is_available("ffmpeg"):
        pytest.skip("ffmpeg is installed: the mp4 path is not an error here")
    done = run_command("animate", run_dir, "-o", tmp_path / "run.mp4")
    assert done.returncode == 1
    assert "ffmpeg" in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_compare(src, dpi, run_dir_b, tmp_path):
    out = tmp_path / "compare.png"
    done = run_command("compare", src, run_dir_b, "-o", out, *dpi)
    assert done.returncode == 0, done.stderr
    assert "max |q_A - q_B|" in done.stdout
    assert_image(out)


def test_compare_text_with_hdf5_is_zero(run_dir, h5_dir, tmp_path):
    done = run_command("compare", run_dir, h5_dir, "-o", tmp_path / "same.png")
    assert done.returncode == 0, done.stderr
    assert "max |q_A - q_B| = 0 " in done.stdout
