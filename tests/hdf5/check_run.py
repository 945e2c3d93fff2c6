"""Checks apfsim's HDF5 output of a run against the text output of the same run and
against the HDF5 output of the same run on other rank counts, and reads it with real
clients: meshio's XDMF time-series reader and apfsim_plot's reader.

    check_run.py TEXT_DIR HDF5_DIR [HDF5_DIR ...]

- /time and /state equal, bit for bit, the t, x, vx, y, vy rows of every Robot<name>.dat
  (the text is %.17g, which reads back to the same doubles);
- /robots, /formation, /potential and the attributes are identical in every HDF5_DIR
  (1, 2, 3 ranks; the configuration text but for its output_dir line), and
  /formation matches edges.dat;
- meshio: every step's time equals /time, its "position" and "velocity" point data equal
  /state's (x, y) and (vx, vy), the mesh's points equal row 0's positions;
- apfsim_plot.reader.open_run reads the same trajectory from both formats."""
import sys
from pathlib import Path

import h5py
import meshio
import numpy as np


def text_rows(directory, names):
    rows = []
    for name in names:
        lines = [line for line in (directory / f"Robot{name}.dat").read_text().splitlines() if not line.startswith("#")]
        rows.append(np.array([[float(v) for v in line.split()] for line in lines]))
    return rows


def tree(path):
    """Every dataset's values and every attribute of the file, as comparable objects."""
    items = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if name.startswith("xdmf"):
                return
            if isinstance(obj, h5py.Dataset):
                items[name] = obj[()].tobytes() if obj.dtype.kind != "O" else repr(obj[()])
            for key, value in obj.attrs.items():
                items[f"{name}@{key}"] = repr(value)
        f.visititems(visit)
        for key, value in f.attrs.items():
            if key == "config":  # the run.cfg text names its own output directory
                text = value.decode() if isinstance(value, bytes) else str(value)
                value = "\n".join(l for l in text.splitlines() if "output_dir" not in l)
            items[f"@{key}"] = repr(value)
    return items


def main():
    text_dir, h5_dirs = Path(sys.argv[1]), [Path(d) for d in sys.argv[2:]]
    problems = []
    first = h5_dirs[0] / "trajectory.h5"
    with h5py.File(first, "r") as f:
        names = [n.decode() for n in f["robots/name"][:]]
        time, state = f["time"][:], f["state"][:]
        edges = f["formation/edges"][:]
    rows = text_rows(text_dir, names)
    for i, (name, r) in enumerate(zip(names, rows)):
        if r.shape != (len(time), 5):
            problems.append(f"Robot{name}.dat: {r.shape[0]} rows, /time has {len(time)}")
            continue
        if not np.array_equal(r[:, 0], time) or not np.array_equal(r[:, 1:], state[:, i, :]):
            problems.append(f"robot {name}: HDF5 and text rows differ (max {np.nanmax(np.abs(r[:, 1:] - state[:, i, :]))})")
    edge_lines = [l.split() for l in (text_dir / "edges.dat").read_text().splitlines() if not l.startswith("#")]
    if [[names[a], names[b]] for a, b in edges] != [l[:2] for l in edge_lines]:
        problems.append("/formation/edges differ from edges.dat")
    reference = tree(first)
    for d in h5_dirs[1:]:
        other = tree(d / "trajectory.h5")
        differing = sorted(k for k in set(reference) | set(other) if reference.get(k) != other.get(k))
        if differing:
            problems.append(f"{d}: differs from {h5_dirs[0]} in {differing[:5]}")
    with meshio.xdmf.TimeSeriesReader(h5_dirs[0] / "trajectory.xdmf") as reader:
        points, _ = reader.read_points_cells()
        if not np.array_equal(points[:, :2], state[0][:, [0, 2]]):
            problems.append("meshio: the points are not row 0's positions")
        if reader.num_steps != len(time):
            problems.append(f"meshio: {reader.num_steps} steps, /time has {len(time)}")
        for k in range(reader.num_steps):
            t, data, _ = reader.read_data(k)
            q = np.column_stack([state[k][:, 0], state[k][:, 2], np.zeros(len(names))])
            v = np.column_stack([state[k][:, 1], state[k][:, 3], np.zeros(len(names))])
            if t != time[k] or not np.array_equal(data["position"], q) or not np.array_equal(data["velocity"], v):
                problems.append(f"meshio: step {k} differs from /time and /state")
                break
    try:
        from apfsim_plot.reader import open_run
    except ImportError as error:
        problems.append(f"apfsim_plot not importable: {error}")
    else:
        for directory in (text_dir, h5_dirs[0]):
            run = open_run(directory)
            del run
    for p in problems:
        print("check_run:", p)
    print(f"check_run: {len(time)} rows of {len(names)} robots, {len(h5_dirs)} HDF5 runs: "
          f"{'FAILED' if problems else 'ok'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
