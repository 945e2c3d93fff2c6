#!/usr/bin/env python3
"""One pytest session for several test files of this folder, and each file's verdict read
from it (tests/plots/CMakeLists.txt): the lighter files share a session, so that Python,
pytest, matplotlib, h5py and the session's fixtures are loaded once (about 1.5 s of CPU
per file, most of a light file's time), and each file keeps its own ctest test,
plots_<file>, which reports that file's results.

  session.py run XML -- PYTEST_ARGS...
      runs `python -m pytest --junitxml=XML PYTEST_ARGS`, its output in XML's name with
      .log (printed here only when pytest could not run); exit status 0 when pytest ran
      its tests and wrote XML, whether they passed or failed (pytest's status 0 or 1: each
      file's test gives the verdict), else pytest's status (usage or internal error,
      interrupted, no tests collected)
  session.py report XML FILE
      prints FILE's results from XML as pytest's summary line does ("12 passed",
      "1 failed, 11 passed": categories with none are left out), after each failure, error
      and skip with its message; exit status 1 when any failed, errored or was skipped,
      or none passed
"""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def run(xml: Path, pytest_args: list[str]) -> int:
    xml.unlink(missing_ok=True)      # no earlier session's results are reported
    log = xml.with_suffix(".log")
    with open(log, "w") as out:      # the failures' text is the files' reports
        status = subprocess.run([sys.executable, "-m", "pytest", f"--junitxml={xml}",
                                 *pytest_args], stdout=out, stderr=subprocess.STDOUT).returncode
    lines = log.read_text().strip().splitlines()
    print(f"session.py: pytest exited {status}: {lines[-1] if lines else '(no output)'} "
          f"(output in {log})")
    if status in (0, 1) and xml.is_file():
        return 0
    print("\n".join(lines[-40:]))
    return status or 1


def report(xml: Path, file: str) -> int:
    stem = Path(file).stem
    counts = {"failed": 0, "passed": 0, "skipped": 0, "errors": 0}
    for case in ET.parse(xml).getroot().iter("testcase"):
        classname, name = case.get("classname", ""), case.get("name", "")
        # a test of the file: classname "tests.plots.test_x[.Class]"; a collection error
        # of the file: no classname, the module as its name
        if stem not in classname.split(".") and not (not classname and stem in name.split(".")):
            continue
        outcome = "passed"
        for tag, kind in (("failure", "failed"), ("error", "errors"), ("skipped", "skipped")):
            found = case.find(tag)
            if found is not None:
                outcome = kind
                print(f"{kind.upper()} {classname}::{name}: {found.get('message', '')}")
                print((found.text or "").rstrip())
                break
        counts[outcome] += 1
    shown = ", ".join(f"{n} {kind}" for kind, n in counts.items() if n)
    print(f"{stem}: {shown or 'no tests'} (in the session of {xml.name})")
    return 0 if counts["passed"] and not (counts["failed"] or counts["errors"] or counts["skipped"]) else 1


def main(argv: list[str]) -> int:
    if len(argv) >= 3 and argv[0] == "run" and argv[2] == "--":
        return run(Path(argv[1]), argv[3:])
    if len(argv) == 3 and argv[0] == "report":
        return report(Path(argv[1]), argv[2])
    print(__doc__.strip().split("\n\n")[-1], file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
