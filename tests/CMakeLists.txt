# apfsim's tests. MPI launching for this machine lives here, built from FindMPI's
# variables; the environment lets Open MPI run as root and oversubscribe the 2 cores
# (these variables are ignored by other MPIs, where the flags would be rejected).
# OMPI_MCA_pml=ob1 names the messaging layer Open MPI selects here anyway (Debian's
# openmpi-mca-params.conf excludes UCX; the cm layer finds no PSM/OFI hardware): probing
# the others cost each launch about 0.2 s of its 0.75 s, over 500 launches.
# (OMPI_MCA_ess_singleton_isolated=1, singletons without an orted daemon, saved 0.5 s per
# apfsim started without mpirun but made Open MPI 4.1's concurrent singletons race for
# their session directory under /tmp: "orte_session_dir failed", a test failing at random.)
#
# Labels: quick (the edit loop, under 30 s), sanitize (below), and one per folder or topic
# (arkode, numerics, neighbor, restart, errors, summary, plots, bench, ranks).
# The release preset runs every test. The asan preset (AddressSanitizer + UBSan +
# LeakSanitizer) runs the label sanitize only (CMakePresets.json's filter), chosen so that
# every code path still runs once under the sanitizers: each module and unit test, each
# integrator (RK4 stage and step coupling, ARKode fixed, adaptive and IMEX), each exchange
# (allgather, neighbor) and partition (1 rank, uneven, 4 ranks), text, HDF5 and none
# output, each kind of failure (configuration, --set, command line, collision, workspace,
# non-finite, integrator, write errors of every source, summary.json, overwrite, restart
# refusals), every restart scenario, the errors shim. What only repeats a path to check
# numbers runs in release alone: the same run on more configs or rank counts (the
# decomposition, regression and neighbor identity sets), comparisons with references,
# the stability bisections and budget orders, plots and the Python-only checks (a check
# that reads a sanitize run's files is not itself sanitize; its run is). Each folder's
# list closes its CMakeLists.txt (apfsim_sanitize, after the labels it sets). A run that
# is there under the sanitizers for its path alone may keep fewer steps in asan builds, at
# the same step size (tests/comm, hdf5_run_neighbor, the neighbor configs). The
# tests/bad/*.cfg files all run under ASan + UBSan + LeakSanitizer as seeds of the fuzz
# preset's target (tests/fuzz), so under asan a few of them stand for the loader's paths.
set(APFSIM_MPI_ENV
    OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
    OMPI_MCA_mpi_yield_when_idle=1 OMPI_MCA_pml=ob1)
if(APFSIM_SANITIZE)
  # The sanitizers exit with statuses of their own (86 AddressSanitizer and LeakSanitizer,
  # 87 UBSan), never apfsim's 1 or 2, so a test expecting a failure of apfsim's cannot pass
  # on a sanitizer report. LeakSanitizer is on; apfsim checks for leaks before
  # MPI_Finalize (parallel/exchange.c) and tests/lsan.supp suppresses Open MPI's own
  # allocations only, by module. The same values are in CMakePresets.json's asan test preset.
  list(APPEND APFSIM_MPI_ENV
       ASAN_OPTIONS=exitcode=86:detect_leaks=1:abort_on_error=0
       LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0
       UBSAN_OPTIONS=halt_on_error=1:exitcode=87:print_stacktrace=1)
endif()
set(APFSIM_MPIRUN ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG})

# Every test has an Open MPI session directory of its own (OMPI_MCA_orte_tmpdir_base,
# APFSIM_SESSIONS/<test>; tests/run_check.py empties it before the run). In the shared
# /tmp/ompi.<host>.<uid>, a job that ends removes that directory while a job of another test
# starting beside it creates its own below it: "A call to mkdir was unable to create the
# desired directory ... orte_session_dir failed" (open-mpi/ompi#8510), a test failing at
# random under ctest -j. A test's own launches run one after the other. MPICH ignores it.
# apfsim_private_sessions(), called once in each folder's CMakeLists.txt, gives one to every
# test of that folder when the file ends (whatever ENVIRONMENT its tests set before);
# test private_sessions checks that no test of the suite lacks one.
set(APFSIM_SESSIONS ${CMAKE_CURRENT_BINARY_DIR}/sessions)
function(apfsim_private_sessions)
  cmake_language(DEFER CALL apfsim_give_sessions)
