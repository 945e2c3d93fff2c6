"""`apfsim_plot energy`: the energy budget of a run's diagnostics.dat. The lines drawn are
the file's columns (read here independently), the balance E + dissipated - work is drawn
by the law of run.cfg, and bad inputs are one-line errors."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import assert_image, copy_run, run_command

COLUMNS = ("t E dissipation dissipated max_edge_error min_obstacle_clearance "
           "min_workspace_clearance centroid_distance input_power input_work budget_residual")


def read_columns(path) -> dict:
    """diagnostics.dat by the names of its "# columns:" line, read without apfsim_plot."""
    lines = path.read_text().splitlines()
    names = next(ln for ln in lines if ln.startswith("# columns:")).split(":", 1)[1].split()
    rows = np.array([[float(v) for v in ln.split()] for ln in lines if ln and ln[0] != "#"])
    return {name: rows[:, k] for k, name in enumerate(names)}


def one_line_error(done, *needles):
    assert done.returncode == 1, (done.returncode, done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert lines[0].startswith("apfsim_plot energy: error: "), lines[0]
    for needle in needles:
        assert needle in lines[0], f"{needle!r} not in {lines[0]!r}"


def test_lines_are_the_columns(run_dir):
    import matplotlib.pyplot as plt

    from apfsim_plot import energy
    from apfsim_plot.reader import read_diagnostics
    d = read_diagnostics(run_dir)
    ref = read_columns(run_dir / "diagnostics.dat")
    assert d.law == "normalized" and d.n_rows == len(ref["t"]) > 1
    fig, info = energy.plot(d)
    try:
        lines = {ln.get_gid(): ln for ax in fig.axes for ln in ax.get_lines()}
        assert set(lines) == {"E", "dissipated", "input_work", "balance", "residual"}
        for gid in ("E", "dissipated", "input_work"):
            assert np.array_equal(lines[gid].get_xdata(), ref["t"])
            assert np.array_equal(lines[gid].get_ydata(), ref[gid])
        assert np.array_equal(lines["balance"].get_ydata(),
                              ref["E"] + ref["dissipated"] - ref["input_work"])
        positive = np.abs(ref["budget_residual"]) > 0
        assert np.array_equal(lines["residual"].get_xdata(), ref["t"][positive])
        assert np.array_equal(lines["residual"].get_ydata(),
                              np.abs(ref["budget_residual"][positive]))
    finally:
        plt.close(fig)


def test_gradient_law_has_no_work_line(run_dir, tmp_path):
    """With the gradient law E holds k_f phi: no input work drawn, balance E + dissipated."""
    import matplotlib.pyplot as plt

    from apfsim_plot import energy
    from apfsim_plot.reader import read_diagnostics
    run = copy_run(run_dir, tmp_path / "gradient")
    cfg = (run / "run.cfg").read_text()
    assert 'law = "normalized";' in cfg
    (run / "run.cfg").write_text(cfg.replace('law = "normalized";', 'law = "gradient";'))
    d = read_diagnostics(run)
    fig, info = energy.plot(d)
    try:
        gids = {ln.get_gid() for ax in fig.axes for ln in ax.get_lines()}
        assert "input_work" not in gids and not info["normalized"]
        assert np.array_equal(info["balance"], d["E"] + d["dissipated"])
    finally:
        plt.close(fig)


def test_command_writes_the_image(run_dir, tmp_path):
    out = tmp_path / "energy.png"
    done = run_command("energy", run_dir, "-o", out)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    n = len(read_columns(run_dir / "diagnostics.dat")["t"])
    assert done.stdout.startswith(f"wrote {out}: {n} rows, t = 0 .. ")
    assert_image(out)
    # the file itself as RUN
    done = run_command("energy", run_dir / "diagnostics.dat", "-o", tmp_path / "energy.svg")
    assert done.returncode == 0, done.stderr
    assert b"<svg" in (tmp_path / "energy.svg").read_bytes()[:4096]


def test_cut_last_line_is_dropped_with_a_warning(run_dir, tmp_path):
    run = copy_run(run_dir, tmp_path / "cut")
    f = run / "diagnostics.dat"
    text = f.read_text()
    n = len(read_columns(f)["t"])
    f.write_text(text[:-20])
    out = tmp_path / "cut.png"
    done = run_command("energy", run, "-o", out)
    assert done.returncode == 0, done.stderr
    assert "apfsim_plot energy: warning: diagnostics.dat: line" in done.stderr
    assert f"{n - 1} rows" in done.stdout
    assert_image(out)


@pytest.mark.parametrize("break_it, needles", [
    (lambda run: (run / "diagnostics.dat").unlink(), ["no diagnostics.dat"]),
    (lambda run: (run / "run.cfg").unlink(), ["no run.cfg"]),
    (lambda run: (run / "diagnostics.dat").write_text(
        (run / "diagnostics.dat").read_text().replace(COLUMNS, "t E dissipated")),
     ["diagnostics.dat: columns are 't E dissipated'"]),
    (lambda run: (run / "diagnostics.dat").write_text(
        "".join(ln for ln in (run / "diagnostics.dat").read_text().splitlines(keepends=True)
                if ln.startswith("#"))), ["diagnostics.dat: no data rows"]),
    (lambda run: (run / "diagnostics.dat").write_text(
        (run / "diagnostics.dat").read_text().replace("\n0 ", "\n0 x ", 1)),
     ["diagnostics.dat: line", "expected 11 numbers"]),
    (lambda run: (run / "run.cfg").write_text(
        (run / "run.cfg").read_text().replace('law = "normalized";', 'law = "other";')),
     ["run.cfg: control.law", "'other'"]),
], ids=["no_diagnostics", "no_run_cfg", "other_columns", "header_only", "ragged_row", "bad_law"])
def test_bad_inputs(run_dir, tmp_path, break_it, needles):
    run = copy_run(run_dir, tmp_path / "bad")
    break_it(run)
    one_line_error(run_command("energy", run, "-o", tmp_path / "out.png"), *needles)


def test_missing_dir(tmp_path):
    one_line_error(run_command("energy", tmp_path / "does_not_exist"), "does_not_exist",
                   "no such file or directory")
