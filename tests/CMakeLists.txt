# apfsim's tests. MPI launching for this machine lives here, built from FindMPI's
# variables; the environment lets Open MPI run as root and oversubscribe the 2 cores
# (these variables are ignored by other MPIs, where the flags would be rejected).
set(APFSIM_MPI_ENV
    OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
    OMPI_MCA_mpi_yield_when_idle=1)
if(APFSIM_SANITIZE)
  # Open MPI's own allocations are not ours to police; everything else is checked
  list(APPEND APFSIM_MPI_ENV ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1)
endif()
set(APFSIM_MPIRUN ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG})

if(EXISTS ${PROJECT_SOURCE_DIR}/.venv/bin/python)
  set(APFSIM_VENV_PYTHON ${PROJECT_SOURCE_DIR}/.venv/bin/python)
else()
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  set(APFSIM_VENV_PYTHON ${Python3_EXECUTABLE})
endif()
set(APFSIM_TEST_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)
set(APFSIM_TESTS_DIR ${CMAKE_CURRENT_SOURCE_DIR}) # the functions below also serve tests/*/

# apfsim_mpi_test(NAME RANKS ARGS...): runs apfsim on RANKS ranks.
function(apfsim_mpi_test name ranks)
  add_test(NAME ${name}
           COMMAND ${APFSIM_MPIRUN} ${ranks} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS} ${ARGN}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 300)
endfunction()

# apfsim_failure_test(NAME RANKS EXPECT_REGEX [KEPT FILE MIN_ROWS] -- ARGS...): apfsim must fail
# with a message matching EXPECT_REGEX (and keep FILE with at least MIN_ROWS rows).
function(apfsim_failure_test name ranks expect)
  cmake_parse_arguments(PARSE_ARGV 3 F "" "KEPT;MIN_ROWS;STATUS" "ARGS")
  set(extra)
  if(F_KEPT)
    list(APPEND extra --kept ${F_KEPT} --min-rows ${F_MIN_ROWS})
  endif()
  if(F_STATUS)
    list(APPEND extra --status ${F_STATUS})
  endif()
  add_test(NAME ${name}
           COMMAND ${APFSIM_VENV_PYTHON} ${APFSIM_TESTS_DIR}/expect_failure.py --expect ${expect} ${extra}
                   -- ${APFSIM_MPIRUN} ${ranks} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS}
                   ${F_ARGS}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 300)
endfunction()

# ---------------------------------------------------------------------------------------
# Unit tests of the pure modules, and of RK4 through the real right-hand side (1 rank)
# ---------------------------------------------------------------------------------------
foreach(unit test_potential test_formation test_rk4)
  add_executable(${unit} unit/${unit}.c)
  target_link_libraries(${unit} PRIVATE apfsim_core apfsim_warnings)
endforeach()
add_test(NAME unit_potential COMMAND test_potential)
add_test(NAME unit_formation COMMAND test_formation)
add_test(NAME unit_rk4 COMMAND ${APFSIM_MPIRUN} 1 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:test_rk4>)
set_tests_properties(unit_potential unit_formation unit_rk4 PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 300)

# MPI is called from one module only (the ARKode adapter may hold a communicator).
add_test(NAME mpi_behind_one_door
         COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/mpi_door.py ${PROJECT_SOURCE_DIR}/src)

# ---------------------------------------------------------------------------------------
# Regression against the independent DOP853 references (tests/reference/README.md
# explains each tolerance from RK4's measured error at the step used here)
# ---------------------------------------------------------------------------------------
set(reference_dir ${CMAKE_CURRENT_SOURCE_DIR}/reference)
if(EXISTS ${reference_dir}/tolerances.txt)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${reference_dir}/tolerances.txt)
  file(STRINGS ${reference_dir}/tolerances.txt tolerance_lines REGEX "^[a-z0-9_]+ ")
  foreach(line IN LISTS tolerance_lines)
    string(REGEX REPLACE " +" ";" fields "${line}")
    list(GET fields 0 case)
    list(GET fields 1 steps)
    list(GET fields 2 tol)
    list(GET fields 3 vtol)
    if(case STREQUAL "case1")
      set(config configs/case1_quadratic.cfg)
    elseif(case STREQUAL "case2")
      set(config configs/case2_navigation.cfg)
    else()
      set(config tests/configs/${case}.cfg)
    endif()
    set(ranks 3)
    if(case STREQUAL "five_robots")
      set(ranks 5)
    endif()
    foreach(np IN LISTS ranks)
      set(run ${APFSIM_TEST_OUT}/regression_${case}_np${np})
      apfsim_mpi_test(regression_${case}_np${np}_run ${np} -q ${config} --set simulation.steps=${steps}
                      --set simulation.output_every=1 -o ${run})
      set_tests_properties(regression_${case}_np${np}_run PROPERTIES FIXTURES_SETUP regression_${case}_np${np})
      add_test(NAME regression_${case}_np${np}
               COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/compare.py ${run} ${reference_dir}/${case}
                       --tol ${tol} --vtol ${vtol})
      set_tests_properties(regression_${case}_np${np} PROPERTIES FIXTURES_REQUIRED regression_${case}_np${np})
    endforeach()
  endforeach()
endif()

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
  add_test(NAME decomposition_${name} COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/same_files.py ${dirs})
  set_tests_properties(decomposition_${name} PROPERTIES FIXTURES_REQUIRED decomposition_${name})
