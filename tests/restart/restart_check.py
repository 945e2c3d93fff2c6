#!/usr/bin/env python3
"""Clean stops, checkpoints and restarts, checked from outside (issue 9).

    restart_check.py SCENARIO --apfsim BIN --apfsim-wait BIN --mpirun MPIRUN... --out DIR
                     [--config CFG] [--ranks P] [--restart-ranks Q[,Q2..]] [--launch mpirun|direct]
                     [--wait-at N] [--signal INT|TERM] [--to mpirun|rank] [--set KEY=VALUE ...]

The run that is interrupted is --apfsim-wait's (apfsim_wait, a test-only build of the same
sources: with APFSIM_WAIT_AT_STEP=N it writes its rows and periodic checkpoints up to step
N, rank 0 creates DIR/waiting_at_step, and every rank waits there, agreeing on a stop
every 10 ms, until a signal reaches one of them; it then stops at step N as a signal stops
any run). The test waits for that file, then signals: the run is short and the signal
never races its end. The uninterrupted run and the restart are --apfsim's (the installed
program). --launch direct runs each program on one rank without mpirun (a singleton MPI
start, P = Q = 1).

Scenarios (each prints "restart_check SCENARIO: ok ..." and exits 0, or prints FAIL lines
and exits 1):
  signal   the run on P ranks, uninterrupted, into DIR/full; the same run into DIR/part,
           waiting at step N and sent --signal (to mpirun, or to one rank): every rank
           reports 128 + signal, the message names step N, every data file ends with a
           complete row and holds exactly the rows up to step N, summary.json says so,
           DIR/part/checkpoint.bin exists; then apfsim --restart on Q ranks (on each of
           Q,Q2.., each from the stopped directory as it was): status 0,
           summary.json starts at step N, and the data files equal DIR/full's (text: byte
           for byte; diagnostics.dat byte for byte when Q == P, else to 1e-9 relative;
           HDF5: byte for byte, the differing objects named with h5py);
  kill     the same with SIGKILL to one rank while it waits at step N, with
           simulation.checkpoint_every = C set: the job ends within 10 s with a non-zero
           status, every text file is a prefix of DIR/full's of exactly the rows up to step
           N, the restart from the last checkpoint starts at step C * floor(N / C) (in
           summary.json) and gives DIR/full's files;
  second   a run on one rank whose checkpoint's fsync is made slow (--shim: tests/errors'
           LD_PRELOAD shim, APFSIM_SHIM_SLOW_FSYNC), waiting at step N, sent SIGINT, then
           SIGINT again while the clean stop waits in that fsync: status 130 at once with
           the "second signal" message, checkpoint.bin never written (only its temporary),
           the rows flushed by the stop complete;
  refuse   a checkpoint of a short run, then --restart with: another configuration, the
           file cut short, one byte flipped (in its middle, in its last robot's state), a
           file that is no checkpoint, a missing file:
           each refused with status 1 on every rank and its message, the run's files
           untouched.
"""
import argparse
import filecmp
import glob
import json
import math
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time

FAILURES = []


def fail(message):
    FAILURES.append(message)
    print("FAIL:", message, flush=True)


def data_files(directory):
    names = sorted(os.path.basename(p) for p in glob.glob(os.path.join(directory, "Robot*.dat")))
    for extra in ("diagnostics.dat", "trajectory.h5"):
        if os.path.exists(os.path.join(directory, extra)):
            names.append(extra)
    return names


def rows_of(path):
    """the data rows of a text file; FAIL if the file does not end with a complete row"""
    with open(path, "rb") as handle:
        data = handle.read()
    if data and not data.endswith(b"\n"):
        fail(f"{path}: the last row is not complete")
    rows = [line for line in data.split(b"\n") if line and not line.startswith(b"#")]
    for line in rows:
        values = [float(v) for v in line.split()]
        # inf is a value (diagnostics.dat's clearance when there is no obstacle), nan is not
        if not values or any(math.isnan(v) for v in values):
            fail(f"{path}: a row that does not parse: {line[:80]!r}")
            break
    return rows


