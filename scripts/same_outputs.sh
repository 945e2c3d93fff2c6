#!/usr/bin/env bash
# Runs every shipped configuration (configs/*.cfg, configs/2005/*.cfg) with an apfsim binary
# and keeps the data files, so that a restructuring can be checked byte for byte:
#
#   scripts/same_outputs.sh run  APFSIM DIR [RANKS]   # outputs of every config into DIR/<config>/
#   scripts/same_outputs.sh diff DIR_BEFORE DIR_AFTER # cmp of every data file; exit 1 on a difference
#
# Data files: Robot*.dat, robots.dat, edges.dat, diagnostics.dat, trajectory.h5 (run.cfg and
# summary.json name the binary's path and times, so they are not compared). A configuration that
# stops with an error (configs/2005/case2_paper.cfg) is compared too: its rows up to the stop.
# configs/swarm_grid_1000.cfg writes no data files by default; it runs with text output.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_mpi_yield_when_idle=1

case "${1:-}" in
run)
  apfsim=$(realpath "$2") dir=$3 ranks=${4:-3}
  mkdir -p "$dir"
  # a session directory of its own: Open MPI 4's shared /tmp/ompi.<host>.<uid> races between
  # jobs that start and end together (open-mpi/ompi#8510); ignored by other MPIs
  OMPI_MCA_orte_tmpdir_base=$(mktemp -d "${TMPDIR:-/tmp}/apfsim-same.XXXXXX")
  export OMPI_MCA_orte_tmpdir_base
  trap 'rm -rf "$OMPI_MCA_orte_tmpdir_base"' EXIT
  for cfg in "$root"/configs/*.cfg "$root"/configs/2005/*.cfg; do
    name=$(basename "$cfg" .cfg)
    extra=()
    [ "$name" = swarm_grid_1000 ] && extra=(--set simulation.output_format=\"text\" --set robots.rows=100 --set robots.cols=100)
    mpiexec -n "$ranks" "$apfsim" -q --overwrite -o "$dir/$name" "${extra[@]}" "$cfg" >"$dir/$name.log" 2>&1
    echo "$name: exit $?"
  done
  ;;
diff)
  before=$2 after=$3 files=0 differ=0
  for d in "$before"/*/; do
    name=$(basename "$d")
    for f in "$d"Robot*.dat "$d"robots.dat "$d"edges.dat "$d"diagnostics.dat "$d"trajectory.h5; do
      [ -e "$f" ] || continue
      files=$((files + 1))
      cmp -s "$f" "$after/$name/$(basename "$f")" || { echo "differs: $name/$(basename "$f")"; differ=$((differ + 1)); }
    done
  done
  echo "$files files compared, $differ differ"
  [ "$differ" -eq 0 ] && [ "$files" -gt 0 ]
  ;;
*)
  sed -n '2,12p' "$0"
  exit 2
  ;;
esac
