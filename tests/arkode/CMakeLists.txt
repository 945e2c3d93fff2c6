# Tests of the SUNDIALS ARKode integrator (issue 3; docs/integrators.md), all labelled
# "arkode". Included from tests/CMakeLists.txt, whose APFSIM_MPI_ENV, APFSIM_MPIRUN,
# APFSIM_TEST_OUT, APFSIM_VENV_PYTHON, apfsim_checked_test, apfsim_run_test and
# apfsim_failure_test (all through tests/run_check.py) it uses.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(arkode_out ${APFSIM_TEST_OUT}/arkode)
set(references ${PROJECT_SOURCE_DIR}/tests/reference)
set(compare ${PROJECT_SOURCE_DIR}/tests/compare.py)
# a missing input is a configure error, not a dropped test
foreach(input ${compare} ${references}/case2/RobotA.dat ${references}/five_robots/RobotA.dat
        ${PROJECT_SOURCE_DIR}/tests/configs/five_robots.cfg ${PROJECT_SOURCE_DIR}/configs/case2_arkode.cfg
        ${PROJECT_SOURCE_DIR}/configs/stiff_imex.cfg)
  if(NOT EXISTS ${input})
    message(FATAL_ERROR "tests/arkode: missing test input ${input}")
  endif()
endforeach()

add_executable(test_arkode test_arkode.c)
target_include_directories(test_arkode PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../unit)
target_link_libraries(test_arkode PRIVATE apfsim_core apfsim_warnings)

# arkode_test(NAME RANKS MODE ARGS...): test_arkode MODE on RANKS ranks, from the repository
# root; it must exit 0 and report "N passed, 0 failed" with N >= 1 (tests/run_check.py).
function(arkode_test name ranks mode)
  apfsim_checked_test(${name} TIMEOUT 120 EXPECT "test_arkode ${mode}: [1-9][0-9]* passed, 0 failed"
                      COMMAND ${APFSIM_MPIRUN} ${ranks} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:test_arkode>
                              ${MPIEXEC_POSTFLAGS} ${mode} ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS arkode)
endfunction()

# arkode_apfsim(NAME RANKS ARGS...): apfsim on RANKS ranks (tests/CMakeLists.txt's
# apfsim_run_test: status 0, no error, -o DIR emptied first; its options EXPECT, FILES...
# may precede ARGS), labelled arkode.
function(arkode_apfsim name ranks)
  if("ARGS" IN_LIST ARGN)
    apfsim_run_test(${name} ${ranks} ${ARGN})
  else()
    apfsim_run_test(${name} ${ranks} ARGS ${ARGN})
  endif()
  set_tests_properties(${name} PROPERTIES LABELS arkode)
endfunction()

# ---------------------------------------------------------------------------------------
# The adapter on its own (1 rank): method names and checks, the IMEX split and its exact
# Jacobian, and for every SUNDIALS ERK table the evaluations per step and the order
# ---------------------------------------------------------------------------------------
arkode_test(arkode_unit 1 unit)
set_tests_properties(arkode_unit PROPERTIES LABELS "arkode;quick")

# ---------------------------------------------------------------------------------------
# ARKode "rk4" at the fixed step = the hand-written RK4, step by step, to 1e-12 in
# position, with 4 right-hand side evaluations per step (SUNDIALS 6.4.1's ERKStep makes
# 3 with a user table whose c[s-1] = 1, and is then wrong by ~1e-6)
# ---------------------------------------------------------------------------------------
arkode_test(arkode_twin_case2 3 twin configs/case2_navigation.cfg)
arkode_test(arkode_twin_five_robots 3 twin tests/configs/five_robots.cfg)
# the same through apfsim and its output files (every row, t = 0..8 of case 2), compared
# by tests/compare.py (max |dx|, |dy| over rows matched by time)
# arkode_compare(NAME RUN_DIR REF_DIR TOL FIXTURE): tests/compare.py RUN_DIR REF_DIR --tol TOL,
# which must print its PASS (through tests/run_check.py), after the runs of FIXTURE.
function(arkode_compare name run ref tol fixture)
  apfsim_checked_test(${name} EXPECT "compare\\.py: PASS"
                      COMMAND ${APFSIM_VENV_PYTHON} ${compare} ${run} ${ref} --tol ${tol})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED ${fixture} LABELS arkode)
