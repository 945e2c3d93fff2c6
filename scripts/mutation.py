#!/usr/bin/env python3
"""Mutation testing of apfsim's physics (developer tool, not in CI).

For each mutant of a source file (PyPI's universalmutator, `mutate FILE c`): put it in place
of the file, rebuild the dedicated build directory (only that object and the links), run the
quick tests, restore the file. A mutant is
  killed     a test failed, or the tests ran past the time limit;
  survived   every test passed: a test is missing, or the mutant is equivalent;
  stillborn  it does not compile (not counted);
  same code  it compiles to the same object code as the original (trivially equivalent,
             not counted and not tested).
The score per file is killed / (killed + survived). Survivors are printed with their diffs.

Usage (from the repository root; pip install -r scripts/requirements-dev.txt):
  nice scripts/mutation.py [FILE ...] [--sample N --seed S] [--timeout SECONDS]
                           [--label quick | --regex REGEX] [--build-dir build/mutation]
Default files: src/model/formation.c src/integrate/dynamics.c src/model/potential.c src/integrate/integrator_rk4.c.
--sample N tests N mutants per file that compile to new code, drawn at random (seeded).
The original file is restored on every exit path (also on Ctrl-C); if the script is killed
hard, `git checkout -- src/` does it.
"""
import argparse
import difflib
import json
import os
import random
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
DEFAULT_FILES = ["src/model/formation.c", "src/integrate/dynamics.c", "src/model/potential.c", "src/integrate/integrator_rk4.c"]


def run(command, timeout=None, **kwargs):
    return subprocess.run(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=timeout, **kwargs)


def find_mutate():
    here = os.path.join(os.path.dirname(sys.executable), "mutate")
    if os.path.exists(here):
        return here
    found = shutil.which("mutate")
    if not found:
        sys.exit("mutation.py: universalmutator's `mutate` not found (pip install universalmutator)")
    return found


def configure(build_dir):
    if not os.path.exists(os.path.join(build_dir, "build.ninja")):
        result = run(["cmake", "-S", ROOT, "-B", build_dir, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                      "-DAPFSIM_WERROR=OFF"])
        if result.returncode != 0:
            sys.exit("mutation.py: configure failed:\n" + result.stdout)
    result = run(["cmake", "--build", build_dir])
    if result.returncode != 0:
        sys.exit("mutation.py: the unmutated build fails:\n" + result.stdout)


def compile_command(build_dir, source):
    """The compiler command of source's object in build_dir (compile_commands.json)."""
    with open(os.path.join(build_dir, "compile_commands.json")) as handle:
        for entry in json.load(handle):
            if os.path.realpath(entry["file"]) == os.path.realpath(source):
                return entry
    sys.exit(f"mutation.py: {source} is not compiled in {build_dir}")