endfunction()
function(apfsim_give_sessions)
  get_property(tests DIRECTORY PROPERTY TESTS)
  foreach(test IN LISTS tests)
    set_property(TEST ${test} APPEND PROPERTY ENVIRONMENT OMPI_MCA_orte_tmpdir_base=${APFSIM_SESSIONS}/${test})
  endforeach()
endfunction()
apfsim_private_sessions()
# The launcher's flag that keeps the other ranks running when one exits non-zero (the
# per-rank tests record every rank's own status): Open MPI takes it from the environment
# (OMPI_MCA_orte_abort_on_non_zero_status=0, apfsim_rank_test), MPICH's Hydra as a flag.
set(APFSIM_MPIRUN_KEEP_GOING)
if(APFSIM_MPI_VENDOR STREQUAL "MPICH")
  set(APFSIM_MPIRUN_KEEP_GOING -disable-auto-cleanup)
  # MPICH's ranks poll without yielding their core: mpich/yield.c makes them yield, as
  # Open MPI's ranks do above (oversubscribed tests took 40x longer without)
  add_library(apfsim_mpich_yield MODULE mpich/yield.c)
  target_link_libraries(apfsim_mpich_yield PRIVATE apfsim_warnings ${CMAKE_DL_LIBS})
  list(APPEND APFSIM_MPI_ENV LD_PRELOAD=$<TARGET_FILE:apfsim_mpich_yield>)
endif()

# apfsim_needs(WHAT TESTS...): TESTS are not run (ctest lists them as "Not Run (Disabled)")
# when this build lacks WHAT, said once at configure time:
#   openmpi: Open MPI itself (its OMPI_* variables, mpirun's signal forwarding, --mca).
function(apfsim_needs what)
  if(what STREQUAL "openmpi")
    set(lacking FALSE)
    if(NOT APFSIM_MPI_VENDOR STREQUAL "OpenMPI")
      set(lacking TRUE)
    endif()
    set(reason "they need Open MPI, this build uses ${APFSIM_MPI_VENDOR}")
  else()
    message(FATAL_ERROR "apfsim_needs: unknown need ${what}")
  endif()
  if(lacking AND ARGN)
    set_tests_properties(${ARGN} PROPERTIES DISABLED TRUE)
    list(JOIN ARGN " " names)
    message(STATUS "skipped, ${reason}: ${names}")
  endif()
endfunction()

if(EXISTS ${PROJECT_SOURCE_DIR}/.venv/bin/python)
  set(APFSIM_VENV_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python)
else()
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(APFSIM_VENV_PYTHON ${Python3_EXECUTABLE})
endif()
# a missing test input is a configure error, not a test dropped or failing later
foreach(input configs/case1_quadratic.cfg configs/case2_navigation.cfg configs/2005/case2_2005.cfg
        configs/2005/case2_paper.cfg tests/configs/five_robots.cfg tests/runs/collision.cfg
        tests/runs/collision_last_rank.cfg tests/lsan.supp)
  if(NOT EXISTS ${PROJECT_SOURCE_DIR}/${input})
    message(FATAL_ERROR "missing test input ${input}")
  endif()
endforeach()
set(APFSIM_TEST_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)

# apfsim_sanitize(TEST...): adds the label sanitize (the asan preset's tests; see above)
function(apfsim_sanitize)
  set_property(TEST ${ARGN} APPEND PROPERTY LABELS sanitize)
endfunction()
set(APFSIM_TESTS_DIR ${CMAKE_CURRENT_SOURCE_DIR}) # the functions below also serve tests/*/

