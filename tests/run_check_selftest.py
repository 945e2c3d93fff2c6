#!/usr/bin/env python3
"""Self-test of tests/run_check.py: the runner must fail every run that does not do what
the test claims (wrong status, a sanitizer's status or report, an error text in a run
expected to succeed, a missing, short or NaN file, an old file left from an earlier run, a
hang, two ranks printing the error or a rank that recorded nothing, a log it cannot write)
and pass the runs that do; --log keeps the output the checks saw, also of a failed run.
Each case runs the runner on a small shell command.

    run_check_selftest.py WORK_DIR
"""
import os
import pathlib
import shutil
import subprocess
import sys

RUNNER = pathlib.Path(__file__).with_name("run_check.py")


def main():
    work = pathlib.Path(sys.argv[1])
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    old = work / "old"
    good = "# header\n0 1 2 3 4\n0.5 1 2 3 4\n"

    def sh(script):
        return ["--", "sh", "-c", script]

    ranks = work / "ranks"

    def record(*per_rank):
        """a fake mpirun: writes rank<r>.status / .stderr as rank_record.sh would"""
        lines = []
        for rank, (status, stderr) in enumerate(per_rank):
            if status is not None:
                lines.append(f"echo {status} > {ranks}/rank{rank}.status")
            lines.append(f"printf '{stderr}' > {ranks}/rank{rank}.stderr")
        return sh("; ".join(lines))

    rank_options = ["--status", "any", "--ranks-dir", str(ranks), "--ranks", "2", "--rank-status", "1",
                    "--one-rank-prints", "bad config"]
    cases = [
        # (what, expected runner status, runner arguments)
        ("a run that succeeds", 0, sh("echo done")),
        ("status 1 where 0 is expected", 1, sh("exit 1")),
        ("the expected failure with its message", 0, ["--status", "1", "--expect", "^bad$"] + sh("echo bad; exit 1")),
        ("the expected status without the message", 1, ["--status", "1", "--expect", "collision"] + sh("exit 1")),
        ("status 2 where 1 is expected", 1, ["--status", "1"] + sh("exit 2")),
        ("AddressSanitizer's status 86 where 1 is expected", 1, ["--status", "1"] + sh("exit 86")),
        ("UBSan's status 87 where 1 is expected", 1, ["--status", "1"] + sh("exit 87")),
        ("a sanitizer report with the expected status", 1,
         ["--status", "1"] + sh("echo 'x.c:3:5: runtime error: signed integer overflow' >&2; exit 1")),
        ("a leak report with the expected status", 1,
         ["--status", "1"] + sh("echo '==1==ERROR: LeakSanitizer: detected memory leaks' >&2; exit 1")),
        ("an error text in a run expected to succeed", 1, sh("echo 'apfsim: error: robot B hit obstacle' >&2")),
        ("a rejected text", 1, ["--reject", "hit obstacle"] + sh("echo robot B hit obstacle 1")),
        ("a regex on the wrong stream", 1, ["--expect-stdout", "only on stderr"] + sh("echo only on stderr >&2")),
        ("a file written with enough rows", 0, ["--file", f"{work}/RobotA.dat:2"] +
         sh(f"printf '{good}' > {work}/RobotA.dat")),
        ("a file with too few rows", 1, ["--file", f"{work}/RobotB.dat:3"] +
         sh(f"printf '{good}' > {work}/RobotB.dat")),
        ("a file with a NaN", 1, ["--file", f"{work}/RobotC.dat:1"] +
         sh(f"printf '0 1 2 3 4\\n0.5 nan 2 3 4\\n' > {work}/RobotC.dat")),
        ("a file with times not increasing", 1, ["--file", f"{work}/RobotD.dat:1"] +
         sh(f"printf '0 1 2 3 4\\n0 1 2 3 4\\n' > {work}/RobotD.dat")),
        ("a missing file", 1, ["--file", f"{work}/RobotE.dat:1"] + sh("true")),
        ("an old file in a cleaned directory", 1, ["--clean", str(old), "--file", f"{old}/RobotA.dat:1"] + sh("true")),
        ("a hang", 1, ["--timeout", "2"] + sh("sleep 60")),
        ("a run kept in its --log", 0, ["--log", f"{work}/logs/good.log"] + sh("echo out; echo err >&2")),
        ("a failed run kept in its --log", 1, ["--log", f"{work}/logs/failed.log"] + sh("echo out; exit 3")),
        ("a --log that cannot be written (a directory)", 1, ["--log", str(work)] + sh("echo out")),
        ("every rank fails, one prints", 0, rank_options + record((1, "apfsim: error: bad config\\n"), (1, ""))),
        ("two ranks print the error", 1, rank_options + record((1, "apfsim: error: bad config\\n"),
                                                                (1, "apfsim: error: bad config\\n"))),
        ("no rank prints the error", 1, rank_options + record((1, ""), (1, ""))),
        ("a rank exits 0", 1, rank_options + record((1, "apfsim: error: bad config\\n"), (0, ""))),
        ("a rank records no status (killed)", 1, rank_options + record((1, "apfsim: error: bad config\\n"),
                                                                        (None, ""))),
        ("another rank prints another error", 1, rank_options + record((1, "apfsim: error: bad config\\n"),
                                                                        (1, "apfsim: error: other\\n"))),
    ]
    # the comparison tools on a NaN: identical NaN files on two decompositions, a NaN run
    # against a reference (each must exit 1 with its reason; the runner checks both)
    tests = pathlib.Path(__file__).parent
    nan_a, nan_b, ref = work / "nan_a", work / "nan_b", work / "ref"
    for directory in (nan_a, nan_b, ref):
        directory.mkdir()
    for directory in (nan_a, nan_b):
        (directory / "RobotA.dat").write_text("0 1 2 3 4\n0.5 nan 2 3 4\n")
    (ref / "RobotA.dat").write_text(good)
    python = [sys.executable]
    cases += [
        ("same_files.py on identical NaN files fails", 0,
         ["--status", "1", "--expect", "FAIL: .*finite", "--"] + python + [str(tests / "same_files.py"), str(nan_a),
                                                                          str(nan_b)]),
        ("compare.py on a NaN run fails", 0,
         ["--status", "1", "--expect", "FAIL: .*non-finite", "--"] + python + [str(tests / "compare.py"), str(nan_a),
                                                                              str(ref), "--tol", "1"]),
        ("compare.py on a good run passes", 0,
         ["--expect", "compare.py: PASS", "--"] + python + [str(tests / "compare.py"), str(ref), str(ref), "--tol",
                                                           "0"]),
    ]
    (old).mkdir()
    (old / "RobotA.dat").write_text(good)
    failures = 0
    for what, expected, arguments in cases:
        done = subprocess.run([sys.executable, str(RUNNER)] + arguments, capture_output=True, text=True,
                              timeout=60, env=dict(os.environ))
        verdict = "passes" if done.returncode == 0 else "fails"
        ok = done.returncode == expected
        print(f"{'ok' if ok else 'FAIL'}: [{what}] the runner {verdict} (status {done.returncode})")
        if not ok:
            print("    " + "\n    ".join((done.stdout + done.stderr).splitlines()[-8:]))
            failures += 1
    # what the --log cases wrote: the command's stdout, then its stderr, nothing of the runner's
    logs = [("good.log", "out\nerr\n"), ("failed.log", "out\n")]
    for name, expected in logs:
        path = work / "logs" / name
        text = path.read_text() if path.is_file() else None
        ok = text == expected
        print(f"{'ok' if ok else 'FAIL'}: [{path.name} holds the command's output] {text!r}")
        failures += 0 if ok else 1
    print(f"run_check_selftest: {len(cases) + len(logs) - failures} passed, {failures} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