endfunction()
apfsim_decomposition_test(case2 configs/case2_navigation.cfg 1 2 3)
apfsim_decomposition_test(case2_seed configs/seed/case2_seed.cfg 1 2 3)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/configs/five_robots.cfg)
  apfsim_decomposition_test(five_robots tests/configs/five_robots.cfg 1 2 3 4)
endif()

# ---------------------------------------------------------------------------------------
# Bad input: each tests/bad/*.cfg names the message it must produce on its first line
# ("# expect: REGEX"); every one runs on 2 ranks, so both must exit non-zero, no hang.
# ---------------------------------------------------------------------------------------
file(GLOB bad_configs ${CMAKE_CURRENT_SOURCE_DIR}/bad/*.cfg)
foreach(bad IN LISTS bad_configs)
  get_filename_component(name ${bad} NAME_WE)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${bad})
  file(STRINGS ${bad} expect_line LIMIT_COUNT 1 REGEX "^# expect: ")
  string(REGEX REPLACE "^# expect: " "" expect "${expect_line}")
  apfsim_failure_test(bad_${name} 2 "${expect}" STATUS 1 ARGS ${bad})
endforeach()

apfsim_failure_test(bad_more_ranks_than_robots 3 "3 MPI ranks for 2 robots" STATUS 1
                    ARGS tests/runs/collision.cfg)
apfsim_failure_test(bad_missing_file 2 "nonexistent\\.cfg: cannot read the configuration file" STATUS 1
                    ARGS tests/nonexistent.cfg)
apfsim_failure_test(bad_set_unknown_key 2 "--set simulation\\.stpes: unknown setting" STATUS 1
                    ARGS --set simulation.stpes=10 configs/case2_navigation.cfg)
apfsim_failure_test(bad_set_value 2 "--set: simulation\\.steps: expected a whole number >= 1, got -3" STATUS 1
                    ARGS --set simulation.steps=-3 configs/case2_navigation.cfg)
apfsim_failure_test(bad_set_item_range 1 "--set robots\\[3\\]\\.mass: no item \\[3\\] in robots" STATUS 1
                    ARGS --set robots[3].mass=2 configs/case2_navigation.cfg)
apfsim_failure_test(bad_set_no_equals 1 "--set simulation\\.steps: expected KEY=VALUE" STATUS 1
                    ARGS --set simulation.steps configs/case2_navigation.cfg)
apfsim_failure_test(cli_no_config 2 "expected a CONFIG file" STATUS 2 ARGS -q)
apfsim_failure_test(cli_two_configs 1 "expected exactly one CONFIG file" STATUS 2
                    ARGS configs/case1_quadratic.cfg configs/case2_navigation.cfg)
apfsim_failure_test(cli_unknown_option 2 "unknown option --fast" STATUS 2 ARGS --fast configs/case2_navigation.cfg)

# A run that fails: the collision is named (robot, obstacle, time) on every rank and the
# rows written before it are kept.
apfsim_failure_test(run_collision 2 "robot B hit obstacle 1 \\(center \\(0, 0\\), radius 1\\) at t = [0-9.]+" STATUS 1
                    KEPT ${APFSIM_TEST_OUT}/collision/RobotB.dat MIN_ROWS 10
                    ARGS tests/runs/collision.cfg -o ${APFSIM_TEST_OUT}/collision)
# The 2005 paper's stated step: the held-force scheme is unstable there and must stop
# with a clear error, not write garbage.
apfsim_failure_test(run_case2_paper_unstable 3 "non-finite state|left the workspace|hit obstacle" STATUS 1
                    KEPT ${APFSIM_TEST_OUT}/case2_paper/RobotA.dat MIN_ROWS 50
                    ARGS -q configs/seed/case2_paper.cfg -o ${APFSIM_TEST_OUT}/case2_paper)

# ---------------------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------------------
add_test(NAME cli_help COMMAND $<TARGET_FILE:apfsim> --help)
set_tests_properties(cli_help PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}"
                     PASS_REGULAR_EXPRESSION "Usage: apfsim.*simulation\\.steps.*robots")
add_test(NAME cli_version COMMAND $<TARGET_FILE:apfsim> --version)
set_tests_properties(cli_version PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}"
                     PASS_REGULAR_EXPRESSION "^apfsim ${PROJECT_VERSION}")
add_test(NAME cli_set_list_items COMMAND $<TARGET_FILE:apfsim> --check configs/case2_navigation.cfg
         --set robots[1].mass=2.5 --set potential.obstacles.[0].radius=1.25 --set simulation.steps=32000
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_set_list_items PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" PASS_REGULAR_EXPRESSION
  "steps = 32000;.*radius = 1\\.25;.*name = \"B\"; position = \\[-2\\.0, -3\\.0\\]; velocity = \\[0\\.0, 0\\.0\\]; mass = 2\\.5;")
add_test(NAME cli_check_roundtrip
         COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_roundtrip.py $<TARGET_FILE:apfsim>
                 ${PROJECT_SOURCE_DIR}/configs ${CMAKE_CURRENT_BINARY_DIR}/roundtrip
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_check_roundtrip PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 300)

# the full case-2 run of the README: no collision, formation kept, summary printed
apfsim_mpi_test(case2_full_run 3 configs/case2_navigation.cfg -o ${APFSIM_TEST_OUT}/case2_full)
set_tests_properties(case2_full_run PROPERTIES
  PASS_REGULAR_EXPRESSION "distance to target [0-9.e-]+.*formation error  max \\| \\|r_ij\\| - d_ij \\| = [0-9.e-]+ .*; 0\\.[0-9]+% of its rest length")

foreach(dir plots arkode bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