# apfsim_checked_test(NAME [STATUS N] [EXPECT REGEX...] [EXPECT_STDOUT REGEX...] [REJECT REGEX...]
#                     [FILES PATH[:MIN_ROWS]...] [CLEAN DIR...] [MKDIR DIR...] [RANKS_DIR DIR RANKS N
#                     ONE_RANK_PRINTS REGEX] [LOG FILE] [TIMEOUT S] COMMAND ...): COMMAND through
# tests/run_check.py, which checks the exact exit status (default 0), the regexes and the
# files. The directory of every "-o DIR" in COMMAND is emptied before the run. LOG FILE keeps
# the output (for a later test that reads it). Regexes cannot hold ";" (CMake's list
# separator): write \x3b.
function(apfsim_checked_test name)
  cmake_parse_arguments(PARSE_ARGV 1 C "" "STATUS;RANKS_DIR;RANKS;RANK_STATUS;ONE_RANK_PRINTS;LOG;TIMEOUT"
                        "EXPECT;EXPECT_STDOUT;REJECT;FILES;CLEAN;MKDIR;COMMAND")
  if(NOT C_COMMAND)
    message(FATAL_ERROR "apfsim_checked_test(${name}): no COMMAND")
  endif()
  if(NOT DEFINED C_STATUS)
    set(C_STATUS 0)
  endif()
  if(NOT C_TIMEOUT)
    set(C_TIMEOUT 300)
  endif()
  math(EXPR inner_timeout "${C_TIMEOUT} - 20")
  set(check --status ${C_STATUS} --timeout ${inner_timeout})
  foreach(option EXPECT EXPECT_STDOUT REJECT FILES CLEAN MKDIR)
    string(TOLOWER ${option} flag)
    string(REPLACE "_" "-" flag ${flag})
    string(REPLACE "files" "file" flag ${flag})
    foreach(value IN LISTS C_${option})
      list(APPEND check --${flag} ${value})
    endforeach()
  endforeach()
  set(next_is_output FALSE)
  foreach(arg IN LISTS C_COMMAND)
    if(next_is_output)
      list(APPEND check --clean ${arg})
      set(next_is_output FALSE)
    elseif(arg STREQUAL "-o" OR arg STREQUAL "--output")
      set(next_is_output TRUE)
    endif()
  endforeach()
  if(C_LOG)
    list(APPEND check --log ${C_LOG})
  endif()
  if(C_RANKS_DIR)
    list(APPEND check --ranks-dir ${C_RANKS_DIR} --ranks ${C_RANKS} --rank-status ${C_RANK_STATUS}
         --one-rank-prints ${C_ONE_RANK_PRINTS})
  endif()
  add_test(NAME ${name} COMMAND ${APFSIM_VENV_PYTHON} ${APFSIM_TESTS_DIR}/run_check.py ${check} -- ${C_COMMAND}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT ${C_TIMEOUT})
endfunction()

# apfsim_run_test(NAME RANKS [STATUS N] [EXPECT REGEX...] [REJECT ...] [FILES ...] [LOG FILE]
#                 [TIMEOUT S] ARGS ...): apfsim on RANKS ranks, checked by apfsim_checked_test
# (status 0 unless STATUS is given).
function(apfsim_run_test name ranks)
  cmake_parse_arguments(PARSE_ARGV 2 R "" "STATUS;LOG;TIMEOUT" "EXPECT;EXPECT_STDOUT;REJECT;FILES;ARGS")
  set(options)
  foreach(option EXPECT EXPECT_STDOUT REJECT FILES)
    if(R_${option})
      list(APPEND options ${option} ${R_${option}})
    endif()
  endforeach()
  foreach(option STATUS LOG TIMEOUT)
    if(DEFINED R_${option})
      list(APPEND options ${option} ${R_${option}})
    endif()
  endforeach()
  apfsim_checked_test(${name} ${options} COMMAND ${APFSIM_MPIRUN} ${ranks} ${MPIEXEC_PREFLAGS}
                      $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS} ${R_ARGS})
endfunction()

# apfsim_mpi_test(NAME RANKS ARGS...): runs apfsim on RANKS ranks; it must exit with status 0
# and print no error (its output directory, -o DIR, is emptied first).
function(apfsim_mpi_test name ranks)
  apfsim_checked_test(${name} COMMAND ${APFSIM_MPIRUN} ${ranks} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:apfsim>
                      ${MPIEXEC_POSTFLAGS} ${ARGN})
endfunction()

