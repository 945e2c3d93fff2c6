"""A 10^5-robot HDF5 run plots without reading all of /state at once.

The file is a schema fixture (apfsim does not write HDF5 yet): a 400 x 250 grid of robots
(robots = { layout = "grid"; ... } and edges = { type = "radius"; ... } in its config, as
issue 8 keeps them), moving on closed-form paths, so that what the reader computes can be
checked against the formulas. Every read of /state is recorded (h5py instrumented), and
the peak of memory allocated (tracemalloc) and of the commands' resident size measured.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tracemalloc

import h5py
import numpy as np
import pytest

from conftest import CONFIGS, assert_image, resolved_config, write_hdf5_run

NX, NY, SPACING = 400, 250, 0.004
N = NX * NY
T = 81
T_END = 4.0
X0, Y0 = -3.2, -3.8
STATE_BYTES = T * N * 4 * 8


def exact_states(a: int, b: int) -> np.ndarray:
    """States of rows a..b-1: x = x0 + s, y = y0 + s / 2 + 0.01 sin(3 t + k / N), s = t/4."""
    t = np.linspace(0.0, T_END, T)[a:b, None]
    k = np.arange(N)[None, :]
    x0 = X0 + SPACING * (k % NX)
    y0 = Y0 + SPACING * (k // NX)
    out = np.empty((b - a, N, 4))
    out[..., 0] = x0 + t / T_END
    out[..., 1] = 1.0 / T_END
    out[..., 2] = y0 + 0.5 * t / T_END + 0.01 * np.sin(3 * t + k / N)
    out[..., 3] = 0.5 / T_END + 0.03 * np.cos(3 * t + k / N)
    return out


def grid_edges():
    k = np.arange(N).reshape(NY, NX)
    right = np.stack([k[:, :-1].ravel(), k[:, 1:].ravel()], axis=1)
    up = np.stack([k[:-1, :].ravel(), k[1:, :].ravel()], axis=1)
    e = np.concatenate([right, up])
    return e[np.lexsort((e[:, 1], e[:, 0]))]


@pytest.fixture(scope="module")
def big_h5(tmp_path_factory, apfsim_tool):
    base = tmp_path_factory.mktemp("lazy")
    cfg = (CONFIGS / "case2_navigation.cfg").read_text()
    cfg = resolved_config(apfsim_tool, cfg.replace("t_end = 8.0; steps = 16000",
                                                   f"t_end = {T_END}; steps = 80"), base,
                          "grid.cfg")
    start = cfg.index("robots = (")
    end = cfg.index(");", start) + 2
    cfg = (cfg[:start] + f'robots = {{ layout = "grid"; rows = {NY}; cols = {NX}; '
           f'spacing = {SPACING}; origin = [{X0}, {Y0}]; velocity = [0.0, 0.0]; '
           f'mass = 1.0; }};\n' + cfg[end:])
    cfg = cfg.replace('edges = "complete";', 'edges = { type = "radius"; radius = 0.005; };')
    cfg = cfg.replace("rest_length = 1.0;", f"rest_length = {SPACING};")
    edges = grid_edges()
    path = base / "run" / "trajectory.h5"
    write_hdf5_run(path, cfg, [f"r{k}" for k in range(N)], np.linspace(0.0, T_END, T),
                   exact_states, np.ones(N), edges, np.full(len(edges), SPACING),
                   config_file="grid.cfg", chunk_rows=8, chunk_robots=8192)
    assert path.stat().st_size >= STATE_BYTES
    return path


@pytest.fixture
def state_reads(monkeypatch):
    """Sizes (in values) of every read of /state, through any h5py entry point."""
    reads = []
    getitem, read_direct, array = (h5py.Dataset.__getitem__, h5py.Dataset.read_direct,
                                   h5py.Dataset.__array__)

    def spy_getitem(self, *args, **kw):
        out = getitem(self, *args, **kw)
        if self.name == "/state":
            reads.append(int(np.size(out)))
        return out

    def spy_read_direct(self, dest, *args, **kw):
        if self.name == "/state":
            reads.append(int(np.size(dest)))
        return read_direct(self, dest, *args, **kw)

    def spy_array(self, *args, **kw):
        if self.name == "/state":
            reads.append(int(np.prod(self.shape)))
        return array(self, *args, **kw)

    monkeypatch.setattr(h5py.Dataset, "__getitem__", spy_getitem)
    monkeypatch.setattr(h5py.Dataset, "read_direct", spy_read_direct)
    monkeypatch.setattr(h5py.Dataset, "__array__", spy_array)
    return reads


def test_reader_reads_state_a_block_at_a_time(big_h5, state_reads):
    from apfsim_plot import compare, formation, scene, trajectories
    from apfsim_plot.reader import open_run

    tracemalloc.start()
    try:
        run = open_run(big_h5.parent)
        assert (run.format, run.n_rows, run.n_robots) == ("hdf5", T, N)
        assert run.case == "grid" and run.params.n_edges == len(grid_edges())
        rows, robots, paths = trajectories.trajectory_arrays(run, 2000, 1000)
        points = scene.run_points(run)
        s = formation.formation_series(run, 0)
        d = compare.position_difference(run, run)
        one = run.positions(None, [12345])             # one robot's whole trajectory
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    run.close()

    # What was read is right (the closed-form states), row by row (the whole run's
    # states and temporaries, a gigabyte, cost more in page faults than in arithmetic).
    assert len(robots) == 1000 and np.array_equal(robots, np.arange(0, N, 100))
    assert points.shape[1] == 2
    e = grid_edges()
    i, j = e[:, 0].copy(), e[:, 1].copy()
    want_paths, want_one = np.empty((T, len(robots), 2)), np.empty((T, 2))
    dmax, dmin, emax = np.empty(T), np.empty(T), np.empty(T)
    for r in range(T):
        row = exact_states(r, r + 1)[0]
        want_paths[r], want_one[r] = row[robots][:, [0, 2]], row[12345, [0, 2]]
        x, y = row[:, 0].copy(), row[:, 2].copy()
        dist = np.hypot(x - 2.5, y - 2.5)            # the target, case 2's
        dmax[r], dmin[r] = dist.max(), dist.min()
        err = np.hypot(x[i] - x[j], y[i] - y[j]) - SPACING
        emax[r] = np.abs(err).max()
    assert np.array_equal(paths, want_paths[rows])
    assert np.array_equal(one[:, 0], want_one)
    np.testing.assert_allclose(s["distance_stats"]["max"], dmax, rtol=1e-15)
    np.testing.assert_allclose(s["distance_stats"]["min"], dmin, rtol=1e-15)
    np.testing.assert_allclose(s["edge_stats"]["max"], emax, rtol=0, atol=1e-15)
    assert np.all(d["max"] == 0) and d["interpolated"] is None and d["diff"] is None

    # And it was read a block at a time: no read of more than 1/8 of /state, and the
    # peak of memory allocated well below the size of /state.
    total = T * N * 4
    assert state_reads, "no read of /state was recorded"
    assert max(state_reads) <= total // 8, (max(state_reads), total)
    assert peak < STATE_BYTES / 3, f"peak {peak / 1e6:.0f} MB for a {STATE_BYTES / 1e6:.0f} MB /state"


# Runs commands of apfsim_plot, each in a process of its own forked from this one, which
# imported matplotlib, h5py and apfsim_plot once (a process started per command paid
# those imports again, a second or more each). A request on stdin is a JSON list:
# [args, out, hwm]; the child sends its stdout and stderr to out, runs
# `python -m apfsim_plot ARGS` (with no args: only opens the run given in $RUN), and
# writes its peak resident size to hwm: VmHWM, which a forked child inherits, reset to
# its resident size at the fork (/proc/self/clear_refs, 5), so that it is the peak of
# this command alone. The exit status comes back as a line on stdout.
PEAK_RSS = """\
import json, os, runpy, sys, traceback
import h5py, matplotlib.pyplot, apfsim_plot.__main__
from apfsim_plot.reader import open_run
for request in sys.stdin:
    args, out, hwm = json.loads(request)
    pid = os.fork()
    if pid == 0:
        code = 1
        try:
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")
            fd = os.open(out, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            if args:
                sys.argv = ["apfsim_plot"] + args
                try:
                    runpy.run_module("apfsim_plot", run_name="__main__", alter_sys=True)
                    code = 0
                except SystemExit as exc:
                    code = exc.code if isinstance(exc.code, int) else (exc.code is not None)
            else:
                open_run(os.environ["RUN"])
                code = 0
            with open("/proc/self/status") as f:
                kb = next(line.split()[1] for line in f if line.startswith("VmHWM:"))
            with open(hwm, "w") as f:
                f.write(kb)
        except BaseException:
            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    print(os.waitstatus_to_exitcode(os.waitpid(pid, 0)[1]), flush=True)
"""


@pytest.fixture(scope="module")
def peak_rss_kb(big_h5):
    """A function (args, tmp_path) -> (exit status, stderr and stdout, peak resident size
    in kB) of a command run by PEAK_RSS (one server for the module's commands)."""
    env = dict(os.environ, MPLBACKEND="Agg", RUN=str(big_h5))
    server = subprocess.Popen([sys.executable, "-c", PEAK_RSS], env=env, text=True,
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE)

    def run(args, tmp_path):
        out, hwm = tmp_path / "output", tmp_path / "hwm"
        server.stdin.write(json.dumps([list(map(str, args)), str(out), str(hwm)]) + "\n")
        server.stdin.flush()
        code = int(server.stdout.readline())
        text = out.read_text()
        assert hwm.exists() or code != 0, text
        return code, text, int(hwm.read_text()) if hwm.exists() else -1

    yield run
    server.stdin.close()
    assert server.wait(timeout=60) == 0


# (at a low resolution, and 2 frames: what is checked here is memory, the figures' pixels
# in test_outputs.py; drawing 10^5 robots' paths at the default resolutions was half the
# commands' time)
COMMAND_ARGS = {
    "trajectories": ["--dpi", "40"],
    "formation": ["--dpi", "40"],
    "potential": ["--grid", "120", "--surface-grid", "40", "--dpi", "40"],
    "animate": ["--max-frames", "2", "--grid", "60", "--dpi", "40"],
    "compare": ["--dpi", "40"],
}


@pytest.fixture(scope="module")
def opened_rss_kb(peak_rss_kb, tmp_path_factory):
    """The peak resident size of the process that only opens the 10^5-robot run (measured
    once for every command below)."""
    code, err, base = peak_rss_kb([], tmp_path_factory.mktemp("opened"))
    assert code == 0, err
    return base


@pytest.mark.parametrize("command", list(COMMAND_ARGS))
def test_commands_on_a_huge_run(command, big_h5, peak_rss_kb, opened_rss_kb, tmp_path):
    """Each command plots the 10^5-robot run; its peak resident size stays below that of
    the process that only opens the run plus 60% of /state (reading /state whole would
    add all of it; measured here: 17 to 92 MB above the baseline for a 247 MB /state)."""
    base = opened_rss_kb
    out = tmp_path / ("big.gif" if command == "animate" else "big.png")
    args = [big_h5, big_h5] if command == "compare" else [big_h5]
    code, err, rss = peak_rss_kb([command, *args, "-o", out, *COMMAND_ARGS[command]],
                                 tmp_path)
    assert code == 0, err
    assert_image(out)
    limit = base + 0.6 * STATE_BYTES / 1024
    assert rss < limit, (f"{command}: peak RSS {rss / 1024:.0f} MB, the run opened "
                         f"{base / 1024:.0f} MB, /state {STATE_BYTES / 2**20:.0f} MB")
    print(f"{command}: peak RSS {rss / 1024:.0f} MB (opening the run: {base / 1024:.0f} "
          f"MB; /state: {STATE_BYTES / 2**20:.0f} MB)")
