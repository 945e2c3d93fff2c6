"""An interrupted text run (files cut inside their last row, files a row apart) is read
up to the rows every robot has, with one warning; every command plots it. A run of
generated robots lists them in robots.dat and edges.dat, which the reader uses."""

from __future__ import annotations

import numpy as np
import pytest

from apfsim_plot.cli import ApfsimWarning
from apfsim_plot.reader import open_run
from conftest import COMMANDS, assert_image, copy_run, read_cfg, read_dat, robot_names, \
    run_command


def cut_inside_last_row(path, nbytes: int = 7):
    data = path.read_bytes()
    last = data.rstrip(b"\n").rfind(b"\n") + 1          # start of the last row
    assert len(data) - nbytes > last, "the cut must fall inside the last row"
    path.write_bytes(data[: len(data) - nbytes])


@pytest.fixture
def cut_run(run_dir, tmp_path):
    """A copy of the run with its second robot's file cut inside its last row."""
    dst = copy_run(run_dir, tmp_path / "cut")
    name = robot_names(dst)[1]
    cut_inside_last_row(dst / f"Robot{name}.dat")
    return dst, name


def test_reader_drops_the_partial_row(cut_run, run_dir):
    run, name = cut_run
    full = {n: read_dat(run_dir / f"Robot{n}.dat") for n in robot_names(run_dir)}
    rows = len(full[name]) - 1
    lines = (run / f"Robot{name}.dat").read_text().count("\n")
    with pytest.warns(ApfsimWarning, match=rf"interrupted run\? 1 of 3 data files end in an "
                                           rf"incomplete line .* Robot{name}\.dat line "
                                           rf"{lines + 1}.*using the {rows} rows"):
        r = open_run(run)
    assert r.n_rows == rows
    for i, (n, d) in enumerate(full.items()):
        assert np.array_equal(r.t, d[:rows, 0])
        assert np.array_equal(r.q[:, i], d[:rows][:, [1, 3]])
        assert np.array_equal(r.v[:, i], d[:rows][:, [2, 4]])
    assert r.stopped_early


def test_every_file_cut_differently(run_dir, tmp_path):
    run = copy_run(run_dir, tmp_path / "cut_all")
    names = robot_names(run)
    full = {n: read_dat(run_dir / f"Robot{n}.dat") for n in names}
    # A: cut inside its last row; B: the whole last row gone (the file ends cleanly one
    # row short); C: cut inside the row before its last.
    cut_inside_last_row(run / f"Robot{names[0]}.dat", 3)
    b = run / f"Robot{names[1]}.dat"
    text = b.read_text()
    b.write_text(text[: text.rstrip("\n").rfind("\n") + 1])
    c = run / f"Robot{names[2]}.dat"
    text = c.read_text()
    last = text.rstrip("\n").rfind("\n")
    c.write_text(text[: text[:last].rfind("\n") + 6])
    rows = len(full[names[0]]) - 2
    with pytest.warns(ApfsimWarning) as record:
        r = open_run(run)
    assert len(record) == 1, [str(w.message) for w in record]
    msg = str(record[0].message)
    assert "2 of 3 data files end in an incomplete line" in msg
    assert f"using the {rows} rows every robot has" in msg
    assert r.n_rows == rows
    assert np.array_equal(r.q, np.stack([full[n][:rows][:, [1, 3]] for n in names], axis=1))


def test_only_the_partial_row(run_dir, tmp_path):
    """A file cut inside its first row has no complete row: nothing to plot."""
    from apfsim_plot.cli import ApfsimError
    run = copy_run(run_dir, tmp_path / "cut_first")
    name = robot_names(run)[0]
    f = run / f"Robot{name}.dat"
    lines = f.read_text().splitlines(keepends=True)
    header = [ln for ln in lines if ln.startswith("#")]
    f.write_text("".join(header) + lines[len(header)][:10])
    with pytest.raises(ApfsimError, match=f"Robot{name}.dat: no complete data rows"):
        open_run(run)


