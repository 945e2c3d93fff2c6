"""Bad inputs: every command exits 1 with one line saying what is wrong (no traceback)."""

from __future__ import annotations

import pytest

from conftest import COMMANDS, copy_run, robot_names, run_command

def run_on(command, run, tmp_path):
    """Run one command on a (bad) run, writing into tmp_path."""
    ext = ".gif" if command == "animate" else ".png"
    args = [run, run] if command == "compare" else [run]
    return run_command(command, *args, "-o", tmp_path / f"out{ext}")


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


@pytest.mark.parametrize("command", COMMANDS)
def test_empty_dir(command, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    done = run_on(command, empty, tmp_path)
    if command == "potential":
        assert_one_line_error(done, "neither Robot*.dat files, trajectory.h5 nor run.cfg")
    else:
        assert_one_line_error(done, "no Robot*.dat data files and no trajectory.h5")


@pytest.mark.parametrize("command", COMMANDS)
def test_missing_dir(command, tmp_path):
    done = run_on(command, tmp_path / "does_not_exist", tmp_path)
    assert_one_line_error(done, "does_not_exist")


def test_truncated_row_in_the_middle(bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    lines = f.read_text().splitlines(keepends=True)
    k = len(lines) // 2
    lines[k] = " ".join(lines[k].split()[:3]) + "\n"
    f.write_text("".join(lines))
    done = run_on("trajectories", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", f"line {k + 1} has 3 fields",
                          "truncated or ragged")


def test_non_numeric_row(bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    lines = f.read_text().splitlines(keepends=True)
    lines[-2] = "0.5 1 2 x 4\n"
    f.write_text("".join(lines))
    done = run_on("formation", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "not numeric")


@pytest.mark.parametrize("command", COMMANDS)
def test_file_of_another_format(command, bad_run, tmp_path):
    """The 2005 program's files: the same columns, but no apfsim header."""
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    f.write_text("".join(line for line in f.read_text().splitlines(keepends=True)
                         if not line.startswith("#")))
    done = run_on(command, run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "not an apfsim data file")


def test_other_columns(bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    f.write_text(f.read_text().replace("# columns: t x vx y vy", "# columns: t x y vx vy"))
    done = run_on("trajectories", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "columns")


def test_binary_file(bad_run, tmp_path):
    run, name = bad_run
    (run / f"Robot{name}.dat").write_bytes(bytes(range(256)) * 8)
    done = run_on("trajectories", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "not an apfsim data file")


def test_header_only(bad_run, tmp_path):
    run, name = bad_run
    f = run / f"Robot{name}.dat"
    f.write_text("".join(line for line in f.read_text().splitlines(keepends=True)
                         if line.startswith("#")))
    done = run_on("trajectories", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "no data rows")


def test_empty_data_file(bad_run, tmp_path):
    run, name = bad_run
    (run / f"Robot{name}.dat").write_bytes(b"")
    done = run_on("formation", run, tmp_path)
    assert_one_line_error(done, f"Robot{name}.dat", "empty file")


@pytest.mark.parametrize("command", COMMANDS)
def test_missing_run_cfg(command, bad_run, tmp_path):
    run, _ = bad_run
    (run / "run.cfg").unlink()
    done = run_on(command, run, tmp_path)
    assert_one_line_error(done, "no run.cfg")


def test_broken_run_cfg(bad_run, tmp_path):
    run, _ = bad_run
    (run / "run.cfg").write_text("simulation = { t_end = ; };\n")
    done = run_on("trajectories", run, tmp_path)
    assert_one_line_error(done, "run.cfg", "not a valid libconfig file")


def test_run_cfg_of_another_run(bad_run, tmp_path):
    run, name = bad_run
    (run / f"Robot{name}.dat").rename(run / "RobotZZ.dat")
    done = run_on("trajectories", run, tmp_path)
    assert_one_line_error(done, f"robot {name} of run.cfg has no file Robot{name}.dat")


def test_extra_robot_file(bad_run, tmp_path):
    run, name = bad_run
    (run / "RobotZZ.dat").write_bytes((run / f"Robot{name}.dat").read_bytes())
    done = run_on("trajectories", run, tmp_path)
    assert_one_line_error(done, "RobotZZ.dat", "not in run.cfg")


def test_not_a_directory(run_dir, tmp_path):
    done = run_on("trajectories", run_dir / "run.cfg", tmp_path)
    assert_one_line_error(done, "not a directory")


def test_run_cfg_not_resolved(bad_run, tmp_path):
    """run.cfg must hold every key: apfsim_plot knows no defaults of its own."""
    run, _ = bad_run
    text = (run / "run.cfg").read_text()
    assert "  kappa = " in text
    (run / "run.cfg").write_text("".join(ln for ln in text.splitlines(keepends=True)
                                         if not ln.startswith("  kappa = ")))
    done = run_on("trajectories", run, tmp_path)
    assert_one_line_error(done, "run.cfg", "potential.kappa is missing",
                          "not a resolved configuration")


def test_potential_bad_config(apfsim_tool, tmp_path):
    """A config file is resolved by apfsim --check; its complaints are passed on."""
    cfg = tmp_path / "bad.cfg"
    cfg.write_text("this is not libconfig\n")
    done = run_command("potential", cfg, "-o", tmp_path / "p.png")
    assert_one_line_error(done, "bad.cfg", "apfsim --check refused it", "syntax error")
    cfg.write_text('potential = { type = "harmonic"; target = [0.0, 0.0]; };\n'
                   'robots = ( { name = "A"; position = [1.0, 1.0]; } );\n')
    done = run_command("potential", cfg, "-o", tmp_path / "p.png")
    assert_one_line_error(done, "potential.type", "harmonic", "simulation.t_end")
    cfg.write_text('simulation = { t_end = 1.0; steps = 10; };\n')
    done = run_command("potential", cfg, "-o", tmp_path / "p.png")
    assert_one_line_error(done, "potential.type: missing required key")


def test_config_without_apfsim(tmp_path, run_dir, monkeypatch):
    """Without an apfsim program a config file is read as it is: a run.cfg works, a
    config that leaves keys to their defaults is refused, naming the key."""
    from apfsim_plot import params
    from apfsim_plot.cli import ApfsimError
    monkeypatch.setattr(params, "find_apfsim", lambda explicit=None: None)
    cfg = tmp_path / "copy.cfg"
    cfg.write_text((run_dir / "run.cfg").read_text())
    assert params.load_params(cfg).names == robot_names(run_dir)
    cfg.write_text('simulation = { t_end = 1.0; steps = 10; };\n'
                   'potential = { type = "quadratic"; };\n'
                   'robots = ( { name = "A"; position = [1.0, 1.0]; } );\n')
    with pytest.raises(ApfsimError, match="copy.cfg: no 'control' group .*not a resolved"):
        params.load_params(cfg)


def test_bad_apfsim_option(run_dir, tmp_path):
    done = run_command("potential", run_dir / "run.cfg", "-o", tmp_path / "p.png",
                       "--apfsim", tmp_path / "nothing")
    assert_one_line_error(done, "nothing", "not an executable apfsim program")


@pytest.mark.parametrize("command", ["trajectories", "formation", "potential", "compare"])
def test_unknown_output_format(command, run_dir, tmp_path):
    args = [run_dir, run_dir] if command == "compare" else [run_dir]
    done = run_command(command, *args, "-o", tmp_path / "out.jpgx")
    assert_one_line_error(done, "unknown output format", ".jpgx")


def test_animate_rejects_image_format(run_dir, tmp_path):
    done = run_command("animate", run_dir, "-o", tmp_path / "out.png")
    assert_one_line_error(done, "unknown output format", ".gif")
