# Tests of the stability advisor, the energy budget and the rigidity check (issue 10;
# docs/model.md), all labelled "numerics". Included from tests/CMakeLists.txt, whose
# APFSIM_MPI_ENV, APFSIM_VENV_PYTHON, APFSIM_TEST_OUT, apfsim_mpi_test and
# apfsim_failure_test it uses.
set(numerics_out ${APFSIM_TEST_OUT}/numerics)
set(numerics_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(grid6 tests/numerics/configs/grid6.cfg)
set(grid20 tests/numerics/configs/grid20.cfg)

function(numerics_labels)
  set_tests_properties(${ARGN} PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" LABELS numerics TIMEOUT 900)
endfunction()

# ---------------------------------------------------------------------------------------
# The pure modules: stability polynomials and regions, the step coupling's amplification,
# exact against Lanczos, rigidity of graphs known by hand, energy terms and dE/dt = -D
# ---------------------------------------------------------------------------------------
add_executable(test_numerics test_numerics.c)
target_link_libraries(test_numerics PRIVATE apfsim_core apfsim_warnings)
add_test(NAME numerics_unit COMMAND test_numerics ${grid6} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
numerics_labels(numerics_unit)

# ---------------------------------------------------------------------------------------
# Predicted against measured stability limits (measure_limit.py: bisection on the step,
# blow-up criterion in its header), within 10 %
# ---------------------------------------------------------------------------------------
# numerics_limit(NAME CONFIG [--kick KEY=VALUE | --kick-all V] [--set KEY=VALUE ...])
# Numerical results, not memory safety: with the sanitizers (ten times slower, and these
# make hundreds of runs) they are left out; the --check and run tests below stay.
function(numerics_limit name config)
  if(APFSIM_SANITIZE)
    return()
  endif()
  add_test(NAME numerics_limit_${name}
           COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/measure_limit.py --apfsim $<TARGET_FILE:apfsim>
                   --config ${config} --work ${numerics_out}/limit_${name} ${ARGN}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  numerics_labels(numerics_limit_${name})
endfunction()
# Kicks: an initial velocity of robot 0 that excites the fast modes in the linear regime;
# the held-force scheme grows slowly just above its limit (about (h omega^2/2 - c)/2 per
# second), so its runs are longer and kicked harder, to see the growth through what the
# control input causes
set(kick --kick "robots[0].velocity=[0.0,0.3]")
set(hard_kick --kick "robots[0].velocity=[0.0,1.0]")
numerics_limit(case2_rk4 configs/case2_navigation.cfg ${kick})
numerics_limit(case2_step configs/case2_navigation.cfg ${hard_kick} --set simulation.coupling=step
               --set simulation.t_end=16)
numerics_limit(case2_dopri configs/case2_navigation.cfg ${kick} --set simulation.integrator=arkode
               --set arkode.method=ARKODE_DORMAND_PRINCE_7_4_5)
numerics_limit(stiff_rk4 configs/stiff_imex.cfg ${kick} --set simulation.integrator=rk4)
numerics_limit(case1_rk4 configs/case1_quadratic.cfg ${kick})
numerics_limit(case1_step configs/case1_quadratic.cfg ${hard_kick} --set simulation.coupling=step
               --set simulation.t_end=16)
numerics_limit(five_robots_rk4 tests/configs/five_robots.cfg ${kick})
# own cases: a 6 x 6 grid (exact path; unequal masses, k_d = 5 and k_d = 0) and a 20 x 20
# grid (400 robots: the Lanczos path)
numerics_limit(grid6_rk4 ${grid6} ${hard_kick})
numerics_limit(grid6_step ${grid6} ${hard_kick} --set simulation.coupling=step)
numerics_limit(grid6_undamped_rk4 ${grid6} ${hard_kick} --set formation.damping=0)
# (its fastest mode lives away from robot 0: every robot is kicked)
numerics_limit(grid6_undamped_step ${grid6} --kick-all 0.3 --set formation.damping=0 --set simulation.coupling=step
               --set simulation.t_end=8)
numerics_limit(grid20_rk4 ${grid20} ${hard_kick})
numerics_limit(grid20_step ${grid20} ${hard_kick} --set simulation.coupling=step)

# ---------------------------------------------------------------------------------------
# The energy budget closes and converges at order 4 (budget_order.py): gradient law with
# k_d = 0 (case 1), k_d > 0 and unequal masses (five robots, grid); the normalized law's
# power balance (case 2)
# ---------------------------------------------------------------------------------------
function(numerics_budget name config steps)
  if(APFSIM_SANITIZE)
    return()
  endif()
  add_test(NAME numerics_budget_${name}
           COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/budget_order.py --apfsim $<TARGET_FILE:apfsim>
                   --config ${config} --steps ${steps} ${ARGN}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  numerics_labels(numerics_budget_${name})
endfunction()
numerics_budget(case1 configs/case1_quadratic.cfg 400 --set simulation.t_end=2.0)
numerics_budget(five_robots tests/configs/five_robots.cfg 1000 --set simulation.t_end=2.0)
# rows every 10 steps: the samples between rows (powers only) feed the same quadrature
numerics_budget(five_robots_rows tests/configs/five_robots.cfg 1000 --set simulation.t_end=2.0
                --set simulation.output_every=10)
numerics_budget(grid6 ${grid6} 200 --set simulation.t_end=1.0)
numerics_budget(case2_power_balance configs/case2_navigation.cfg 1000 --set simulation.t_end=2.0
                --tolerance 1e-5)

# ---------------------------------------------------------------------------------------
# --check prints the advisor and the rigidity
# ---------------------------------------------------------------------------------------
function(numerics_check name regex)
  add_test(NAME numerics_check_${name} COMMAND $<TARGET_FILE:apfsim> --check ${ARGN}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  numerics_labels(numerics_check_${name})
  set_tests_properties(numerics_check_${name} PROPERTIES PASS_REGULAR_EXPRESSION "${regex}")
endfunction()
numerics_check(case2
  "largest stable step: 0\\.0212 \\(rk4, stage\\); 0\\.000333 \\(step coupling.*this run: h = 0\\.0005 is within.*infinitesimally rigid \\(rank 3 = 2N - 3"
  configs/case2_navigation.cfg)
# the 2005 scheme (configs/2005/case2_2005.cfg): step coupling and the probe
set(scheme_2005 --set simulation.coupling=step --set potential.gradient=probe)
numerics_check(case2_2005
  "this run: h = 0\\.0005 EXCEEDS the limit 0\\.000333[0-9]* \\(step coupling\\)" configs/case2_navigation.cfg
  ${scheme_2005})
numerics_check(stiff_imex "imex \\(ARKODE_ARK436L2SA_ERK_6_3_4\\): not limited by the springs" configs/stiff_imex.cfg)
numerics_check(square "NOT rigid: rank 4 < 2N - 3 = 5 .*rigid parts .*: \\{A B\\} \\{B C\\} \\{C D\\} \\{A D\\}"
  tests/numerics/configs/square.cfg)
numerics_check(chain "NOT rigid: rank 4 < 2N - 3 = 7 \\(3 internal degrees of freedom" tests/numerics/configs/chain.cfg)
numerics_check(grid6 "infinitesimally rigid \\(rank 69 = 2N - 3, 110 edges" ${grid6})
numerics_check(grid20 "Lanczos.*generically rigid \\(rank 797 = 2N - 3, 1482 edges; generic rank by the \\(2,3\\) pebble game"
  ${grid20})

# ---------------------------------------------------------------------------------------
# Before the first step: warn (default), refuse, ignore
# ---------------------------------------------------------------------------------------
apfsim_failure_test(numerics_refuse 2
  "the step h = 0\\.01 exceeds the largest stable step 0\\.00366 of rk4, stage .*simulation\\.steps >= 2188.*formation\\.stiffness <= .*arkode\\.imex = true"
  STATUS 1 ARGS -q configs/stiff_imex.cfg --set simulation.integrator=rk4 --set simulation.stability=refuse
                -o ${numerics_out}/refused)
apfsim_mpi_test(numerics_warn 2 -q configs/case2_navigation.cfg ${scheme_2005} --set simulation.t_end=0.05
                --set simulation.steps=100 -o ${numerics_out}/warn)
apfsim_mpi_test(numerics_ignore 1 -q configs/case2_navigation.cfg ${scheme_2005} --set simulation.t_end=0.05
                --set simulation.steps=100 --set simulation.stability=ignore -o ${numerics_out}/ignore)
apfsim_mpi_test(numerics_warn_rigidity 1 -q tests/numerics/configs/square.cfg -o ${numerics_out}/square)
set_tests_properties(numerics_warn PROPERTIES PASS_REGULAR_EXPRESSION
  "warning: configs/case2_navigation\\.cfg: simulation\\.steps: the step h = 0\\.0005 exceeds the largest stable step 0\\.000333 of step coupling.*coupling = \"stage\"")
set_tests_properties(numerics_ignore PROPERTIES FAIL_REGULAR_EXPRESSION "warning")
set_tests_properties(numerics_warn_rigidity PROPERTIES PASS_REGULAR_EXPRESSION "warning: the formation graph is not rigid")
set_tests_properties(numerics_warn numerics_ignore numerics_warn_rigidity numerics_refuse PROPERTIES LABELS numerics)

# ---------------------------------------------------------------------------------------
# diagnostics.dat: the same rows on 1 and 3 ranks (to rounding: its sums are grouped by
# rank), the summary lines, and plot_energy.py draws it
# ---------------------------------------------------------------------------------------
foreach(np 1 3)
  apfsim_mpi_test(numerics_diagnostics_np${np} ${np} configs/case2_navigation.cfg --set simulation.t_end=1.0
                  -o ${numerics_out}/diagnostics_np${np})
  set_tests_properties(numerics_diagnostics_np${np} PROPERTIES FIXTURES_SETUP numerics_diagnostics LABELS numerics
    PASS_REGULAR_EXPRESSION "power balance    E = kinetic \\+ springs: E\\(t_start\\) = .* max relative [0-9.e-]+ .*diagnostics\\.dat")
endforeach()
add_test(NAME numerics_diagnostics_decomposition
         COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/same_diagnostics.py ${numerics_out}/diagnostics_np1
                 ${numerics_out}/diagnostics_np3)
add_test(NAME numerics_plot_energy
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/plot_energy.py ${numerics_out}/diagnostics_np3
                 -o ${numerics_out}/energy.png)
set_tests_properties(numerics_diagnostics_decomposition numerics_plot_energy PROPERTIES
                     FIXTURES_REQUIRED numerics_diagnostics LABELS numerics
                     ENVIRONMENT "MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig")
