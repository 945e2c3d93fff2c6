"""The HDF5 run of issue 9, read through the same reader as the text run.

apfsim does not write HDF5 yet: the files here are schema fixtures (conftest's
write_hdf5_run), holding the numbers of a real text run."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest

from apfsim_plot.cli import ApfsimError, ApfsimWarning
from apfsim_plot.reader import open_run
from conftest import copy_run, run_command


def test_same_run_in_both_formats(run_dir, h5_dir):
    a, b = open_run(run_dir), open_run(h5_dir)
    assert (a.format, b.format) == ("text", "hdf5")
    assert a.names == b.names and a.case == b.case == "case2_navigation"
    assert np.array_equal(a.t, b.t)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.v, b.v)
    pa, pb = a.params, b.params
    for key in ("positions", "velocities", "masses", "edges", "rest_lengths", "target"):
        assert np.array_equal(getattr(pa, key), getattr(pb, key)), key
    for key in ("potential", "kappa", "t_start", "t_end", "law", "gradient", "coupling",
                "integrator"):
        assert getattr(pa, key) == getattr(pb, key), key
    assert [(o.radius, tuple(o.center)) for o in pa.obstacles] == \
        [(o.radius, tuple(o.center)) for o in pb.obstacles]
    assert pb.workspace.radius == pa.workspace.radius
    # Selections of rows and robots, in any order, read what the whole array holds.
    rows, robots = [5, 0, 5, len(a.t) - 1], [2, 0]
    assert np.array_equal(b.states(rows, robots)[..., [0, 2]], a.q[rows][:, robots])
    assert np.array_equal(b.positions(slice(3, None, 7)), a.q[3::7])
    b.close()


def test_fixed_length_names(run_dir, tmp_path):
    """/robots/name as fixed-length byte strings reads like variable-length ones."""
    h5 = tmp_path / "trajectory.h5"
    from conftest import text_run_to_hdf5
    text_run_to_hdf5(run_dir, h5)
    with h5py.File(h5, "a") as f:
        names = [n.encode() for n in f["robots/name"].asstr()[()]]
        del f["robots/name"]
        f["robots/name"] = np.array(names, dtype="S8")
        f.attrs["columns"] = "x vx y vy"
    assert open_run(h5).names == open_run(run_dir).names


@pytest.fixture
def h5_copy(h5_dir, tmp_path):
    dst = tmp_path / "h5"
    shutil.copytree(h5_dir, dst)
    return dst / "trajectory.h5"


@pytest.mark.parametrize("name", ["time", "state", "robots/name", "robots/mass",
                                  "formation/edges", "formation/rest_length"])
def test_missing_dataset(h5_copy, tmp_path, name):
    with h5py.File(h5_copy, "a") as f:
        del f[name]
    done = run_command("trajectories", h5_copy, "-o", tmp_path / "t.png")
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and f"trajectory.h5: no dataset /{name}" in lines[0]


@pytest.mark.parametrize("attr, needle", [("config", "no attribute config"),
                                          ("columns", "no attribute columns"),
                                          ("apfsim_version", "no attribute apfsim_version")])
def test_missing_attribute(h5_copy, attr, needle):
    with h5py.File(h5_copy, "a") as f:
        del f.attrs[attr]
    with pytest.raises(ApfsimError, match=needle):
        open_run(h5_copy)


def test_other_columns(h5_copy):
    with h5py.File(h5_copy, "a") as f:
        f.attrs["columns"] = np.array(["x", "y", "vx", "vy"], dtype=h5py.string_dtype())
    with pytest.raises(ApfsimError, match="columns are 'x y vx vy', expected 'x vx y vy'"):
        open_run(h5_copy)


def test_bad_shapes(h5_copy):
    with h5py.File(h5_copy, "a") as f:
        n = f["state"].shape[1]
        del f["robots/mass"]
        f["robots/mass"] = np.ones(n + 1)
    with pytest.raises(ApfsimError, match="robots/mass"):
        open_run(h5_copy)
    with h5py.File(h5_copy, "a") as f:
        del f["robots/mass"]
        f["robots/mass"] = np.ones(n)
        e = f["formation/edges"][()]
        e[0, 1] = n
        f["formation/edges"][...] = e
    with pytest.raises(ApfsimError, match="outside 0..2"):
        open_run(h5_copy)


def test_config_of_the_file(h5_copy):
    """The parameters come from the file's own config attribute (not a run.cfg beside)."""
    (h5_copy.parent / "run.cfg").unlink()
    with h5py.File(h5_copy, "a") as f:
        f.attrs["config"] = f.attrs["config"].replace("kappa = 1.6;", "kappa = 2.5;")
    assert open_run(h5_copy.parent).params.kappa == 2.5
    with h5py.File(h5_copy, "a") as f:
        f.attrs["config"] = "potential = { type = ; };"
    with pytest.raises(ApfsimError, match="attribute config.*not a valid libconfig"):
        open_run(h5_copy)


def test_time_shorter_than_state(h5_copy, run_dir):
    """A writer stopped between extending /state and /time: the rows /time has are read."""
    with h5py.File(h5_copy, "a") as f:
        T = len(f["time"])
        f["time"].resize((T - 2,))
    with pytest.warns(ApfsimWarning, match=f"/time has {T - 2} rows and /state {T}"):
        r = open_run(h5_copy)
    assert r.n_rows == T - 2
    assert np.array_equal(r.q, open_run(run_dir).q[: T - 2])


def test_time_must_increase(h5_copy):
    with h5py.File(h5_copy, "a") as f:
        f["time"][3] = f["time"][2]
    with pytest.raises(ApfsimError, match="/time does not increase at row 3"):
        open_run(h5_copy)


def test_not_hdf5(tmp_path):
    d = tmp_path / "fake"
    d.mkdir()
    (d / "trajectory.h5").write_text("not an HDF5 file\n")
    done = run_command("formation", d, "-o", tmp_path / "f.png")
    assert done.returncode == 1
    assert "cannot open as HDF5" in done.stderr and len(done.stderr.splitlines()) == 1


def test_both_formats_in_one_directory(run_dir, h5_dir, tmp_path):
    d = copy_run(run_dir, tmp_path / "both")
    shutil.copy(h5_dir / "trajectory.h5", d)
    with pytest.raises(ApfsimError, match="both Robot.*dat files and trajectory.h5"):
        open_run(d)
    assert open_run(d / "trajectory.h5").format == "hdf5"