def hdf5_tree(path):
    import h5py
    import numpy

    items = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            for key, value in obj.attrs.items():
                items[f"{name}@{key}"] = numpy.asarray(value).tobytes()
            if isinstance(obj, h5py.Dataset):
                items[name] = numpy.asarray(obj[()]).tobytes()
        visit("/", f)
        f.visititems(visit)
    return items


def compare_numbers(a, b, relative):
    """text files of numbers equal to a relative tolerance (rows, comments skipped)"""
    ra, rb = rows_of(a), rows_of(b)
    if len(ra) != len(rb):
        return f"{len(ra)} rows against {len(rb)}"
    for k, (la, lb) in enumerate(zip(ra, rb)):
        for x, y in zip(la.split(), lb.split()):
            x, y = float(x), float(y)
            if abs(x - y) > relative * max(1.0, abs(x), abs(y)):
                return f"row {k}: {x!r} against {y!r}"
    return None


def compare_runs(full, part, same_ranks):
    """every data file byte for byte (diagnostics.dat on another rank count to 1e-9)"""
    names = data_files(full)
    if not names:
        fail(f"{full}: no data files")
    for extra in ("run.cfg", "robots.dat", "edges.dat", "trajectory.xdmf"):
        if os.path.exists(os.path.join(full, extra)):
            names.append(extra)
    for name in names:
        a, b = os.path.join(full, name), os.path.join(part, name)
        if not os.path.exists(b):
            fail(f"{b}: missing after the restart")
            continue
        if name == "diagnostics.dat" and not same_ranks:
            problem = compare_numbers(a, b, 1e-9)
            if problem:
                fail(f"diagnostics.dat (another rank count) differs beyond 1e-9: {problem}")
        elif not filecmp.cmp(a, b, shallow=False):
            if name == "trajectory.h5":
                ta, tb = hdf5_tree(a), hdf5_tree(b)
                differing = [key for key in sorted(set(ta) | set(tb)) if ta.get(key) != tb.get(key)]
                fail(f"trajectory.h5 differs in bytes from the uninterrupted run's (objects differing: "
                     f"{differing[:5] or 'none'})")
            else:
                fail(f"{name} differs between the uninterrupted and the restarted run")
    if os.path.exists(os.path.join(part, "trajectory.h5.old")):
        fail("trajectory.h5.old left after the restart")
    return names


def launch(args, ranks, command, records=None, program=None):
    """the command line of PROGRAM (default --apfsim) on RANKS ranks: under mpirun, each rank
    through rank_record.sh into RECORDS when given; with --launch direct, the program alone"""
    program = program or args.apfsim
    if args.launch == "direct":
        return [program] + command
    line = shlex.split(args.mpirun) + [str(ranks)]
    if records:
        os.makedirs(records, exist_ok=True)
        line += [args.rank_record, records]
    return line + [program] + command


def rank_stderr(records):
    """every rank's recorded stderr, in rank order"""
    text = ""
    for path in sorted(glob.glob(os.path.join(records, "rank*.stderr"))):
        with open(path) as handle:
            text += handle.read()
    return text


def rank_statuses(records):
    """{"rank<R>.status": status} of the ranks that recorded one (rank_record.sh renames a
    complete file into place, so a rank killed before it recorded has none)"""
    statuses = {}
    for path in glob.glob(os.path.join(records, "rank*.status")):
        with open(path) as handle:
            text = handle.read().strip()
        statuses[os.path.basename(path)] = int(text) if text.lstrip("-").isdigit() else text
    return statuses