# apfsim_rank_test(NAME RANKS EXPECT_REGEX [STATUS N] [REJECT REGEX...] [KEPT FILE MIN_ROWS N]
#                  [MKDIR DIR...] [TIMEOUT S] ARGS ...): apfsim on RANKS ranks, each through
# tests/rank_record.sh: every rank must exit with status N (default 1) by itself (no hang: the
# runner's timeout, then ctest's), exactly one rank's stderr matches EXPECT_REGEX and no other
# prints an error, nothing matches a REJECT regex, and FILE keeps at least MIN_ROWS valid rows.
# mpirun is told not to kill the other ranks when the first exits non-zero
# (orte_abort_on_non_zero_status=0), so each rank's own exit is what gets recorded; mpirun
# then exits 0 itself, so its status is not checked, every rank's is.
function(apfsim_rank_test name ranks expect)
  cmake_parse_arguments(PARSE_ARGV 3 K "" "STATUS;KEPT;MIN_ROWS;TIMEOUT" "REJECT;MKDIR;ARGS")
  if(NOT DEFINED K_STATUS)
    set(K_STATUS 1)
  endif()
  if(NOT K_TIMEOUT)
    set(K_TIMEOUT 300)
  endif()
  set(options)
  foreach(option REJECT MKDIR)
    if(K_${option})
      list(APPEND options ${option} ${K_${option}})
    endif()
  endforeach()
  if(K_KEPT)
    list(APPEND options FILES ${K_KEPT}:${K_MIN_ROWS})
  endif()
  set(records ${APFSIM_TEST_OUT}/${name}_records)
  apfsim_checked_test(${name} STATUS any ${options} TIMEOUT ${K_TIMEOUT}
                      RANKS_DIR ${records} RANKS ${ranks} RANK_STATUS ${K_STATUS} ONE_RANK_PRINTS ${expect}
                      COMMAND ${APFSIM_MPIRUN} ${ranks} ${APFSIM_MPIRUN_KEEP_GOING} ${MPIEXEC_PREFLAGS}
                              ${APFSIM_TESTS_DIR}/rank_record.sh
                              ${records} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS} ${K_ARGS})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV};OMPI_MCA_orte_abort_on_non_zero_status=0")
endfunction()

# apfsim_failure_test(NAME RANKS EXPECT_REGEX [STATUS N] [KEPT FILE MIN_ROWS N] ARGS ...): apfsim must
# fail with status N (default 1) on every rank, exactly one rank printing a message matching
# EXPECT_REGEX (and keep FILE with at least MIN_ROWS valid rows): apfsim_rank_test.
function(apfsim_failure_test name ranks expect)
  apfsim_rank_test(${name} ${ranks} ${expect} ${ARGN})
endfunction()

# ---------------------------------------------------------------------------------------
# Unit tests of the pure modules, and of RK4 through the real right-hand side (1 rank)
# ---------------------------------------------------------------------------------------
foreach(unit test_potential test_formation test_rk4 test_number_text)
  add_executable(${unit} unit/${unit}.c)
  target_link_libraries(${unit} PRIVATE apfsim_core apfsim_warnings)
endforeach()
# each must exit 0 and report "N passed, 0 failed" with N >= 1 (a suite that ran nothing fails)
apfsim_checked_test(unit_potential EXPECT "test_potential: [1-9][0-9]* passed, 0 failed" COMMAND $<TARGET_FILE:test_potential>)
apfsim_checked_test(unit_formation EXPECT "test_formation: [1-9][0-9]* passed, 0 failed" COMMAND $<TARGET_FILE:test_formation>)
apfsim_checked_test(unit_rk4 EXPECT "test_rk4: [1-9][0-9]* passed, 0 failed"
                    COMMAND ${APFSIM_MPIRUN} 1 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:test_rk4>)
# number_text_g17 writes diagnostics.dat's numbers: printf's own bytes, checked against it
apfsim_checked_test(unit_number_text EXPECT "test_number_text: [1-9][0-9]* passed, 0 failed"
                    COMMAND $<TARGET_FILE:test_number_text>)
set_tests_properties(unit_potential unit_formation unit_rk4 unit_number_text PROPERTIES LABELS quick)

# the runner itself fails what it must fail (a wrong status, a sanitizer's, an error text,
# a missing, short or NaN file, an old file, a hang, the per-rank checks; NaN in the comparisons)
apfsim_checked_test(run_check_selftest EXPECT "run_check_selftest: [1-9][0-9]* passed, 0 failed"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/run_check_selftest.py
                            ${APFSIM_TEST_OUT}/run_check_selftest)
