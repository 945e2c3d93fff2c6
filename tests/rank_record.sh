#!/bin/sh
# rank_record.sh DIR PROGRAM [ARG ...]: run under mpirun in place of PROGRAM; runs PROGRAM
# and records this rank's stdout, stderr and exit status in DIR/rank<R>.stdout, .stderr
# and .status (and when it ended, in .ended: seconds since the epoch), R =
# OMPI_COMM_WORLD_RANK (Open MPI) or PMI_RANK (MPICH). tests/run_check.py
# --ranks-dir DIR then checks every rank's status and which ranks printed the error.
# A rank killed from outside (another rank's MPI_Abort, a signal) records no status.
dir=$1
shift
# the wrapper outlives the rank's clean stop on SIGINT / SIGTERM (mpirun signals the whole
# process group), so that it can record the status; the program sets its own handlers
trap '' INT TERM
rank=${OMPI_COMM_WORLD_RANK:-${PMI_RANK:?rank_record.sh: not started by mpirun (no OMPI_COMM_WORLD_RANK or PMI_RANK)}}
"$@" >"$dir/rank$rank.stdout" 2>"$dir/rank$rank.stderr"
status=$?
date +%s.%N >"$dir/rank$rank.ended" 2>/dev/null # when the program ended, for timings
# into place whole: a reader never sees an empty status file
echo "$status" >"$dir/rank$rank.status.tmp" && mv "$dir/rank$rank.status.tmp" "$dir/rank$rank.status"
exit "$status"
