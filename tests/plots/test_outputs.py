"""Each script runs on a real run directory and writes a non-empty, non-uniform image."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import CONFIGS, assert_image, run_script

SCRIPTS = ["plot_trajectories", "plot_potential", "plot_formation", "animate", "compare_runs"]


@pytest.mark.parametrize("script", SCRIPTS)
def test_help(script):
    done = run_script(script, "--help")
    assert done.returncode == 0, done.stderr
    assert "usage:" in done.stdout and "-o" in done.stdout


def test_plot_trajectories(run_dir, tmp_path):
    out = tmp_path / "trajectories.png"
    done = run_script("plot_trajectories", run_dir, "-o", out, "--every", "0.25")
    assert done.returncode == 0, done.stderr
    assert_image(out)


@pytest.mark.parametrize("ext, magic", [(".pdf", b"%PDF"), (".svg", b"<svg")])
def test_format_from_extension(run_dir, tmp_path, ext, magic):
    out = tmp_path / f"trajectories{ext}"
    done = run_script("plot_trajectories", run_dir, "-o", out)
    assert done.returncode == 0, done.stderr
    head = out.read_bytes()[:4096]
    assert magic in head, f"{out} does not look like {ext}"


def test_plot_potential_from_run(run_dir, tmp_path):
    out = tmp_path / "potential.png"
    done = run_script("plot_potential", run_dir, "-o", out)
    assert done.returncode == 0, done.stderr
    assert_image(out)


@pytest.mark.parametrize("config", ["case1_quadratic.cfg", "case2_navigation.cfg"])
def test_plot_potential_from_config(config, tmp_path):
    out = tmp_path / "potential.png"
    done = run_script("plot_potential", CONFIGS / config, "-o", out, "--grid", "120")
    assert done.returncode == 0, done.stderr
    assert_image(out)


def test_plot_formation(run_dir, tmp_path):
    out = tmp_path / "formation.png"
    done = run_script("plot_formation", run_dir, "-o", out)
    assert done.returncode == 0, done.stderr
    assert_image(out)


def test_animate_gif(run_dir, tmp_path):
    from PIL import Image
    out = tmp_path / "run.gif"
    done = run_script("animate", run_dir, "-o", out, "--fps", "10", "--speed", "0.5")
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
    done = run_script("animate", run_dir, "-o", tmp_path / "run.mp4")
    assert done.returncode == 1
    assert "ffmpeg" in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_compare_runs(run_dir, run_dir_b, tmp_path):
    out = tmp_path / "compare.png"
    done = run_script("compare_runs", run_dir, run_dir_b, "-o", out)
    assert done.returncode == 0, done.stderr
    assert "max |q_A - q_B|" in done.stdout
    assert_image(out)