def test_first_robot_cut_mid_row_plots(run_dir, tmp_path):
    """What SIGKILL leaves: RobotA.dat (the first robot's) ends inside a row. The run
    plots (exit 0), with one warning naming the file, the line and the byte of the cut,
    and the figure holds the rows every robot has."""
    run = copy_run(run_dir, tmp_path / "cut_a")
    name = robot_names(run)[0]
    path = run / f"Robot{name}.dat"
    cut_inside_last_row(path, 11)
    size = path.stat().st_size
    out = tmp_path / "a.png"
    done = run_command("trajectories", run, "-o", out)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "warning: " in lines[0], lines
    assert f"Robot{name}.dat line" in lines[0] and f"(cut at byte {size})" in lines[0], lines[0]
    assert_image(out)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_plots_a_cut_run(command, cut_run, tmp_path):
    run, name = cut_run
    out = tmp_path / ("out.gif" if command == "animate" else "out.png")
    args = [run, run] if command == "compare" else [run]
    # (at a low resolution: what is checked is the warning and that a figure is drawn;
    # the default resolution's figures of this run are test_outputs.py's)
    coarse = ["--grid", "100", "--surface-grid", "30"] if command == "potential" else []
    done = run_command(command, *args, "-o", out, "--dpi", "50", *coarse)
    assert done.returncode == 0, done.stderr
    lines = done.stderr.strip().splitlines()
    assert lines and all(f"apfsim_plot {command}: warning: " in ln for ln in lines), lines
    assert f"Robot{name}.dat" in lines[0] and "incomplete line" in lines[0]
    assert "Traceback" not in done.stderr
    assert_image(out)


GENERATED = """\
robots = { layout = "grid"; rows = 2; cols = 3; spacing = 0.5; origin = [-3.0, -3.5];
           velocity = [0.0, 0.0]; mass = 2.0; };
"""


def test_generated_robots_from_robots_dat(run_dir, tmp_path):
    """run.cfg keeps generator groups (issue 8); robots.dat and edges.dat hold what was
    generated, and the reader takes the robots and edges from them."""
    cfg = (run_dir / "run.cfg").read_text()
    start = cfg.index("robots = (")
    end = cfg.index(");", start) + 2
    cfg = cfg[:start] + GENERATED + cfg[end:]
    cfg = cfg.replace('edges = "complete";', 'edges = { type = "radius"; radius = 0.6; };')
    run = tmp_path / "generated"
    run.mkdir()
    (run / "run.cfg").write_text(cfg)
    names = [f"r{k}" for k in range(6)]
    p0 = np.array([[-3.0 + 0.5 * (k % 3), -3.5 + 0.5 * (k // 3)] for k in range(6)])
    with open(run / "robots.dat", "w") as fh:
        fh.write("# name x y vx vy mass\n")
        for n, (x, y) in zip(names, p0):
            fh.write(f"{n} {float(x)!r} {float(y)!r} 0 0 2\n")
    edges = [(0, 1), (0, 3), (1, 2), (1, 4), (2, 5), (3, 4), (4, 5)]
    rest = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5001]
    with open(run / "edges.dat", "w") as fh:
        fh.write("# name_i name_j rest_length\n")
        for (i, j), d in zip(edges, rest):
            fh.write(f"{names[i]} {names[j]} {d!r}\n")
    t = np.linspace(0.0, 1.0, 11)
    for k, n in enumerate(names):
        rows = np.column_stack([t, p0[k, 0] + t, np.ones_like(t), p0[k, 1] + t * k / 10,
                                np.full_like(t, k / 10)])
        with open(run / f"Robot{n}.dat", "w") as fh:
            fh.write(f"# apfsim 0.1.0\n# config: grid.cfg\n# robot: {n} (index {k} of 6)\n"
                     f"# columns: t x vx y vy\n")
            np.savetxt(fh, rows, fmt="%.17g")
    assert "layout" in read_cfg(run / "run.cfg")["robots"]
    r = open_run(run)
    assert r.names == names
    assert np.array_equal(r.params.edges, edges)
    assert np.array_equal(r.params.rest_lengths, rest)
    assert np.array_equal(r.params.masses, np.full(6, 2.0))
    assert np.array_equal(r.params.positions, p0)
    from apfsim_plot import formation
    s = formation.formation_series(r, max_points=0)
    q = r.q
    want = np.array([[np.hypot(*(q[k, i] - q[k, j])) - d for (i, j), d in zip(edges, rest)]
                     for k in range(len(t))])
    np.testing.assert_allclose(s["edge_error"], want, rtol=0, atol=1e-15)
    out = tmp_path / "f.png"
    done = run_command("formation", run, "-o", out)
    assert done.returncode == 0, done.stderr
    assert_image(out)
