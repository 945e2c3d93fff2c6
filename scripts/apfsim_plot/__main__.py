"""python -m apfsim_plot COMMAND [options]: one subcommand per figure (--help on each)."""

from __future__ import annotations

import argparse
import sys

from . import animate, compare, energy, formation, potential, safety_map, separation, sweep, trajectories
from .cli import run_cli

# The commands, one line each: name -> module with SUMMARY, add_arguments(parser), run(args)
# (a new command is a module and one line here)
COMMANDS = {
    "trajectories": trajectories,
    "formation": formation,
    "potential": potential,
    "animate": animate,
    "compare": compare,
    "energy": energy,
    "sweep": sweep,
    "separation": separation,
    "safety_map": safety_map,
}
PROG = "apfsim_plot"


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog=PROG,
        description="Figures of apfsim runs. A run is an output directory (text: "
                    "Robot<name>.dat and run.cfg; HDF5: trajectory.h5) or a trajectory.h5 "
                    "file; every command reads either format.",
        epilog=f"'{PROG} COMMAND --help' for a command's options.")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, mod in COMMANDS.items():
        doc = (mod.__doc__ or "").strip().split("\n\n")[0]
        p = sub.add_parser(name, help=mod.SUMMARY, description=" ".join(doc.split()),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.set_defaults(func=mod.run)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return run_cli(lambda: args.func(args), f"{PROG} {args.command}")


if __name__ == "__main__":
    sys.exit(main())