def object_code(entry, source_text, scratch):
    """Compiles source_text as entry would; returns the object's bytes, or None if it fails."""
    args = shlex.split(entry["command"])
    source = os.path.join(scratch, os.path.basename(entry["file"]))
    output = os.path.join(scratch, "mutant.o")
    with open(source, "w") as handle:
        handle.write(source_text)
    # same flags, the mutant's text, another output; -I paths are absolute in the database
    fixed, skip = [], False
    for arg in args:
        if skip:
            skip = False
            continue
        if arg == "-o":
            skip = True
            continue
        is_source = os.path.realpath(os.path.join(entry["directory"], arg)) == os.path.realpath(entry["file"])
        if arg == "-c" or is_source:
            continue
        fixed.append(arg)
    result = subprocess.run(fixed + ["-c", source, "-o", output], cwd=entry["directory"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if result.returncode != 0:
        return None
    with open(output, "rb") as handle:
        code = handle.read()
    # the object names its source file: strip that so that only code is compared
    return code.replace(source.encode(), b"")


def test_selections(args):
    """The ctest selections, run in this order (a failure in one ends the mutant's run)."""
    return [["-R", regex] for regex in args.regex] if args.regex else [["-L", args.label]]


def count_tests(build_dir, selection):
    result = run(["ctest", "--test-dir", build_dir, "-N"] + selection)
    for line in result.stdout.splitlines():
        if line.startswith("Total Tests:"):
            return int(line.split(":")[1])
    return 0


def run_tests(build_dir, selections, timeout):
    """(True, "") when every selected test passes within timeout seconds, else (False, why)."""
    deadline = time.time() + timeout
    for selection in selections:
        passed, why = run_selection(build_dir, selection, max(1, int(deadline - time.time())))
        if not passed:
            return passed, why
    return True, ""


def run_selection(build_dir, selection, timeout):
    command = ["ctest", "--test-dir", build_dir, "--stop-on-failure", "--timeout", str(timeout)] + selection
    # ctest and the test processes get a session of their own, so that a hung mutant's
    # processes (and only they) can be ended
    process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True)
    try:
        output, _ = process.communicate(timeout=timeout + 30)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        return False, "time limit"
    if process.returncode == 0:
        return True, ""
    failed = [line.strip() for line in output.splitlines() if "(Failed)" in line or "(Timeout)" in line
              or "***" in line]
    return False, "; ".join(failed[:3])


def generate(mutate, source, directory):
    result = run([mutate, source, "c", "--noCheck", "--mutantDir", directory])
    if result.returncode != 0:
        sys.exit(f"mutation.py: mutate failed on {source}:\n{result.stdout}")
    names = [name for name in os.listdir(directory) if ".mutant." in name]
    names.sort(key=lambda name: int(name.split(".mutant.")[1].split(".")[0]))
    return [os.path.join(directory, name) for name in names]


def diff_of(original, mutant, path):
    lines = difflib.unified_diff(original.splitlines(True), mutant.splitlines(True), path, path + " (mutant)",
                                 n=1)
    return "".join(lines)


def main():
    global ROOT
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="*", default=DEFAULT_FILES)
    parser.add_argument("--build-dir", default="build/mutation")
    parser.add_argument("--label", default="quick", help="ctest label of the tests to run (default quick)")
    parser.add_argument("--regex", action="append",
                        help="ctest -R regex instead of the label; repeated: run in this order")
    parser.add_argument("--source-dir",
                        help="the tree to mutate and build (default this repository; a copy keeps it "
                        "usable meanwhile)")
    parser.add_argument("--sample", type=int, default=0, help="mutants per file (0: all)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--timeout", type=int, default=0,
                        help="seconds per mutant's tests (default: 3 times the unmutated run + 30 s)")
    parser.add_argument("--mutant", action="append", default=[],
                        help="test only this mutant (a name as printed, e.g. formation.mutant.146.c); "
                        "repeated for several: to retest survivors after adding tests")
    parser.add_argument("--json", help="write the results to this file")
    args = parser.parse_args()

    ROOT = os.path.abspath(args.source_dir or ROOT)
    build_dir = os.path.join(ROOT, args.build_dir)
    selections = test_selections(args)
    described = " then ".join(" ".join(selection) for selection in selections)
    mutate = find_mutate()
    configure(build_dir)
    for selection in selections:
        if count_tests(build_dir, selection) == 0:
            sys.exit(f"mutation.py: no tests selected by {' '.join(selection)} (try --regex)")
    n_tests = sum(count_tests(build_dir, selection) for selection in selections)
    start = time.time()
    passed, why = run_tests(build_dir, selections, args.timeout or 3600)
    if not passed:
        sys.exit(f"mutation.py: the unmutated tests fail ({why}): fix that first")
    unmutated = time.time() - start
    if not args.timeout:
        args.timeout = int(3 * unmutated + 30)
    print(f"{n_tests} tests ({described}) pass unmutated in {unmutated:.1f} s; time limit per mutant "
          f"{args.timeout} s", flush=True)

    rng = random.Random(args.seed)
    results = {}
    state = {"path": None, "text": None}

    def restore():
        if state["path"] is not None:
            with open(state["path"], "w") as handle:
                handle.write(state["text"])
            state["path"] = None

    def on_signal(number, frame):
        restore()
        sys.exit(f"mutation.py: stopped by signal {number}; the sources are restored")

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    with tempfile.TemporaryDirectory(prefix="apfsim_mutation_") as scratch:
        for relative in args.files:
            path = os.path.join(ROOT, relative)
            with open(path) as handle:
                original = handle.read()
            directory = os.path.join(scratch, os.path.basename(relative) + ".mutants")
            os.makedirs(directory)
            mutants = generate(mutate, path, directory)
            rng.shuffle(mutants)
            entry = compile_command(build_dir, path)
            compile_dir = os.path.join(scratch, "compile")
            os.makedirs(compile_dir, exist_ok=True)
            baseline = object_code(entry, original, compile_dir)
            record = {"generated": len(mutants), "stillborn": 0, "same_code": 0, "killed": [], "survived": []}
            tested = 0
            if args.mutant:
                mutants = [mutant for mutant in mutants if os.path.basename(mutant) in args.mutant]
            for mutant in mutants:
                if args.sample and tested >= args.sample:
                    break
                with open(mutant) as handle:
                    text = handle.read()
                code = object_code(entry, text, compile_dir)
                if code is None:
                    record["stillborn"] += 1
                    continue
                if code == baseline:
                    record["same_code"] += 1
                    continue
                tested += 1
                diff = diff_of(original, text, relative)
                state["path"], state["text"] = path, original
                try:
                    with open(path, "w") as handle:
                        handle.write(text)
                    built = run(["cmake", "--build", build_dir])
                    if built.returncode != 0:
                        record["stillborn"] += 1
                        tested -= 1
                        continue
                    passed, why = run_tests(build_dir, selections, args.timeout)
                finally:
                    restore()
                outcome = {"mutant": os.path.basename(mutant), "diff": diff, "why": why}
                (record["survived"] if passed else record["killed"]).append(outcome)
                changed = [line[1:].strip() for line in diff.splitlines() if line.startswith("+")
                           and not line.startswith("+++")]
                print(f"  {relative} {tested:4d} {'SURVIVED' if passed else 'killed  '} "
                      f"{changed[0][:90] if changed else ''}", flush=True)
                if passed:  # at once, so that a run stopped early still shows them
                    print("    " + "\n    ".join(diff.splitlines()), flush=True)
            results[relative] = record
    # leave the build matching the restored sources
    run(["cmake", "--build", build_dir])

    print(f"\nmutation score ({described}; seed {args.seed}, sample {args.sample or 'all'}; "
          f"{time.time() - start:.0f} s)")
    print(f"  {'file':28s} {'generated':>9s} {'stillborn':>9s} {'same code':>9s} {'tested':>6s} "
          f"{'killed':>6s} {'survived':>8s} {'score':>6s}")
    total_killed = total_tested = 0
    for relative, record in results.items():
        killed, survived = len(record["killed"]), len(record["survived"])
        tested = killed + survived
        total_killed += killed
        total_tested += tested
        score = f"{100 * killed / tested:5.1f}%" if tested else "   n/a"
        print(f"  {relative:28s} {record['generated']:9d} {record['stillborn']:9d} {record['same_code']:9d} "
              f"{tested:6d} {killed:6d} {survived:8d} {score:>6s}")
    if total_tested:
        print(f"  {'all':28s} {'':9s} {'':9s} {'':9s} {total_tested:6d} {total_killed:6d} "
              f"{total_tested - total_killed:8d} {100 * total_killed / total_tested:5.1f}%")
    for relative, record in results.items():
        for outcome in record["survived"]:
            print(f"\nSURVIVED {relative} {outcome['mutant']}\n{outcome['diff']}", end="")
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"selections": selections, "seed": args.seed, "sample": args.sample, "files": results},
                      handle, indent=1)


if __name__ == "__main__":
    main()