# mpirun passes a signal sent to it on to the ranks as SIGTERM odls_base_sigkill_timeout
# seconds later (1 by default) and SIGKILLs the ranks as long again after that. Under
# another job's disk writes the stop's fsyncs took 0.9 s of that second, and under the
# sanitizers beside another test the HDF5 stop took 2.4 s: the test checks the clean stop,
# not a wall time (it reports the time), so it gives the ranks MPIRUN_GRACE_SECONDS.
MPIRUN_GRACE_SECONDS = 5
# how long the run may take to reach its waiting step (a few thousand steps: seconds, even
# under the sanitizers on a loaded machine); past it the test fails, naming the step
WAIT_LIMIT_SECONDS = 120
WAITING_FILE = "waiting_at_step"


def start_waiting_run(args, part, records, env):
    """apfsim_wait on P ranks into PART, waiting at --wait-at; returns (process, rank pids)
    once DIR/waiting_at_step exists, or (None, None) after a FAIL (the job then ended)"""
    env = dict(env or os.environ, APFSIM_WAIT_AT_STEP=str(args.wait_at))
    process = subprocess.Popen(launch(args, args.ranks, base_command(args, part), records, args.apfsim_wait),
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True, env=env)
    waiting = os.path.join(part, WAITING_FILE)
    started = time.monotonic()
    while not os.path.exists(waiting):
        if process.poll() is not None:
            fail(f"the run ended (status {process.returncode}) before it waited at step {args.wait_at} "
                 f"(no {waiting}):\n{process.communicate()[0]}{rank_stderr(records)}")
            return None, None
        if time.monotonic() - started > WAIT_LIMIT_SECONDS:
            end_job(process)
            fail(f"the run did not reach step {args.wait_at} within {WAIT_LIMIT_SECONDS} s (no {waiting})")
            return None, None
        time.sleep(0.02)
    ranks = [process.pid] if args.launch == "direct" else apfsim_pids(process.pid, args.apfsim_wait)
    if len(ranks) != args.ranks:
        end_job(process)
        fail(f"{args.ranks} ranks, but {len(ranks)} {os.path.basename(args.apfsim_wait)} processes found below "
             f"mpirun: {ranks}")
        return None, None
    return process, ranks


def end_job(process):
    """SIGKILL to the job's process group (a waiting run never ends by itself)"""
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    return process.communicate()[0]


def apfsim_pids(parent, program):
    """the processes of PROGRAM below mpirun (pid parent), in pid order"""
    parents, names = {}, {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as handle:
                stat = handle.read()
        except OSError:
            continue
        # pid (comm) state ppid ...: comm may hold spaces, so split after its ")"
        names[int(entry)] = stat[stat.index("(") + 1:stat.rindex(")")]
        parents[int(entry)] = int(stat[stat.rindex(")") + 2:].split()[1])
    def below(pid):
        while pid in parents and pid != parent:
            pid = parents[pid]
        return pid == parent
    comm = os.path.basename(program)[:15]  # the kernel keeps 15 characters of the name
    return sorted(pid for pid, name in names.items() if name == comm and below(pid))


def base_command(args, directory):
    command = ["-q", args.config, "-o", directory]
    for setting in args.set or []:
        command += ["--set", setting]
    return command


def setting(args, key, default):
    """the value of --set KEY=VALUE (the last one), as an int, or DEFAULT"""
    values = [int(s.split("=", 1)[1]) for s in args.set or [] if s.startswith(key + "=")]
    return values[-1] if values else default


def run(command, timeout=600, env=None):
    return subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=timeout, env=env)


def uninterrupted(args, full, part):
    """the run never stopped, made in part (its output directory is in run.cfg and the HDF5
    file) and moved to full"""
    done = run(launch(args, args.ranks, base_command(args, part)))
    if done.returncode != 0:
        fail(f"the uninterrupted run failed ({done.returncode}):\n{done.stdout}")
        return False
    os.rename(part, full)
    return True


