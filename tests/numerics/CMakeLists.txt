# Tests of the stability advisor, the energy budget and the rigidity check (issue 10;
# docs/model.md), all labelled "numerics". Included from tests/CMakeLists.txt, whose
# APFSIM_MPI_ENV, APFSIM_VENV_PYTHON, APFSIM_TEST_OUT and runners (apfsim_checked_test,
# apfsim_run_test, apfsim_failure_test: each test checks its exact exit status and what it
# claims) it uses. Regexes cannot hold ";": \x3b.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(numerics_out ${APFSIM_TEST_OUT}/numerics)
set(numerics_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(grid6 tests/numerics/configs/grid6.cfg)
set(grid20 tests/numerics/configs/grid20.cfg)

function(numerics_labels)
  set_tests_properties(${ARGN} PROPERTIES LABELS numerics)
endfunction()

# ---------------------------------------------------------------------------------------
# The pure modules: stability polynomials and regions, the step coupling's amplification,
# exact against Lanczos, rigidity of graphs known by hand, energy terms and dE/dt = -D
# ---------------------------------------------------------------------------------------
add_executable(test_numerics test_numerics.c)
target_link_libraries(test_numerics PRIVATE apfsim_core apfsim_warnings)
apfsim_checked_test(numerics_unit EXPECT "^test_numerics: [1-9][0-9]* passed, 0 failed$"
                    COMMAND $<TARGET_FILE:test_numerics> ${grid6})
numerics_labels(numerics_unit)

# ---------------------------------------------------------------------------------------
# Predicted against measured stability limits (measure_limit.py: bisection on the step,
# blow-up criterion in its header), within 10 %
# ---------------------------------------------------------------------------------------
# numerics_limit(NAME CONFIG [--kick KEY=VALUE | --kick-all V] [--set KEY=VALUE ...])
# Numerical results, not memory safety: not labelled sanitize (they make hundreds of runs;
# the --check and run tests below are).
function(numerics_limit name config)
  # its verdict line: "ok: CONFIG ... predicted P measured M (...); difference D % (tolerance 10 %)"
  apfsim_checked_test(numerics_limit_${name} TIMEOUT 900 CLEAN ${numerics_out}/limit_${name}
    EXPECT "^ok: [^ ]+ .*: predicted [0-9.e+-]+ measured [0-9.e+-]+ \\(stable at h = [0-9.e+-]+, unstable at h = [0-9.e+-]+\\)\\x3b difference [0-9.]+ % \\(tolerance 10 %\\)$"
    REJECT "^FAIL"
    COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/measure_limit.py --apfsim $<TARGET_FILE:apfsim>
            --config ${config} --work ${numerics_out}/limit_${name} ${ARGN})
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
# The energy budget (issue 17): apfsim's max relative residual against an independent
# augmented RK4 in numpy (budget_reference.py compare: within 1.5x at S and 2 S steps, the
# ratio S -> 2 S in a measured range), and diagnostics.dat's residual column at order 4 at
# every row (budget_reference.py order: S, 2 S, 4 S steps)
# ---------------------------------------------------------------------------------------
function(numerics_reference name ranks config steps)
  if(APFSIM_SANITIZE)
    return()
  endif()
  apfsim_checked_test(numerics_budget_${name} TIMEOUT 900
    EXPECT "^ok: [^ ]+ .*: ${steps} steps: apfsim [0-9.e+-]+, reference [0-9.e+-]+ \\(x[0-9.]+\\)\\x3b .*ratio apfsim [0-9.]+, reference [0-9.]+ \\(need "
    REJECT "^FAIL"
    COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/budget_reference.py compare --apfsim $<TARGET_FILE:apfsim>
            --mpirun "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks}" --config ${config} --steps ${steps} ${ARGN})
  numerics_labels(numerics_budget_${name})
endfunction()
set(triangle tests/numerics/configs/triangle_damped.cfg)
# issue 17's case (measured: 5.625e-8 and 2.990e-9, ratio 18.8, apfsim = reference to 4 digits)
numerics_reference(triangle 2 ${triangle} 1600)
numerics_reference(triangle_arkode 2 ${triangle} 1600 --set simulation.integrator=arkode)
# case 1 (k_d = 0): 6.21e-9, 1.68e-10, ratio 37.1 in both
numerics_reference(case1 2 configs/case1_quadratic.cfg 1600 --ratio-min 30 --ratio-max 45)
# five robots over 2 s: 3.057e-9, 1.956e-10, ratio 15.6 (over its 10 s: 2.01e-9, 1.29e-10,
# 15.6, but 25 times longer); 6 x 6 grid: 1.24e-11, 8.47e-13, ratio 14.7
numerics_reference(five_robots 3 tests/configs/five_robots.cfg 1000 --set simulation.t_end=2.0)
numerics_reference(grid6 3 ${grid6} 1000)
# case 2, the normalized law's power balance over 2 s (1.79e-10 and 4.11e-12, ratio 43.6;
# the reference 1.95e-10: on 3 ranks the scale sums each rank's |P|)
numerics_reference(case2_power_balance 3 configs/case2_navigation.cfg 1000 --set simulation.t_end=2.0
                   --ratio-min 35 --ratio-max 55)
# order 4 at every row, from the first (measured misfits 0.150 and 0.076, first rows 4.11;
# the quadrature before: 0.71 and 0.55, first rows 2.4 .. 3.6)
if(NOT APFSIM_SANITIZE)
  apfsim_checked_test(numerics_budget_order_rows TIMEOUT 900
    EXPECT "^ok: [^ ]+ .*: 401 rows at 400, 800, 1600 steps: max \\|R_h - 16 R_h/2\\| / max \\|R_h\\| = [0-9.]+, [0-9.]+ "
    REJECT "^FAIL"
    COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/budget_reference.py order --apfsim $<TARGET_FILE:apfsim>
            --mpirun "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2" --config ${triangle} --steps 400
            --set simulation.t_end=2 --set simulation.output_every=1)
  numerics_labels(numerics_budget_order_rows)
endif()
# the 2005 scheme's budget is its own (held forces): first order (measured 1.00)
function(numerics_budget name config steps)
  if(APFSIM_SANITIZE)
    return()
  endif()
  # its verdict line: "ok: CONFIG ...: max |R| = A at STEPS steps, B at 2 STEPS steps: order P
  # (need >= 3.5); relative Q (need <= TOL)"
  math(EXPR fine "2 * ${steps}")
  apfsim_checked_test(numerics_budget_${name} TIMEOUT 900
    EXPECT "^ok: [^ ]+ .*: max \\|R\\| = [0-9.e+-]+ at ${steps} steps, [0-9.e+-]+ at ${fine} steps: order [0-9.]+ \\(need >= [0-9.]+\\)\\x3b relative [0-9.e+-]+ \\(need <= [0-9.e+-]+\\)$"
    REJECT "^FAIL"
    COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/budget_order.py --apfsim $<TARGET_FILE:apfsim>
            --config ${config} --steps ${steps} ${ARGN})
  numerics_labels(numerics_budget_${name})
endfunction()
numerics_budget(step_coupling ${triangle} 1600 --set simulation.coupling=step --min-order 0.9 --tolerance 1e-3)
# ARKode's Heun-Euler (c = 0, 1, not first-same-as-last): its second stage is at t_n + h,
# the time of the next step's first stage, evaluated before the step returns; the stages
# named by ARKode's post-process-stage hook, not by time (measured: relative 1.81e-5, order
# 3.6; the time-matched stages, which took the next step's first for the second, 4.64e-5)
numerics_budget(arkode_heun_euler ${triangle} 800 --set simulation.integrator=arkode
                --set arkode.method=ARKODE_HEUN_EULER_2_1_2 --min-order 1.8 --tolerance 3e-5)
# ARKode adaptive: the stages of every accepted step (Dormand-Prince, rows every 10 steps:
# measured 8.1e-11 relative; the quadrature on the rows before: 1.3e-5)
apfsim_run_test(numerics_budget_adaptive 2
  EXPECT "^  energy budget    .*max relative [0-9.]+e-1[0-9] \\(t = "
  REJECT "found not all stages"
  ARGS configs/case1_quadratic.cfg --set simulation.integrator=arkode --set arkode.method=ARKODE_DORMAND_PRINCE_7_4_5
       --set arkode.adaptive=true --set simulation.t_end=2 --set simulation.steps=400 --set simulation.output_every=10
       -o ${numerics_out}/budget_adaptive)
numerics_labels(numerics_budget_adaptive)

# ---------------------------------------------------------------------------------------
# --check prints the advisor and the rigidity (stdout, one "# ..." line each, every line
# checked: the table of limits, this run's verdict, the rigidity)
# ---------------------------------------------------------------------------------------
# numerics_check(NAME ARGS ... EXPECT REGEX ...)
function(numerics_check name)
  cmake_parse_arguments(PARSE_ARGV 1 N "" "" "ARGS;EXPECT")
  set(expect)
  foreach(regex IN LISTS N_EXPECT)
    list(APPEND expect EXPECT_STDOUT "${regex}")
  endforeach()
  apfsim_checked_test(numerics_check_${name} ${expect} COMMAND $<TARGET_FILE:apfsim> --check ${N_ARGS})
  numerics_labels(numerics_check_${name})
endfunction()
numerics_check(case2 ARGS configs/case2_navigation.cfg EXPECT
  "^# largest stable step: 0\\.0212 \\(rk4, stage\\)\\x3b 0\\.000333 \\(step coupling\\x3b 2c/omega_max\\^2 = 0\\.000333\\)$"
  "^# stability: this run: h = 0\\.0005 is within the limit 0\\.0212[0-9]* \\(rk4, stage\\)$"
  "^# rigidity: the formation graph is infinitesimally rigid \\(rank 3 = 2N - 3, 3 edges\\x3b SVD of the rigidity matrix")
# the 2005 scheme (configs/2005/case2_2005.cfg): step coupling and the probe
set(scheme_2005 --set simulation.coupling=step --set potential.gradient=probe)
numerics_check(case2_2005 ARGS configs/case2_navigation.cfg ${scheme_2005} EXPECT
  "^# stability: this run: h = 0\\.0005 EXCEEDS the limit 0\\.000333[0-9]* \\(step coupling\\)$")
numerics_check(stiff_imex ARGS configs/stiff_imex.cfg EXPECT
  "^# largest stable step: 0\\.00366 \\(rk4, stage\\)\\x3b .*\\x3b imex \\(ARKODE_ARK436L2SA_ERK_6_3_4\\): not limited by the springs, explicit part h <= [0-9.]+$"
  "^# stability: this run: h = 0\\.01 is within the limit [0-9.]+ \\(imex, explicit part\\)$")
numerics_check(square ARGS tests/numerics/configs/square.cfg EXPECT
  "^# rigidity: the formation graph is NOT rigid: rank 4 < 2N - 3 = 5 \\(1 internal degree of freedom\\x3b"
  "^# rigidity: its rigid parts \\(they move relative to each other\\): \\{A B\\} \\{B C\\} \\{C D\\} \\{A D\\}$")
numerics_check(chain ARGS tests/numerics/configs/chain.cfg EXPECT
  "^# rigidity: the formation graph is NOT rigid: rank 4 < 2N - 3 = 7 \\(3 internal degrees of freedom\\x3b")
numerics_check(grid6 ARGS ${grid6} EXPECT
  "^# rigidity: the formation graph is infinitesimally rigid \\(rank 69 = 2N - 3, 110 edges\\x3b SVD")
numerics_check(grid20 ARGS ${grid20} EXPECT
  "^# stability: linearization at t_start, fastest mode by Lanczos "
  "^# rigidity: the formation graph is generically rigid \\(rank 797 = 2N - 3, 1482 edges\\x3b generic rank by the \\(2,3\\) pebble game\\)$")

# The Lanczos path on the distributed operator (issue 15): a 2000-robot grid with ghosts
# (simulation.exchange = "neighbor") gives the same --check advisor lines and the same
# 1-step run's warning on 1, 2 and 4 ranks, and its omega_max and modal damping match a
# scipy reference (same_advice.py's header: every term of the product and the damping counts)
# Under the sanitizers, for its code paths: 180 robots (still Lanczos, ghosts on 4 ranks)
# on 1 and 4 ranks (2 ranks is the same path as 4).
set(lanczos_ranks_size "2000 robots, 7732 edges" "1, 2, 4" --ranks 1,2,4)
if(APFSIM_SANITIZE)
  set(lanczos_ranks_size "180 robots, 641 edges" "1, 4" --ranks 1,4 --rows 12 --cols 15)
endif()
list(POP_FRONT lanczos_ranks_size lanczos_ranks_counts lanczos_ranks_on)
apfsim_checked_test(numerics_lanczos_ranks TIMEOUT 600 CLEAN ${numerics_out}/lanczos_ranks
  EXPECT "^ok: ${lanczos_ranks_counts}, neighbor exchange: the same advice on ${lanczos_ranks_on} ranks .*omega_max [0-9.]+ \\(reference [0-9.]+, relative [0-9.e+-]+\\), Re lambda -[0-9.]+ \\(reference"
  REJECT "^FAIL"
  COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/same_advice.py --apfsim $<TARGET_FILE:apfsim>
          --mpiexec "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG}" --work ${numerics_out}/lanczos_ranks
          ${lanczos_ranks_size})
set_tests_properties(numerics_lanczos_ranks PROPERTIES LABELS "numerics;neighbor")
# above NUMERICS_RIGIDITY_MAX (20000) robots --check says the rigidity was not checked
numerics_check(rigidity_skipped ARGS configs/swarm_grid_1000.cfg --set robots.rows=150 --set robots.cols=150 EXPECT
  "^# stability: this run: h = 0\\.001 is within the limit [0-9.]+ \\(rk4, stage\\)$"
  "^# rigidity: not checked \\(N = 22500 > limit 20000\\)$")
# ... and so does the run, before its first step (2 ranks: the advisor's Lanczos path, too)
apfsim_run_test(numerics_rigidity_skipped_run 2
  EXPECT "^apfsim: note: rigidity: not checked \\(N = 22500 > limit 20000\\)$"
  REJECT "warning"
  ARGS -q configs/swarm_grid_1000.cfg --set robots.rows=150 --set robots.cols=150 --set simulation.steps=1
       --set simulation.t_end=0.001 -o ${numerics_out}/rigidity_skipped)
set_tests_properties(numerics_rigidity_skipped_run PROPERTIES LABELS numerics)

# ---------------------------------------------------------------------------------------
# Before the first step: warn (default), refuse, ignore
# ---------------------------------------------------------------------------------------
# refuse: status 1 on every rank, the message printed by one rank
apfsim_failure_test(numerics_refuse 2
  "the step h = 0\\.01 exceeds the largest stable step 0\\.00366 of rk4, stage .*simulation\\.steps >= 2188.*formation\\.stiffness <= .*arkode\\.imex = true"
  STATUS 1 ARGS -q configs/stiff_imex.cfg --set simulation.integrator=rk4 --set simulation.stability=refuse
                -o ${numerics_out}/refused)
# ... and on the Lanczos path (2000 robots, 3 ranks with ghosts: every rank analyses its
# share, rank 0 gives the verdict, every rank stops)
apfsim_failure_test(numerics_refuse_lanczos 3
  "the step h = 1 exceeds the largest stable step 0\\.[0-9]+ of rk4, stage .*\\(simulation\\.stability = \"refuse\"\\)$"
  STATUS 1 ARGS -q configs/swarm_grid_1000.cfg --set robots.rows=40 --set robots.cols=50 --set simulation.steps=1
                --set simulation.t_end=1.0 --set simulation.exchange=neighbor --set simulation.stability=refuse
                -o ${numerics_out}/refused_lanczos)
# warn: status 0, the warning printed once, and the run goes on to write every row
apfsim_run_test(numerics_warn 2
  EXPECT "^apfsim: warning: configs/case2_navigation\\.cfg: simulation\\.steps: the step h = 0\\.0005 exceeds the largest stable step 0\\.000333 of step coupling .*set simulation\\.coupling = \"stage\""
  REJECT "(?s)warning:.*warning:"
  FILES ${numerics_out}/warn/RobotA.dat:101 ${numerics_out}/warn/RobotB.dat:101
  ARGS -q configs/case2_navigation.cfg ${scheme_2005} --set simulation.t_end=0.05 --set simulation.steps=100
       -o ${numerics_out}/warn)
# ignore: the same run, no warning
apfsim_run_test(numerics_ignore 1 REJECT "warning"
  FILES ${numerics_out}/ignore/RobotA.dat:101
  ARGS -q configs/case2_navigation.cfg ${scheme_2005} --set simulation.t_end=0.05 --set simulation.steps=100
       --set simulation.stability=ignore -o ${numerics_out}/ignore)
# a formation that is not rigid: warned about, the run goes on
apfsim_run_test(numerics_warn_rigidity 1
  EXPECT "^apfsim: warning: the formation graph is not rigid \\(rank 4 of its rigidity matrix < 2N - 3 = 5\\)"
  FILES ${numerics_out}/square/RobotA.dat:2
  ARGS -q tests/numerics/configs/square.cfg -o ${numerics_out}/square)
numerics_labels(numerics_warn numerics_ignore numerics_warn_rigidity numerics_refuse numerics_refuse_lanczos)

# ---------------------------------------------------------------------------------------
# diagnostics.dat: the same rows on 1 and 3 ranks (to rounding: its sums are grouped by
# rank), the summary lines, and `python -m apfsim_plot energy` draws it
# ---------------------------------------------------------------------------------------
# 16000 steps to t = 1, rows every step: 16001 rows (and 4 header lines in diagnostics.dat)
foreach(np 1 3)
  set(run ${numerics_out}/diagnostics_np${np})
  apfsim_run_test(numerics_diagnostics_np${np} ${np}
    EXPECT "^  power balance    E = kinetic \\+ springs: E\\(t_start\\) = .* max relative [0-9.e-]+ \\(t = [0-9.e-]+\\)$"
    EXPECT "^  output           .*/diagnostics\\.dat$"
    FILES ${run}/RobotA.dat:16001 ${run}/diagnostics.dat:16005
    ARGS configs/case2_navigation.cfg --set simulation.t_end=1.0 -o ${run})
  set_tests_properties(numerics_diagnostics_np${np} PROPERTIES FIXTURES_SETUP numerics_diagnostics LABELS numerics)
endforeach()
apfsim_checked_test(numerics_diagnostics_decomposition
  EXPECT "^same_diagnostics: 16001 rows, largest relative difference [0-9.e+-]+, 0 problems$"
  COMMAND ${APFSIM_VENV_PYTHON} ${numerics_dir}/same_diagnostics.py ${numerics_out}/diagnostics_np1
          ${numerics_out}/diagnostics_np3)
# the figure of the 3-rank run: every row read, the budget's figures printed (the image
# into a directory emptied first; --output=FILE, as "-o DIR" would be emptied itself)
apfsim_checked_test(numerics_plot_energy CLEAN ${numerics_out}/energy
  EXPECT_STDOUT "^wrote ${numerics_out}/energy/energy\\.png: 16001 rows, t = 0 \\.\\. 1, normalized law\\x3b max \\|budget residual\\| [0-9.e+-]+$"
  COMMAND ${APFSIM_VENV_PYTHON} -m apfsim_plot energy ${numerics_out}/diagnostics_np3
          --output=${numerics_out}/energy/energy.png)
set_tests_properties(numerics_diagnostics_decomposition numerics_plot_energy PROPERTIES
                     FIXTURES_REQUIRED numerics_diagnostics LABELS numerics)
set_tests_properties(numerics_plot_energy PROPERTIES ENVIRONMENT
  "${APFSIM_MPI_ENV};PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts;MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig")

# under the sanitizers: the unit tests, --check's advisor (exact, Lanczos, IMEX) and
# rigidity (rank, pebble game, rigid parts), refuse, warn, the rigidity warning, the
# distributed Lanczos path (1, 2, 4 ranks with ghosts: --check and a run)
apfsim_sanitize(numerics_unit numerics_check_stiff_imex numerics_check_square numerics_check_grid20
                numerics_refuse numerics_warn numerics_warn_rigidity numerics_lanczos_ranks)
