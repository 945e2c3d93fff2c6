"""Bad inputs: every script exits 1 with one line saying what is wrong (no traceback)."""

from __future__ import annotations

import pytest

from conftest import copy_run, robot_names, run_script

DIR_SCRIPTS = ["plot_trajectories", "plot_formation", "plot_potential", "animate",
               "compare_runs"]


def run_on(script, run, tmp_path):
    """Run one script on a (bad) run directory, writing into tmp_path."""
    ext = ".gif" if script == "animate" else ".png"
    args = [run, run] if script == "compare_runs" else [run]
    return run_script(script, *args, "-o", tmp_path / f"out{ext}")


def assert_one_line_error(done, *needles):
    assert done.returncode == 1, (done.returncode, done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, f"expected one line on stderr, got:\n{done.stderr}"
    assert "Traceback" not in done.stderr
    assert "error" in lines[0]
    for needle in needles:
        assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"
    return lines[0]


@pytest.fixture
def bad_run(run_dir, tmp_path):
    """A fresh copy of the run directory to break, and the name of its second robot."""
    dst = copy_run(run_dir, tmp_path / "bad")
    names = robot_names(dst)
    return dst, names[1 % len(names)]


@pytest.mark.parametrize("script", DIR_SCRIPTS)
def test_empty_dir(script, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    done = run_on(script, empty, tmp_path)
    if script == "plot_potential":
        assert_one_line_error(done, "neither Robot*.dat files nor run.cfg")
    else:
        assert_one_line_error(done, "no Robot*.dat data files")


@pytest.mark.parametrize("script", DIR_SCRIPTS)
def test_missing_dir(script, tmp_path):
    done = run_on(script, tmp_path / "does_not_exist", tmp_path)
    assert_one_line_error(done, "does_not_exist")


@pytest.mark.parametrize("script", DIR_SCRIPTS)
def test_truncated_file(script, bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    data = f.read_bytes()
    f.write_bytes(data[: len(data) - 7])          # cut inside the last row
    done = run_on(script, run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "truncated")


def test_truncated_row_in_the_middle(bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    lines = f.read_text().splitlines(keepends=True)
    k = len(lines) // 2
    lines[k] = " ".join(lines[k].split()[:3]) + "\n"
    f.write_text("".join(lines))
    done = run_on("plot_trajectories", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", f"line {k + 1} has 3 fields",
                          "truncated or ragged")


def test_non_numeric_row(bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    lines = f.read_text().splitlines(keepends=True)
    lines[-2] = "0.5 1 2 x 4\n"
    f.write_text("".join(lines))
    done = run_on("plot_formation", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "not numeric")


@pytest.mark.parametrize("script", DIR_SCRIPTS)
def test_file_of_another_format(script, bad_run, tmp_path):
    """The 2005 program's files: the same columns, but no apfsim header."""
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    f.write_text("".join(line for line in f.read_text().splitlines(keepends=True)
                         if not line.startswith("#")))
    done = run_on(script, run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "not an apfsim data file")


def test_other_columns(bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    f.write_text(f.read_text().replace("# columns: t x vx y vy", "# columns: t x y vx vy"))
    done = run_on("plot_trajectories", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "columns")


def test_binary_file(bad_run, tmp_path):
    run, name = bad_run
    (run / f"Robot{name}.dat").write_bytes(bytes(range(256)) * 8)
    done = run_on("plot_trajectories", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "not an apfsim data file")


def test_header_only(bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    f.write_text("".join(line for line in f.read_text().splitlines(keepends=True)
                         if line.startswith("#")))
    done = run_on("plot_trajectories", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "no data rows")


def test_empty_data_file(bad_run, tmp_path):
    run, name = bad_run
    (run / f"Robot{name}.dat").write_bytes(b"")
    done = run_on("plot_formation", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "empty file")


@pytest.mark.parametrize("script", DIR_SCRIPTS)
def test_missing_run_cfg(script, bad_run, tmp_path):
    run, _ = bad_run
    (run / "run.cfg").unlink()
    done = run_on(script, run, tmp_path)
    if script == "plot_potential":
        # plot_potential reads the data only for the extent; run.cfg is what it needs.
        assert_one_line_error(done, "run.cfg")
    else:
        assert_one_line_error(done, "no run.cfg")


def test_broken_run_cfg(bad_run, tmp_path):
    run, _ = bad_run
    (run / "run.cfg").write_text("simulation = { t_end = ; };\n")
    done = run_on("plot_trajectories", run, tmp_path)
    assert_one_line_error(done, "run.cfg", "not a valid libconfig file")


def test_run_cfg_of_another_run(bad_run, tmp_path):
    run, name = bad_run
    (run / f"Robot{name}.dat").rename(run / "RobotZZ.dat")
    done = run_on("plot_trajectories", run, tmp_path)
    assert_one_line_error(done, f"robot {name} of run.cfg has no file Robot{name}.dat")


def test_extra_robot_file(bad_run, tmp_path):
    run, name = bad_run
    (run / "RobotZZ.dat").write_bytes((run / f"Robot{name}.dat").read_bytes())
    done = run_on("plot_trajectories", run, tmp_path)
    assert_one_line_error(done, "RobotZZ.dat", "not in run.cfg")


def test_not_a_directory(run_dir, tmp_path):
    done = run_on("plot_trajectories", run_dir / "run.cfg", tmp_path)
    assert_one_line_error(done, "not a directory")


def test_plot_potential_bad_config(tmp_path):
    cfg = tmp_path / "bad.cfg"
    cfg.write_text("this is not libconfig\n")
    done = run_script("plot_potential", cfg, "-o", tmp_path / "p.png")
    assert_one_line_error(done, "bad.cfg", "not a valid libconfig file")
    cfg.write_text('potential = { type = "harmonic"; target = [0.0, 0.0]; };\n'
                   'robots = ( { name = "A"; position = [1.0, 1.0]; } );\n')
    done = run_script("plot_potential", cfg, "-o", tmp_path / "p.png")
    assert_one_line_error(done, "potential.type must be", "harmonic")
    cfg.write_text('simulation = { t_end = 1.0; steps = 10; };\n')
    done = run_script("plot_potential", cfg, "-o", tmp_path / "p.png")
    assert_one_line_error(done, "no 'potential' group")


@pytest.mark.parametrize("script", ["plot_trajectories", "plot_formation", "plot_potential",
                                    "compare_runs"])
def test_unknown_output_format(script, run_dir, tmp_path):
    args = [run_dir, run_dir] if script == "compare_runs" else [run_dir]
    done = run_script(script, *args, "-o", tmp_path / "out.jpgx")
    assert_one_line_error(done, "unknown output format", ".jpgx")


def test_animate_rejects_image_format(run_dir, tmp_path):
    done = run_script("animate", run_dir, "-o", tmp_path / "out.png")
    assert_one_line_error(done, "unknown output format", ".gif")
