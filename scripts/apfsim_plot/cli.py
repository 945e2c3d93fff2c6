"""What every command of apfsim_plot shares: its common arguments (add_arguments: the run,
-o, --dpi, --title and the options several commands take), one error type printed as one
line, one warning type printed as one line, output-format checks, the headless backend,
colours."""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

import numpy as np

IMAGE_FORMATS = (".png", ".pdf", ".svg")

# Colour-blind-safe qualitative palette (Okabe & Ito 2008); more robots than colours
# fall back to samples of the perceptually uniform, colour-blind-safe 'viridis' map.
OKABE_ITO = ("#0072B2", "#D55E00", "#009E73", "#CC79A7",
             "#E69F00", "#56B4E9", "#000000", "#F0E442")


# The inputs a command reads, by kind: metavar and help of the positional argument.
RUN_HELP = ("apfsim run: an output directory (Robot*.dat and run.cfg, or trajectory.h5) "
            "or a trajectory.h5 file")
IMAGE_HELP = "image to write; format from the extension: .png, .pdf or .svg"


def add_arguments(ap, output_default: str, dpi: int, runs=(("run", "RUN", RUN_HELP),),
                  output_help: str = IMAGE_HELP, title_default: str = "names the case", **shared):
    """The arguments every plotting command takes, in one order: its runs (positional:
    (dest, metavar, help) each), -o/--output FILE (help OUTPUT_HELP, default OUTPUT_DEFAULT),
    then the options several commands share, given as keyword = default (or True for
    --polygon): max_points, max_paths, polygon, grid, levels; then --dpi and --title.
    A command adds its own options after calling this."""
    for dest, metavar, help_text in runs:
        ap.add_argument(dest, metavar=metavar, help=help_text)
    ap.add_argument("-o", "--output", metavar="FILE", help=f"{output_help} (default: {output_default})")
    unknown = set(shared) - set(SHARED_OPTIONS)
    if unknown:
        raise TypeError(f"add_arguments: unknown shared options {sorted(unknown)}")
    for name, add in SHARED_OPTIONS.items():
        if name in shared:
            add(ap, shared[name])
    ap.add_argument("--dpi", type=int, default=dpi, help=f"raster resolution (default: {dpi})")
    ap.add_argument("--title", default=None, help=f"figure title (default: {title_default})")


def _max_points(ap, default):
    ap.add_argument("--max-points", type=int, default=default, metavar="N",
                    help="draw at most N rows of each path, evenly subsampled, first and last "
                         f"kept; 0 draws every row (default: {default})")


def _max_paths(ap, default):
    ap.add_argument("--max-paths", type=int, default=default, metavar="N",
                    help="draw the paths of at most N robots (every k-th robot beyond); "
                         f"0 draws all (default: {default})")


def _polygon(ap, _):
    ap.add_argument("--polygon", choices=("auto", "edges", "hull", "none"), default="auto",
                    help="draw the formation as its edges, its outline (convex hull) or "
                         "not at all; auto: edges unless there are too many (default)")


def _grid(ap, default):
    ap.add_argument("--grid", type=int, default=default, metavar="N",
                    help=f"potential grid points per axis (default: {default})")


def _levels(ap, default):
    ap.add_argument("--levels", type=int, default=default, help=f"contour levels (default: {default})")


SHARED_OPTIONS = {"max_points": _max_points, "max_paths": _max_paths, "polygon": _polygon,
                  "grid": _grid, "levels": _levels}


class ApfsimError(Exception):
    """Anything wrong with the inputs; the commands print the message as one line, exit 1."""


class ApfsimWarning(UserWarning):
    """Something the user should know that does not stop the plot (an interrupted run)."""


def one_line(text) -> str:
    return " ".join(str(text).split())


def warn(message: str):
    warnings.warn(ApfsimWarning(one_line(message)), stacklevel=2)


def robot_colors(n: int) -> list:
    """n colour-blind-safe colours, one per robot."""
    if n <= len(OKABE_ITO):
        return list(OKABE_ITO[:n])
    import matplotlib
    cmap = matplotlib.colormaps["viridis"]
    # one call on every value (a call per robot took 10 s for 10^5 robots): the same
    # colours as cmap(v) of each v
    return [tuple(c) for c in cmap(np.linspace(0.0, 0.95, n)).tolist()]


def check_output(path, allowed=IMAGE_FORMATS) -> Path:
    """The output file's path, after checking its extension picks a known format."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in allowed:
        raise ApfsimError(f"{path}: unknown output format {ext or '(no extension)'!r}; "
                          f"use one of {', '.join(allowed)}")
    if path.parent and not path.parent.exists():
        raise ApfsimError(f"{path}: directory {path.parent} does not exist")
    return path


def setup_matplotlib():
    """Headless backend unless the user chose one."""
    if not os.environ.get("MPLBACKEND"):
        import matplotlib
        matplotlib.use("Agg")


def run_cli(func, prog: str) -> int:
    """Run func(); an ApfsimError is one line on stderr and exit status 1, an
    ApfsimWarning one line on stderr (the command goes on)."""
    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ApfsimWarning):
            print(f"{prog}: warning: {one_line(message)}", file=sys.stderr)
        else:
            original(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        original = warnings.showwarning
        warnings.simplefilter("always", ApfsimWarning)
        warnings.showwarning = show
        try:
            func()
        except ApfsimError as exc:
            print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
            return 1
        except BrokenPipeError:      # pragma: no cover
            return 1
        except OSError as exc:       # e.g. the output file cannot be written
            where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
            print(f"{prog}: error: {where}{exc.strerror or exc}", file=sys.stderr)
            return 1
    return 0
