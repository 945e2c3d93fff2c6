#!/usr/bin/env bash
# The main job: bootstrap, build (release), run case 2 of the 2005 project on 3 MPI
# ranks, print where the files are, and draw the case-2 figures.
# Usage: scripts/demo.sh [CONFIG]   (default: configs/case2_navigation.cfg)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
scripts/bootstrap.sh
config=${1:-configs/case2_navigation.cfg}

cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc 2>/dev/null || echo 2)" >/dev/null

# Open MPI refuses root and more ranks than cores unless told; harmless otherwise.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1 OMPI_MCA_mpi_yield_when_idle=1
# a session directory of its own: Open MPI 4's shared /tmp/ompi.<host>.<uid> races between
# jobs that start and end together (open-mpi/ompi#8510); ignored by other MPIs
OMPI_MCA_orte_tmpdir_base=$(mktemp -d "${TMPDIR:-/tmp}/apfsim-demo.XXXXXX")
export OMPI_MCA_orte_tmpdir_base
trap 'rm -rf "$OMPI_MCA_orte_tmpdir_base"' EXIT
outdir=$(build/release/apfsim --check "$config" | sed -n 's/^  output_dir = "\(.*\)";$/\1/p')
# --overwrite: the demo replaces its own earlier run (apfsim refuses to otherwise)
mpiexec -n 3 build/release/apfsim --overwrite "$config"

echo
echo "Data: $outdir/Robot<name>.dat (columns t x vx y vy), resolved configuration: $outdir/run.cfg"
py=.venv/bin/python
export PYTHONPATH="$root/scripts${PYTHONPATH:+:$PYTHONPATH}"   # this tree's apfsim_plot
export MPLBACKEND=Agg
"$py" -m apfsim_plot trajectories "$outdir" -o "$outdir/trajectories.png"
"$py" -m apfsim_plot formation "$outdir" -o "$outdir/formation.png"
"$py" -m apfsim_plot potential "$outdir" -o "$outdir/potential.png"
echo "Figures: $outdir/trajectories.png, $outdir/formation.png, $outdir/potential.png"