set_tests_properties(run_check_selftest PROPERTIES LABELS quick)

# MPI is called from one module only (the ARKode adapter may hold a communicator).
apfsim_checked_test(mpi_behind_one_door EXPECT "mpi_door: [1-9][0-9]* files checked, 0 failed"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_door.py ${PROJECT_SOURCE_DIR}/src)
# the folders of src/ are layers: includes point down only, and no circles (docs/architecture.md)
apfsim_checked_test(layers_point_down EXPECT "layers: [1-9][0-9]* files checked, 0 failed"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/layers.py ${PROJECT_SOURCE_DIR}/src)
# the comments name files and functions that exist (the stale ones are the ones that lie)
apfsim_checked_test(comments_name_what_exists EXPECT "comments: [1-9][0-9]* files checked, 0 failed"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/comments.py ${PROJECT_SOURCE_DIR})
set_tests_properties(mpi_behind_one_door layers_point_down comments_name_what_exists PROPERTIES LABELS quick)
# every test of this build runs with its own Open MPI session directory (above), and so does
# every mpiexec of scripts/*.sh; no two tests write to one output directory (-o DIR)
apfsim_checked_test(private_sessions EXPECT "private_sessions: [1-9][0-9]* tests and [1-9][0-9]* scripts checked, 0 failed"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/private_sessions.py
                            ${CMAKE_CTEST_COMMAND} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/scripts)
set_tests_properties(private_sessions PROPERTIES LABELS quick)

# ---------------------------------------------------------------------------------------
# Decomposition: the same run on 1, 2 and 3 ranks writes byte-identical files
# ---------------------------------------------------------------------------------------
function(apfsim_decomposition_test name config)
  set(dirs)
  foreach(np ${ARGN})
    set(run ${APFSIM_TEST_OUT}/decomposition_${name}_np${np})
    apfsim_mpi_test(decomposition_${name}_np${np}_run ${np} -q ${config} --set simulation.t_end=1.0
                    --set simulation.steps=2000 -o ${run})
    set_tests_properties(decomposition_${name}_np${np}_run PROPERTIES FIXTURES_SETUP decomposition_${name})
    list(APPEND dirs ${run})
  endforeach()
  apfsim_checked_test(decomposition_${name} EXPECT "same_files: [1-9][0-9]* passed, 0 failed"
                      COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/same_files.py ${dirs})
  set_tests_properties(decomposition_${name} PROPERTIES FIXTURES_REQUIRED decomposition_${name})
endfunction()
apfsim_decomposition_test(case2 configs/case2_navigation.cfg 1 2 3)
apfsim_decomposition_test(case2_2005 configs/2005/case2_2005.cfg 1 2 3)
apfsim_decomposition_test(five_robots tests/configs/five_robots.cfg 1 2 3 4)