def interrupted_run(args, part, how):
    """the run waiting at --wait-at, then signalled (how "signal") or one rank SIGKILLed
    (how "kill"); (status, output, seconds from the signal to the job's end, rank statuses),
    or None after a FAIL"""
    records = os.path.join(args.out, "records")
    shutil.rmtree(records, ignore_errors=True)
    env = None
    if how == "signal" and args.to == "mpirun":
        env = dict(os.environ, OMPI_MCA_odls_base_sigkill_timeout=str(MPIRUN_GRACE_SECONDS))
    process, ranks = start_waiting_run(args, part, records, env)
    if process is None:
        return None
    sent, sent_wall = time.monotonic(), time.time()
    if how == "kill":
        os.kill(ranks[len(ranks) // 2], signal.SIGKILL)
    elif args.to == "mpirun":
        os.kill(process.pid, getattr(signal, "SIG" + args.signal))
    else:
        os.kill(ranks[-1], getattr(signal, "SIG" + args.signal))
    try:
        output = process.communicate(timeout=60)[0]
    except subprocess.TimeoutExpired:
        output = end_job(process)
        fail("the job did not end within 60 s of the signal")
    took = time.monotonic() - sent
    if args.launch == "direct":
        return process.returncode, output, took, {"rank0.status": process.returncode}
    output += rank_stderr(records)
    ended = []
    for path in glob.glob(os.path.join(records, "rank*.ended")):
        with open(path) as handle:
            ended.append(float(handle.read()) - sent_wall)
    if ended and how == "signal":
        delay = MPIRUN_GRACE_SECONDS if env else 0
        print(f"restart_check: the ranks ended {min(ended) - delay:.2f} to {max(ended) - delay:.2f} s after "
              f"their signal" + (f" (mpirun passed it on {delay:.0f} s after the signal to it)" if env else ""))
    return process.returncode, output, took, rank_statuses(records)


def stop_a_run(args, how):
    """the uninterrupted run in DIR/full, then the same run in DIR/part stopped by how;
    (full, part, interrupted_run's result), or None after a FAIL"""
    full, part = os.path.join(args.out, "full"), os.path.join(args.out, "part")
    for d in (full, part):
        shutil.rmtree(d, ignore_errors=True)
    if not uninterrupted(args, full, part):
        return None
    result = interrupted_run(args, part, how)
    if result is None:
        return None
    # rank 0's mark of the wait is no output of the run's: the restart finds the directory
    # as any stopped run leaves it
    waiting = os.path.join(part, WAITING_FILE)
    if not os.path.exists(waiting):
        fail(f"{waiting} vanished")
    else:
        os.remove(waiting)
    return full, part, result


def restart(args, part, checkpoint, start_step, ranks):
    """apfsim --restart on RANKS ranks: status 0 and summary.json completed from START_STEP;
    False after a FAIL"""
    restarted = run(launch(args, ranks, base_command(args, part) + ["--restart", checkpoint]))
    if restarted.returncode != 0:
        fail(f"the restart on {ranks} ranks failed ({restarted.returncode}):\n{restarted.stdout}")
        return False
    with open(os.path.join(part, "summary.json")) as handle:
        summary = json.load(handle)
    if (summary.get("status") != "completed" or summary.get("failure") != "completed"
            or summary.get("start_step") != start_step):
        fail(f"summary.json of the restart: status {summary.get('status')!r}, start_step "
             f"{summary.get('start_step')!r}, expected completed from step {start_step}")
    return True


def restarts(args, full, part, checkpoint, start_step):
    """the restart on each of --restart-ranks' counts in turn, each from the stopped run's
    directory as it was (a copy kept aside, put back at the same path before the next), its
    files compared with the uninterrupted run's; the files compared, or None after a FAIL"""
    kept = part + ".stopped"
    shutil.rmtree(kept, ignore_errors=True)
    if len(args.restart_ranks) > 1:
        shutil.copytree(part, kept, symlinks=True)
    names = None
    for k, ranks in enumerate(args.restart_ranks):
        if k > 0:
            shutil.rmtree(part)
            shutil.copytree(kept, part, symlinks=True)
        if not restart(args, part, checkpoint, start_step, ranks):
            return None
        before = len(FAILURES)
        names = compare_runs(full, part, args.ranks == ranks)
        if len(FAILURES) > before:
            FAILURES.append(f"(the files above: the restart on {ranks} ranks)")
    shutil.rmtree(kept, ignore_errors=True)
    return names


def check_rows(args, part, step, files):
    """each of FILES (text) in PART ends with a complete row and holds the rows up to STEP"""
    every = setting(args, "simulation.output_every", 1)
    for name in files:
        rows = rows_of(os.path.join(part, name))
        if len(rows) != step // every + 1:
            fail(f"{name}: {len(rows)} rows after a stop at step {step}, expected {step // every + 1}")


def scenario_signal(args):
    stopped = stop_a_run(args, "signal")
    if stopped is None:
        return
    full, part, (status, output, took, statuses) = stopped
    # mpirun passes a signal sent to it on to the ranks as SIGTERM
    number = signal.SIGTERM if args.to == "mpirun" else getattr(signal, "SIG" + args.signal)
    expected = 128 + number
    if status == 0:
        fail(f"the interrupted job exited 0:\n{output}")
    if sorted(statuses) != sorted(f"rank{r}.status" for r in range(args.ranks)):
        fail(f"{args.ranks} ranks, but statuses recorded: {statuses or 'none'} (a rank killed before it recorded?)")
    for rank, value in statuses.items():
        if value != expected:
            fail(f"{rank}: status {value}, expected 128 + {signal.Signals(number).name} = {expected}")
    name = signal.Signals(number).name
    match = re.search(r"interrupted at t = (\S+) \(step (\d+) of (\d+)\) by " + name, output)
    if not match:
        fail(f"no 'interrupted at t = ... (step N of M) by {name}' message:\n{output}")
        return
    step = int(match.group(2))
    if step != args.wait_at:
        fail(f"stopped at step {step}, not at step {args.wait_at} where the run waited for the signal")
    checkpoint = os.path.join(part, "checkpoint.bin")
    if not os.path.exists(checkpoint):
        fail("no checkpoint.bin after the clean stop")
        return
    try:
        with open(os.path.join(part, "summary.json")) as handle:
            summary = json.load(handle)
        if (summary.get("status") != "interrupted" or summary.get("failure") != "interrupted"
                or summary.get("exit_status") != expected
                or not str(summary.get("reason", "")).startswith(f"interrupted at t = {match.group(1)} (step {step} ")
                or summary.get("steps_done") != step
                or summary.get("checkpoint") != os.path.join(part, "checkpoint.bin")):
            fail(f"summary.json of the stopped run: status {summary.get('status')!r}, failure "
                 f"{summary.get('failure')!r}, exit_status "
                 f"{summary.get('exit_status')!r}, reason {summary.get('reason')!r}, steps_done "
                 f"{summary.get('steps_done')!r}, checkpoint {summary.get('checkpoint')!r}")
    except (OSError, ValueError) as problem:
        fail(f"summary.json of the stopped run: {problem}")
    if not any("hdf5" in s for s in args.set or []):
        check_rows(args, part, step, data_files(part))
    names = restarts(args, full, part, checkpoint, step)
    if names is None:
        return
    if not FAILURES:
        how = "1 rank without mpirun" if args.launch == "direct" else f"{args.ranks} ranks"
        print(f"restart_check signal: ok: SIG{args.signal} to {args.to} on {how} stopped every rank "
              f"at step {step} (status {expected}, {took:.2f} s after the signal); restarted on "
              f"{' and '.join(map(str, args.restart_ranks))} ranks: {', '.join(names)} identical to the "
              f"uninterrupted run")


def scenario_kill(args):
    every = setting(args, "simulation.checkpoint_every", 0)
    if every <= 0:
        fail("scenario kill needs --set simulation.checkpoint_every=C")
        return
    stopped = stop_a_run(args, "kill")
    if stopped is None:
        return
    full, part, (status, output, took, _) = stopped
    if status == 0:
        fail("the job exited 0 after SIGKILL of a rank")
    if took > 10:
        fail(f"the job took {took:.1f} s to end after SIGKILL of a rank (limit 10 s)")
    text = [name for name in data_files(part) if name.endswith(".dat")]
    for name in text:
        with open(os.path.join(part, name), "rb") as a, open(os.path.join(full, name), "rb") as b:
            if not b.read().startswith(a.read()):
                fail(f"{name}: not a prefix of the uninterrupted run's file")
    check_rows(args, part, args.wait_at, text)  # the rows written before the wait are flushed
    checkpoint = os.path.join(part, "checkpoint.bin")
    if not os.path.exists(checkpoint):
        fail("no checkpoint.bin before the kill")
        return
    last = args.wait_at // every * every
    names = restarts(args, full, part, checkpoint, last)
    if names is None:
        return
    if not FAILURES:
        print(f"restart_check kill: ok: SIGKILL of one rank of {args.ranks} waiting at step {args.wait_at}: the "
              f"job ended in {took:.2f} s with status {status}; {len(text)} text files hold the rows up to that step; "
              f"restarted on {' and '.join(map(str, args.restart_ranks))} ranks from the checkpoint of step {last}: {', '.join(names)} "
              f"identical")


SLOW_FSYNC_SECONDS = 60


def scenario_second(args):
    part = os.path.join(args.out, "part")
    shutil.rmtree(part, ignore_errors=True)
    records = os.path.join(args.out, "records")
    shutil.rmtree(records, ignore_errors=True)
    os.makedirs(part)
    env = dict(os.environ, LD_PRELOAD=args.shim, APFSIM_SHIM_DIR=part,
               APFSIM_SHIM_SLOW_FSYNC=f"checkpoint.bin.tmp:{SLOW_FSYNC_SECONDS}")
    if "ASAN_OPTIONS" in env:  # the shim is preloaded before the sanitizers' runtime
        env["ASAN_OPTIONS"] += ":verify_asan_link_order=0"
    args.ranks = 1
    process, ranks = start_waiting_run(args, part, records, env)
    if process is None:
        return
    try:
        os.kill(ranks[0], signal.SIGINT)
        temporary = os.path.join(part, "checkpoint.bin.tmp")
        started = time.monotonic()
        while not os.path.exists(temporary) and process.poll() is None and time.monotonic() - started < 60:
            time.sleep(0.02)
        if not os.path.exists(temporary):
            fail(f"the clean stop never began its checkpoint:\n{end_job(process)}")
            return
        time.sleep(0.5)  # past the 0.2 s in which a second signal counts as the same Ctrl-C
        sent = time.monotonic()
        os.kill(ranks[0], signal.SIGINT)
        output = process.communicate(timeout=SLOW_FSYNC_SECONDS / 2)[0]
        took = time.monotonic() - sent
    except subprocess.TimeoutExpired:
        end_job(process)
        fail(f"the second SIGINT did not end the run within {SLOW_FSYNC_SECONDS / 2:.0f} s "
             f"(it waited for the checkpoint's fsync)")
        return
    output += rank_stderr(records)
    statuses = rank_statuses(records)
    if statuses != {"rank0.status": 130}:
        fail(f"rank statuses {statuses}, expected 130 (128 + SIGINT) from the one rank")
    if "apfsim: second signal: stopping at once" not in output:
        fail(f"no 'second signal: stopping at once' message:\n{output}")
    if "interrupted at t =" in output:
        fail(f"the stop finished although it was waiting in the checkpoint's fsync:\n{output}")
    if os.path.exists(os.path.join(part, "checkpoint.bin")):
        fail("checkpoint.bin exists: the checkpoint was completed")
    check_rows(args, part, args.wait_at, data_files(part))
    counts = [len(rows_of(os.path.join(part, name))) for name in data_files(part)]
    if not FAILURES:
        print(f"restart_check second: ok: the second SIGINT ended the stop in its checkpoint's fsync (the job ended "
              f"{took:.2f} s after it), status 130; no checkpoint.bin; {len(counts)} files of complete rows "
              f"({min(counts)} to {max(counts)} rows)")


def head_checksum(data, head):
    """docs/output.md: the sum mod 2^64 of mix(i, w) over the head's 8-byte words but the
    two checksum words (4 and 5), mix(i, w) = splitmix64(w xor splitmix64(i))"""
    mask = (1 << 64) - 1

    def mix(z):
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        return z ^ (z >> 31)

    total = 0
    for i in range(head // 8):
        if i not in (4, 5):
            total = (total + mix(int.from_bytes(data[8 * i:8 * i + 8], sys.byteorder) ^ mix(i))) & mask
    return total


def scenario_refuse(args):
    part = os.path.join(args.out, "part")
    shutil.rmtree(part, ignore_errors=True)
    command = base_command(args, part)
    done = run(launch(args, args.ranks, command))
    checkpoint = os.path.join(part, "checkpoint.bin")
    if done.returncode != 0 or not os.path.exists(checkpoint):
        fail(f"the run that writes a checkpoint failed or wrote none ({done.returncode}):\n{done.stdout}")
        return
    before = {name: open(os.path.join(part, name), "rb").read() for name in data_files(part)}
    with open(checkpoint, "rb") as handle:
        good = handle.read()
    cases = []
    cut = os.path.join(args.out, "cut.bin")
    with open(cut, "wb") as handle:
        handle.write(good[: len(good) // 2])
    cases.append(("truncated", cut, [], r"truncated or damaged checkpoint"))
    flipped = os.path.join(args.out, "flipped.bin")
    damaged = bytearray(good)
    damaged[len(damaged) // 2] ^= 0x10
    with open(flipped, "wb") as handle:
        handle.write(bytes(damaged))
    cases.append(("corrupted", flipped, [], r"corrupted checkpoint: checksum [0-9a-f]{16} of its (head|states)"))
    # the last robot's vy: read by its owner alone, the checksum summed over the ranks
    flipped_state = os.path.join(args.out, "flipped_state.bin")
    damaged = bytearray(good)
    damaged[-3] ^= 0x01
    with open(flipped_state, "wb") as handle:
        handle.write(bytes(damaged))
    cases.append(("corrupted state", flipped_state, [], r"corrupted checkpoint: checksum [0-9a-f]{16} of its states"))
    # a checkpoint of format 2 (an earlier apfsim's): the version word, bytes 8-11
    older = os.path.join(args.out, "older.bin")
    damaged = bytearray(good)
    damaged[8:12] = (2).to_bytes(4, sys.byteorder)
    with open(older, "wb") as handle:
        handle.write(bytes(damaged))
    cases.append(("older format", older, [], r"checkpoint format 2, written by an earlier apfsim; this apfsim reads "
                                              r"format 3 only"))
    # its "metrics" section renamed, the head checksum made anew as docs/output.md defines it:
    # the restart finds no section of that name
    renamed = os.path.join(args.out, "renamed.bin")
    damaged = bytearray(good)
    n_robots, n_sections = (int.from_bytes(damaged[at:at + 8], sys.byteorder, signed=True) for at in (64, 80))
    names = [bytes(damaged[96 + 32 * k:112 + 32 * k]).rstrip(b"\0") for k in range(n_sections)]
    if b"metrics" not in names:
        fail(f"the checkpoint's sections are {names}, without \"metrics\"")
    else:
        k = names.index(b"metrics")
        damaged[96 + 32 * k:112 + 32 * k] = b"metricz".ljust(16, b"\0")
        head = len(damaged) - 32 * n_robots
        damaged[32:40] = head_checksum(damaged, head).to_bytes(8, sys.byteorder)
        with open(renamed, "wb") as handle:
            handle.write(bytes(damaged))
        cases.append(("section missing", renamed, [], r'the checkpoint has no section "metrics"'))
    other = os.path.join(args.out, "other.bin")
    with open(other, "wb") as handle:
        handle.write(b"# not a checkpoint\n" * 10)
    cases.append(("not a checkpoint", other, [], r"not an apfsim checkpoint"))
    cases.append(("missing", os.path.join(args.out, "missing.bin"), [], r"cannot open the checkpoint"))
    cases.append(("another configuration", checkpoint, ["--set", "control.gain=2.5"],
                  r"written by another configuration \(first difference: .*gain"))
    for label, path, extra, pattern in cases:
        records = os.path.join(args.out, "records_" + label.replace(" ", "_"))
        shutil.rmtree(records, ignore_errors=True)
        # every rank must record its own status: mpirun must not kill the others when the
        # first exits 1
        result = run(launch(args, args.ranks, command + extra + ["--restart", path], records),
                     env=dict(os.environ, OMPI_MCA_orte_abort_on_non_zero_status="0"))
        statuses = rank_statuses(records)
        if len(statuses) != args.ranks or any(v != 1 for v in statuses.values()):
            fail(f"{label}: rank statuses {statuses}, expected 1 on each of {args.ranks} ranks")
        printed = [r for r in glob.glob(os.path.join(records, "rank*.stderr"))
                   if re.search(pattern, open(r).read())]
        if len(printed) != 1:
            fail(f"{label}: {len(printed)} ranks printed /{pattern}/ (expected one):\n{result.stdout}")
    after = {name: open(os.path.join(part, name), "rb").read() for name in data_files(part)}
    if before != after:
        fail("a refused restart changed the run's files")
    if not FAILURES:
        print(f"restart_check refuse: ok: {len(cases)} bad restarts refused with status 1 on every rank, "
              f"one message each, files untouched")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scenario", choices=["signal", "kill", "second", "refuse"])
    parser.add_argument("--apfsim", required=True, help="the program of the uninterrupted runs and restarts")
    parser.add_argument("--apfsim-wait", help="apfsim_wait, the program of the run that is interrupted")
    parser.add_argument("--wait-at", type=int, help="the step at which that run waits for its signal")
    parser.add_argument("--launch", default="mpirun", choices=["mpirun", "direct"])
    parser.add_argument("--rank-record", required=True)
    parser.add_argument("--mpirun", required=True, help="the launcher and its -np flag, as one string")
    parser.add_argument("--out", required=True)
    parser.add_argument("--config", default="configs/case2_navigation.cfg")
    parser.add_argument("--ranks", type=int, default=3)
    parser.add_argument("--restart-ranks", default=None, help="the restart's rank count, or counts (2,4): one restart each")
    parser.add_argument("--signal", default="INT", choices=["INT", "TERM"])
    parser.add_argument("--to", default="rank", choices=["rank", "mpirun"])
    parser.add_argument("--set", action="append")
    parser.add_argument("--shim", help="tests/errors' LD_PRELOAD shim (scenario second)")
    args = parser.parse_args()
    args.restart_ranks = [int(q) for q in args.restart_ranks.split(",")] if args.restart_ranks else [args.ranks]
    if args.scenario != "refuse" and (not args.apfsim_wait or args.wait_at is None):
        parser.error(f"scenario {args.scenario} needs --apfsim-wait and --wait-at")
    if args.launch == "direct" and (args.ranks != 1 or args.restart_ranks != [1] or args.scenario != "signal"
                                    or args.to != "rank"):
        parser.error("--launch direct: scenario signal to the rank, on 1 rank, restarted on 1 rank")
    os.makedirs(args.out, exist_ok=True)
    {"signal": scenario_signal, "kill": scenario_kill, "second": scenario_second,
     "refuse": scenario_refuse}[args.scenario](args)
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
