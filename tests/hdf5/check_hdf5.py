"""Checks a trajectory.h5 written by hdf5_writer (closed-form rows) with h5py, and its
trajectory.xdmf: every row's view and time step by their mappings, and the data with
meshio's XDMF time-series reader (a real client) on the rows around the writer's block and
a stride of the others.
Usage: check_hdf5.py OUTPUT_DIR ROWS CONFIG_ROBOT_NAMES..."""
import sys
from pathlib import Path

import h5py
import meshio
import numpy as np


def main():
    out, rows, names = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]
    n = len(names)
    k = np.arange(rows)[:, None]
    i = np.arange(n)[None, :]
    t = 0.5 * np.arange(rows)
    expected = np.stack([i + 0.5 * k, 1000.0 + i + 0 * k, -i + 2 * 0.5 * k, k + 0.0 * i], axis=-1)
    problems = []
    with h5py.File(out / "trajectory.h5", "r") as f:
        if f["time"].shape != (rows,) or not np.array_equal(f["time"][:], t):
            problems.append(f"/time: expected {rows} rows 0, 0.5, ..., got {f['time'][:10]}")
        if f["state"].shape != (rows, n, 4) or not np.array_equal(f["state"][:], expected):
            problems.append(f"/state: shape {f['state'].shape}, expected ({rows}, {n}, 4) with the closed form")
        got_names = [s.decode() for s in f["robots/name"][:]]
        if got_names != names:
            problems.append(f"/robots/name: {got_names} != {names}")
        columns = f.attrs["columns"]
        if (columns.decode() if isinstance(columns, bytes) else columns) != "x vx y vy":
            problems.append(f"/columns attribute: {columns}")
        configuration = f.attrs["config"]
        configuration = configuration.decode() if isinstance(configuration, bytes) else configuration
        if "robots" not in configuration:
            problems.append("the configuration attribute does not hold the resolved run.cfg")
        for key in ("robots/mass", "formation/edges", "formation/rest_length", "potential/obstacles"):
            if key not in f:
                problems.append(f"missing /{key}")
        if "target" not in f["potential"].attrs:
            problems.append("missing /potential target attribute")
    # Every row's XDMF view, by its mapping: /xdmf/position/k and /xdmf/velocity/k are
    # (N, 3) virtual datasets of /state's row k, columns x, y and vx, vy (stride 2), the
    # third column the fill value 0 (reading every view's data is slow: about 10 ms a row)
    with h5py.File(out / "trajectory.h5", "r") as f:
        for k in range(rows):
            for name, column in (("position", 0), ("velocity", 1)):
                view = f[f"xdmf/{name}/{k}"]
                sources = view.virtual_sources() if view.is_virtual else []
                if (view.shape != (n, 3) or view.fillvalue != 0 or len(sources) != 1
                        or sources[0].dset_name != "/state" or sources[0].file_name != "."
                        or sources[0].src_space.get_regular_hyperslab() != ((k, 0, column), (1, 1, 2), (1, 1, 2), (1, n, 1))
                        or sources[0].vspace.get_regular_hyperslab() != ((0, 0), (1, 1), (1, 1), (n, 2))):
                    problems.append(f"/xdmf/{name}/{k}: not the view of /state row {k}, columns {column} and "
                                    f"{column + 2}")
                    break
            else:
                continue
            break
    # and a real client, meshio's XDMF time series, reads the series: every time, and the
    # data of rows on both sides of the writer's 4096-row block and a stride of the others
    with meshio.xdmf.TimeSeriesReader(out / "trajectory.xdmf") as reader:
        points, _ = reader.read_points_cells()
        if not np.array_equal(points[:, :2], expected[0][:, [0, 2]]):
            problems.append("meshio: the mesh's points are not row 0's positions")
        if reader.num_steps != rows:
            problems.append(f"meshio: {reader.num_steps} steps, expected {rows}")
        # every step of the series: its time is /time's, its data items name row k's views
        for k, grid in enumerate(reader.collection):
            items = {(part.tag, part.get("Name")): part.find("DataItem").text.strip() for part in grid
                     if part.tag in ("Geometry", "Attribute")}
            want = {("Geometry", None): f"trajectory.h5:/xdmf/position/{k}",
                    ("Attribute", "velocity"): f"trajectory.h5:/xdmf/velocity/{k}",
                    ("Attribute", "position"): f"trajectory.h5:/xdmf/position/{k}"}
            if float(grid.find("Time").get("Value")) != t[k] or items != want:
                problems.append(f"trajectory.xdmf: step {k}: time {grid.find('Time').get('Value')}, data {items}")
                break
        sample = sorted({0, 1, 4095, 4096, 4097, rows - 1, *range(0, rows, 250)} & set(range(reader.num_steps)))
        for step in sample:
            time, point_data, _ = reader.read_data(step)
            want_v = np.column_stack([expected[step][:, 1], expected[step][:, 3], np.zeros(n)])
            want_q = np.column_stack([expected[step][:, 0], expected[step][:, 2], np.zeros(n)])
            if time != t[step] or not np.array_equal(point_data["velocity"], want_v) or not np.array_equal(
                point_data["position"], want_q
            ):
                problems.append(f"meshio: step {step} differs from /time and /state")
                break
    for p in problems:
        print("check_hdf5:", p)
    print(f"check_hdf5: {rows} rows of {n} robots, {'FAILED' if problems else 'ok'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