# ---------------------------------------------------------------------------------------
# Bad input: each tests/bad/*.cfg names the message it must produce on its first line
# ("# expect: REGEX"; an optional second line "# reject: REGEX" names what must not be
# printed); every one runs on 2 ranks: each rank must exit with status 1 by itself, no hang,
# and exactly one prints the message (apfsim_rank_test).
# ---------------------------------------------------------------------------------------
file(GLOB bad_configs ${CMAKE_CURRENT_SOURCE_DIR}/bad/*.cfg)
if(NOT bad_configs)
  message(FATAL_ERROR "no tests/bad/*.cfg")
endif()
foreach(bad IN LISTS bad_configs)
  get_filename_component(name ${bad} NAME_WE)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${bad})
  file(STRINGS ${bad} head LIMIT_COUNT 2)
  list(GET head 0 expect_line)
  if(NOT expect_line MATCHES "^# expect: (.+)$")
    message(FATAL_ERROR "${bad}: the first line must be \"# expect: REGEX\", got \"${expect_line}\"")
  endif()
  set(expect "${CMAKE_MATCH_1}")
  set(reject)
  list(LENGTH head n_head)
  if(n_head GREATER 1)
    list(GET head 1 reject_line)
    if(reject_line MATCHES "^# reject: (.+)$")
      set(reject REJECT "${CMAKE_MATCH_1}")
    endif()
  endif()
  apfsim_rank_test(bad_${name} 2 "${expect}" ${reject} ARGS ${bad})
endforeach()

set(case2 configs/case2_navigation.cfg)
apfsim_failure_test(bad_more_ranks_than_robots 3 "3 MPI ranks for 2 robots" STATUS 1
                    ARGS tests/runs/collision.cfg)
apfsim_failure_test(bad_missing_file 2 "nonexistent\\.cfg: cannot read the configuration file" STATUS 1
                    ARGS tests/nonexistent.cfg)
apfsim_failure_test(bad_set_unknown_key 2 "--set simulation\\.stpes: unknown setting" STATUS 1
                    ARGS --set simulation.stpes=10 ${case2})
apfsim_failure_test(bad_set_value 2 "--set: simulation\\.steps: expected a whole number >= 1, got -3" STATUS 1
                    ARGS --set simulation.steps=-3 ${case2})
apfsim_failure_test(bad_set_item_range 1 "--set robots\\[3\\]\\.mass: no item \\[3\\] in robots" STATUS 1
                    ARGS --set robots[3].mass=2 ${case2})
apfsim_failure_test(bad_set_no_equals 1 "--set simulation\\.steps: expected KEY=VALUE" STATUS 1
                    ARGS --set simulation.steps ${case2})
# --set of each kind of value: a wrong type, a vector, an edge list, "initial"
apfsim_failure_test(bad_set_wrong_type 2 "--set: control\\.gain: expected a number >= 0, got \"big\"" STATUS 1
                    ARGS --set control.gain="big" ${case2})
apfsim_failure_test(bad_set_wrong_type_int 2 "--set: simulation\\.steps: expected a whole number >= 1, got 1\\.5"
                    STATUS 1 ARGS --set simulation.steps=1.5 ${case2})
apfsim_failure_test(bad_set_vector_length 2
                    "--set: potential\\.target: expected a pair of numbers \\[x, y\\], got an array of 3" STATUS 1
                    ARGS --set potential.target=[1,2,3] ${case2})
apfsim_failure_test(bad_set_vector_scalar 2 "--set: potential\\.target: expected a pair of numbers \\[x, y\\], got 1"
                    STATUS 1 ARGS --set potential.target=1 ${case2})
apfsim_failure_test(bad_set_vector_not_numbers 2 "--set: potential\\.target: expected a pair of numbers \\[x, y\\]"
                    STATUS 1 ARGS --set potential.target=["a",2] ${case2})
apfsim_failure_test(bad_set_position_length 2
                    "--set: robots\\[0\\]\\.position: expected a pair of numbers \\[x, y\\], got an array of 1" STATUS 1
                    ARGS --set robots[0].position=[1.0] ${case2})
apfsim_failure_test(bad_set_edge_list_pair 2
                    "--set: formation\\.edges: edge 1: expected a pair of robot names \\[\"A\", \"B\"\\], got an array of 1"
                    STATUS 1 ARGS --set "formation.edges=([\"A\"])" ${case2})
apfsim_failure_test(bad_set_edge_unknown_robot 2 "--set: formation\\.edges: edge 2: unknown robot name \"D\"" STATUS 1
                    ARGS --set "formation.edges=([\"A\",\"B\"],[\"A\",\"D\"])" ${case2})
apfsim_failure_test(bad_set_rest_length_word 2
                    "--set: formation\\.rest_length: expected a number > 0 or \"initial\", got \"start\"" STATUS 1
                    ARGS --set formation.rest_length="start" ${case2})
apfsim_failure_test(bad_set_rest_length_zero 2
                    "--set: formation\\.rest_length: expected a number > 0 or \"initial\", got 0" STATUS 1
                    ARGS --set formation.rest_length=0 ${case2})
apfsim_failure_test(bad_set_name_too_long 2 "--set: robots\\[0\\]\\.name: too long \\(at most 63 characters\\)"
                    STATUS 1 ARGS --set robots[0].name="RRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRRR"
                    ${case2})
apfsim_failure_test(bad_set_target_outside 2
                    "potential\\.target: the target \\(9, 0\\) is outside the workspace \\(center \\(0, 0\\), radius 5\\.2\\)"
                    STATUS 1 ARGS --set potential.target=[9.0,0.0] ${case2})
# and the values that must work, read back from the resolved configuration
apfsim_checked_test(cli_set_vector EXPECT_STDOUT "  target = \\[1\\.0, 2\\.0\\]\\x3b"
                    COMMAND $<TARGET_FILE:apfsim> --check ${case2} --set potential.target=[1,2])
apfsim_checked_test(cli_set_edge_list_and_initial
                    EXPECT_STDOUT "  edges = \\( \\[\"A\", \"B\"\\], \\[\"B\", \"C\"\\] \\)\\x3b"
                    EXPECT_STDOUT "  rest_length = \"initial\"\\x3b"
                    COMMAND $<TARGET_FILE:apfsim> --check ${case2} --set "formation.edges=([\"A\",\"B\"],[\"B\",\"C\"])"
                            --set formation.rest_length="initial")
apfsim_failure_test(cli_no_config 2 "expected a CONFIG file" STATUS 2 ARGS -q)
apfsim_failure_test(cli_two_configs 1 "expected exactly one CONFIG file" STATUS 2
                    ARGS configs/case1_quadratic.cfg ${case2})
apfsim_failure_test(cli_unknown_option 2 "unknown option --fast" STATUS 2 ARGS --fast ${case2})

# A run that fails: the collision is named (robot, obstacle, time) on every rank and the
# rows written before it are kept.
apfsim_failure_test(run_collision 2 "robot B hit obstacle 1 \\(center \\(0, 0\\), radius 1\\) at t = [0-9.]+" STATUS 1
                    KEPT ${APFSIM_TEST_OUT}/collision/RobotB.dat MIN_ROWS 10
                    ARGS tests/runs/collision.cfg -o ${APFSIM_TEST_OUT}/collision)
# (The 2005 paper's stated step, configs/2005/case2_paper.cfg, must stop with robot B
# outside the workspace at t = 0.62, status 1 on every rank, keeping 124 rows:
# scheme2005_case2_paper_run in tests/reference.)

# ---------------------------------------------------------------------------------------
# Per rank (tests/rank_record.sh records each rank's status and stderr): every rank exits
# with status 1 by itself, no hang, and exactly one rank prints the error
# ---------------------------------------------------------------------------------------
# (apfsim_failure_test, and so every test of a failure above, checks the same; these four
# are the cases of issue 7, labelled "ranks")
# a bad configuration (every rank reads it)
apfsim_rank_test(ranks_bad_config 3 "control\\.gain: expected a number >= 0, got -1"
                 ARGS --set control.gain=-1 ${case2} -o ${APFSIM_TEST_OUT}/ranks_bad_config_run)
# a failure of rank 1 alone: robot B's file (rank 1 of 3) cannot be opened, a directory
# of that name is in the way
apfsim_rank_test(ranks_output_rank1 3 "RobotB\\.dat: cannot open for writing: Is a directory"
                 MKDIR ${APFSIM_TEST_OUT}/ranks_output_rank1_run/RobotB.dat
                 ARGS -q ${case2} --set simulation.t_end=0.1 --set simulation.steps=200
                      -o ${APFSIM_TEST_OUT}/ranks_output_rank1_run)
# the same for rank 2 (robot C)
apfsim_rank_test(ranks_output_rank2 3 "RobotC\\.dat: cannot open for writing: Is a directory"
                 MKDIR ${APFSIM_TEST_OUT}/ranks_output_rank2_run/RobotC.dat
                 ARGS -q ${case2} --set simulation.t_end=0.1 --set simulation.steps=200
                      -o ${APFSIM_TEST_OUT}/ranks_output_rank2_run)
# a collision of the last rank's robot (C, rank 2 of 3), before any other robot fails
apfsim_rank_test(ranks_collision_last_rank 3 "robot C hit obstacle 1 \\(center \\(0, 0\\), radius 1\\)"
                 KEPT ${APFSIM_TEST_OUT}/ranks_collision_last_rank_run/RobotC.dat MIN_ROWS 70
                 ARGS -q tests/runs/collision_last_rank.cfg -o ${APFSIM_TEST_OUT}/ranks_collision_last_rank_run)
set_tests_properties(ranks_bad_config ranks_output_rank1 ranks_output_rank2 ranks_collision_last_rank PROPERTIES
                     LABELS ranks)

# ---------------------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------------------
# ("seed" alone is the random layout's key: the 2005 program is never called "the seed")
apfsim_checked_test(cli_help EXPECT_STDOUT "^Usage: apfsim" EXPECT_STDOUT "simulation\\.steps" EXPECT_STDOUT "robots"
                    REJECT "the seed|seed's" COMMAND $<TARGET_FILE:apfsim> --help)
apfsim_checked_test(cli_version EXPECT_STDOUT "^apfsim ${PROJECT_VERSION}$" COMMAND $<TARGET_FILE:apfsim> --version)
apfsim_checked_test(cli_set_list_items
  EXPECT_STDOUT "steps = 32000\\x3b"
  EXPECT_STDOUT "radius = 1\\.25\\x3b"
  EXPECT_STDOUT "name = \"B\"\\x3b position = \\[-2\\.0, -3\\.0\\]\\x3b velocity = \\[0\\.0, 0\\.0\\]\\x3b mass = 2\\.5\\x3b"
  COMMAND $<TARGET_FILE:apfsim> --check ${case2} --set robots[1].mass=2.5 --set potential.obstacles.[0].radius=1.25
          --set simulation.steps=32000)
apfsim_checked_test(cli_check_roundtrip EXPECT "check_roundtrip: [1-9][0-9]* passed, 0 failed"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_roundtrip.py $<TARGET_FILE:apfsim>
                            ${PROJECT_SOURCE_DIR}/configs ${CMAKE_CURRENT_BINARY_DIR}/roundtrip)

# the full case-2 run of the README: status 0, no collision or other error, the summary's
# figures (16000 steps to t = 8; formation error 0.00077 (README; 0.00076..0.00078 here),
# under 0.1% of the rest length;
# positive clearances) and 16001 valid rows per robot
set(case2_full ${APFSIM_TEST_OUT}/case2_full)
apfsim_run_test(case2_full_run 3
  EXPECT "steps            16000 to t = 8 "
  EXPECT "distance to target [0-9.e-]+"
  EXPECT "formation error  max \\| \\|r_ij\\| - d_ij \\| = 0\\.0007[67][0-9]* .*\\x3b 0\\.0[0-9]+% of its rest length"
  EXPECT "clearance        obstacles min [0-9][0-9.]* .*, workspace boundary min [0-9][0-9.]* "
  EXPECT "Robot<name>\\.dat \\(16001 rows each\\)"
  REJECT "hit obstacle|left the workspace|non-finite"
  FILES ${case2_full}/RobotA.dat:16001 ${case2_full}/RobotB.dat:16001 ${case2_full}/RobotC.dat:16001
        ${case2_full}/run.cfg:10
  ARGS ${case2} -o ${case2_full})

# under the sanitizers (see the top of this file): the unit tests, the decomposition on 1
# rank and uneven on 2 (with the step coupling and the probe; 3 ranks: tests/restart),
# loader failures standing for tests/bad (a syntax error, many messages at once, a robots
# file, more ranks than robots, no file) and --set's own (no "=", an edge list), the
# command line, a failure of rank 1's file and a collision of the last rank's robot
apfsim_sanitize(unit_potential unit_formation unit_rk4 unit_number_text
  decomposition_case2_np1_run decomposition_case2_2005_np2_run
  bad_syntax_error bad_several_problems bad_gen_file_malformed bad_more_ranks_than_robots bad_missing_file
  bad_set_no_equals bad_set_edge_list_pair
  cli_help cli_set_edge_list_and_initial cli_unknown_option
  ranks_output_rank1 ranks_collision_last_rank)

foreach(dir plots arkode reference numerics neighbor generators terms hdf5 bench restart summary errors comm sweep spread
            index64 contact goals api python models plugins space)
  add_subdirectory(${dir})
endforeach()
add_subdirectory(safety)
if(APFSIM_MPI_VENDOR STREQUAL "MPICH")
  add_subdirectory(mpich)
endif()