endfunction()

arkode_apfsim(arkode_case2_rk4_files_run 3 -q configs/case2_navigation.cfg --set simulation.integrator=arkode
              -o ${arkode_out}/case2_rk4_arkode)
arkode_apfsim(arkode_case2_rk4_files_reference 3 -q configs/case2_navigation.cfg -o ${arkode_out}/case2_rk4_hand)
set_tests_properties(arkode_case2_rk4_files_run arkode_case2_rk4_files_reference PROPERTIES
                     FIXTURES_SETUP arkode_case2_rk4_files)
arkode_compare(arkode_case2_rk4_files ${arkode_out}/case2_rk4_arkode ${arkode_out}/case2_rk4_hand 1e-12
               arkode_case2_rk4_files)

# ---------------------------------------------------------------------------------------
# Against the DOP853 references (tests/reference/<case>, every 0.01 s)
# ---------------------------------------------------------------------------------------
# configs/case2_arkode.cfg: adaptive Dormand-Prince 5(4), rtol = atol = 1e-10, rows every
# 0.01 s. Measured error 3.3e-11; the tolerance 1e-9 = 10 rtol (docs/integrators.md)
arkode_apfsim(arkode_case2_adaptive_run 3 -q configs/case2_arkode.cfg -o ${arkode_out}/case2_adaptive)
set_tests_properties(arkode_case2_adaptive_run PROPERTIES FIXTURES_SETUP arkode_case2_adaptive)
arkode_compare(arkode_case2_adaptive ${arkode_out}/case2_adaptive ${references}/case2 1e-9 arkode_case2_adaptive)
# adaptive steps rest on global norms, whose summation order depends on the number of
# ranks: 1 rank and 3 ranks agree to rounding (5.6e-12 measured), not byte for byte
arkode_apfsim(arkode_case2_adaptive_np1_run 1 -q configs/case2_arkode.cfg -o ${arkode_out}/case2_adaptive_np1)
set_tests_properties(arkode_case2_adaptive_np1_run PROPERTIES FIXTURES_SETUP arkode_case2_adaptive)
arkode_compare(arkode_case2_adaptive_decomposition ${arkode_out}/case2_adaptive ${arkode_out}/case2_adaptive_np1
               1e-10 arkode_case2_adaptive)

# a higher-order table at twice the step beats RK4 at equal right-hand side evaluations
# (Verner 6(5), 8 stages per step, against RK4's 4)
arkode_test(arkode_case2_higher_order 3 compare configs/case2_navigation.cfg --reference ${references}/case2
            --run rk4_h0.005 simulation.steps=1600
            --run verner_h0.01 simulation.integrator=arkode arkode.method=ARKODE_VERNER_8_5_6
                  simulation.steps=800
            --run rk4_h0.0025 simulation.steps=3200
            --run verner_h0.005 simulation.integrator=arkode arkode.method=ARKODE_VERNER_8_5_6
                  simulation.steps=1600
            --better rk4_h0.005 verner_h0.01 --better rk4_h0.0025 verner_h0.005)
arkode_test(arkode_five_robots_adaptive 3 compare tests/configs/five_robots.cfg --reference ${references}/five_robots
            --run dopri_adaptive simulation.integrator=arkode arkode.method=ARKODE_DORMAND_PRINCE_7_4_5
                  arkode.adaptive=true arkode.rtol=1e-10 arkode.atol=1e-10
            --max-error dopri_adaptive 1e-9)

# ---------------------------------------------------------------------------------------
# The stiff formation (k_s = 1e5, configs/stiff_imex.cfg): IMEX at h = 0.01 against
# hand-written RK4 at h = 2.5e-4; explicit RK4 (hand-written and ARKode's) at h = 0.01
# goes unstable
# ---------------------------------------------------------------------------------------
arkode_test(arkode_stiff_imex 3 compare configs/stiff_imex.cfg
            --reference-run simulation.integrator=rk4 simulation.dt=2.5e-4
            --run imex_h0.01
            --run rk4_h0.01 simulation.integrator=rk4
            --max-error imex_h0.01 2e-5 --unstable rk4_h0.01)
