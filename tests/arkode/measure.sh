#!/bin/sh
# Re-measures the tables of docs/integrators.md (not a ctest test: it takes about 2 minutes).
# Usage, from the repository root after building:  tests/arkode/measure.sh [BUILD_DIR] [RANKS]
# Each row: steps, right-hand side evaluations, max |q - q_ref| over the robots at every
# 0.01 s, and the integration's wall time (max over ranks, median of 5 runs, no output).
set -e
build=${1:-build/release}
ranks=${2:-3}
tool="$build/tests/arkode/test_arkode"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
export OMPI_MCA_mpi_yield_when_idle=1
run() { mpiexec -n "$ranks" "$tool" compare "$@" --repeat 5; }
A=simulation.integrator=arkode
DP=arkode.method=ARKODE_DORMAND_PRINCE_7_4_5
VE=arkode.method=ARKODE_VERNER_8_5_6

echo "## case 2 (configs/case2_navigation.cfg) against tests/reference/case2 (DOP853, 1e-12)"
run configs/case2_navigation.cfg --reference tests/reference/case2 \
    --run rk4 simulation.steps=16000 \
    --run rk4 simulation.steps=3200 \
    --run rk4 simulation.steps=1600 \
    --run arkode-rk4 $A simulation.steps=16000 \
    --run verner $A $VE simulation.steps=1600 \
    --run verner $A $VE simulation.steps=800 \
    --run fehlberg-13 $A arkode.method=ARKODE_FEHLBERG_13_7_8 simulation.steps=800 \
    --run dopri-adaptive $A $DP arkode.adaptive=true arkode.rtol=1e-6 arkode.atol=1e-6 simulation.steps=800 \
    --run dopri-adaptive $A $DP arkode.adaptive=true arkode.rtol=1e-8 arkode.atol=1e-8 simulation.steps=800 \
    --run dopri-adaptive $A $DP arkode.adaptive=true arkode.rtol=1e-10 arkode.atol=1e-10 simulation.steps=800 \
    --run verner-adaptive $A $VE arkode.adaptive=true arkode.rtol=1e-10 arkode.atol=1e-10 simulation.steps=800

echo "## the stiff case (configs/stiff_imex.cfg, k_s = 1e5) against hand-written RK4 at h = 1.25e-4"
run configs/stiff_imex.cfg --reference-run simulation.integrator=rk4 simulation.dt=1.25e-4 \
    --run rk4 simulation.integrator=rk4 simulation.dt=0.01 \
    --run rk4 simulation.integrator=rk4 simulation.dt=0.005 \
    --run rk4 simulation.integrator=rk4 simulation.dt=0.0025 \
    --run rk4 simulation.integrator=rk4 simulation.dt=0.001 \
    --run dopri-adaptive arkode.imex=false $DP arkode.adaptive=true arkode.rtol=1e-6 arkode.atol=1e-8 \
    --run dopri-adaptive arkode.imex=false $DP arkode.adaptive=true arkode.rtol=1e-8 arkode.atol=1e-10 \
    --run imex \
    --run imex simulation.dt=0.005 \
    --run imex-324 arkode.method=ARKODE_ARK324L2SA_ERK_4_2_3 \
    --run imex-548 arkode.method=ARKODE_ARK548L2SAb_ERK_8_4_5 \
    --run imex-adaptive arkode.adaptive=true arkode.rtol=1e-4 arkode.atol=1e-6 \
    --run imex-adaptive arkode.adaptive=true arkode.rtol=1e-6 arkode.atol=1e-8

for ks in 1e6 1e7; do
    echo "## the stiff case with k_s = $ks against hand-written RK4 at h = 5e-5"
    run configs/stiff_imex.cfg --reference-run simulation.integrator=rk4 simulation.dt=5e-5 formation.stiffness=$ks \
        --run rk4 simulation.integrator=rk4 simulation.dt=0.001 formation.stiffness=$ks \
        --run rk4 simulation.integrator=rk4 simulation.dt=5e-4 formation.stiffness=$ks \
        --run rk4 simulation.integrator=rk4 simulation.dt=2.5e-4 formation.stiffness=$ks \
        --run imex formation.stiffness=$ks
done

echo "## the stiff case with k_s = 1e8 against hand-written RK4 at h = 2.5e-5 (samples every 0.02)"
run configs/stiff_imex.cfg --sample 0.02 \
    --reference-run simulation.integrator=rk4 simulation.dt=2.5e-5 formation.stiffness=1e8 \
    --run rk4 simulation.integrator=rk4 simulation.dt=2e-4 formation.stiffness=1e8 \
    --run rk4 simulation.integrator=rk4 simulation.dt=1e-4 formation.stiffness=1e8 \
    --run imex formation.stiffness=1e8 \
    --run imex simulation.dt=0.02 formation.stiffness=1e8
