#!/usr/bin/env python3
"""check_setup.py ROBOTS DIR...: each run's summary.json says its swarm was spread, and on
4 ranks or more no rank held as many robot records during the setup as the whole swarm
has robots (a rank holds a few records per robot of its share at once: its rows, its
block's records, the sort's bucket, its owned robots and candidates). Exit status 0 when
so, 1 otherwise."""
import json
import pathlib
import sys


def main():
    robots = int(sys.argv[1])
    failed = 0
    for directory in sys.argv[2:]:
        summary = json.loads((pathlib.Path(directory) / "summary.json").read_text())
        setup, ranks = summary["setup"], summary["ranks"]
        if setup["swarm"] != "spread":
            print(f"FAIL: {directory}: the swarm was {setup['swarm']}, expected spread")
            failed += 1
        elif ranks >= 4 and setup["robots_held_max"] >= robots:
            print(f"FAIL: {directory}: a rank held {setup['robots_held_max']} robot records of {robots}")
            failed += 1
        else:
            print(f"ok: {directory}: spread on {ranks} ranks, at most {setup['robots_held_max']} robot records")
    return 1 if failed or len(sys.argv) < 3 else 0


if __name__ == "__main__":
    sys.exit(main())