# the IMEX run itself: status 0, 800 steps to t = 8, implicit evaluations made
arkode_apfsim(arkode_stiff_imex_run 3
              EXPECT "steps            800 to t = 8 "
              EXPECT "arkode           800 steps, [0-9]+ explicit \\+ [1-9][0-9]* implicit RHS"
              FILES ${arkode_out}/stiff_imex/RobotA.dat:801
              ARGS configs/stiff_imex.cfg -o ${arkode_out}/stiff_imex)

# ---------------------------------------------------------------------------------------
# Refused: each with its message, on 2 ranks (both must stop)
# ---------------------------------------------------------------------------------------
# arkode_failure_test(NAME RANKS EXPECT_REGEX STATUS N ARGS ...): apfsim must exit with
# status N and a message matching EXPECT_REGEX (apfsim_failure_test), labelled arkode.
function(arkode_failure_test name ranks expect)
  apfsim_failure_test(${name} ${ranks} "${expect}" ${ARGN})
  set_tests_properties(${name} PROPERTIES LABELS arkode)
endfunction()

set(case2 configs/case2_navigation.cfg)
arkode_failure_test(arkode_bad_step_coupling 2 "simulation\\.coupling: \"step\" is the hand-written RK4's" STATUS 1
                    ARGS ${case2} --set simulation.integrator=arkode --set simulation.coupling=step)
arkode_failure_test(arkode_bad_adaptive_rk4 2 "arkode\\.adaptive: \"rk4\" has no embedded error estimate" STATUS 1
                    ARGS ${case2} --set simulation.integrator=arkode --set arkode.adaptive=true)
arkode_failure_test(arkode_bad_adaptive_no_embedding 2
                    "arkode\\.adaptive: \"ARKODE_KNOTH_WOLKE_3_3\" has no embedded error estimate" STATUS 1
                    ARGS ${case2} --set simulation.integrator=arkode --set arkode.adaptive=true
                         --set arkode.method=ARKODE_KNOTH_WOLKE_3_3)
arkode_failure_test(arkode_bad_rtol_zero 2 "arkode\\.rtol: expected a number > 0, got 0" STATUS 1
                    ARGS ${case2} --set simulation.integrator=arkode --set arkode.rtol=0)
arkode_failure_test(arkode_bad_rtol_negative 2 "arkode\\.rtol: expected a number > 0, got -1e-08" STATUS 1
                    ARGS ${case2} --set simulation.integrator=arkode --set arkode.rtol=-1e-8)
arkode_failure_test(arkode_bad_unknown_method 2
                    "arkode\\.method: unknown method \"DORMAND_PRINCE\": expected one of \"rk4\", .*\"ARKODE_DORMAND_PRINCE_7_4_5\""
                    STATUS 1 ARGS ${case2} --set simulation.integrator=arkode --set arkode.method=DORMAND_PRINCE)
arkode_failure_test(arkode_bad_imex_method 2
                    "arkode\\.method: \"rk4\" is not the explicit half of an ARK IMEX pair.*\"ARKODE_ARK436L2SA_ERK_6_3_4\""
                    STATUS 1 ARGS ${case2} --set simulation.integrator=arkode --set arkode.imex=true)
# the stiff case with explicit RK4 at IMEX's step: a clear error, not garbage
arkode_failure_test(arkode_stiff_rk4_unstable 3 "non-finite state|left the workspace|hit obstacle" STATUS 1
                    ARGS -q configs/stiff_imex.cfg --set simulation.integrator=rk4
                         -o ${arkode_out}/stiff_rk4)

# under the sanitizers: the adapter's unit tests and two refusals (ARKode fixed, adaptive
# and IMEX runs: tests/neighbor and tests/restart; under the sanitizers the IMEX run here
# took 110 s)
apfsim_sanitize(arkode_unit arkode_bad_unknown_method arkode_bad_imex_method)
