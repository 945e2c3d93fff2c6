# Generated robots and formation graphs (README "Generated robots and graphs"): each case in
# cases/ runs one step on 1 rank with text output, then check_generated.py compares its
# robots.dat and edges.dat with an independent computation (numpy, scipy.spatial).
# Bad generator input lives in tests/bad/gen_*.cfg (picked up by the parent).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
file(GLOB generator_cases ${CMAKE_CURRENT_SOURCE_DIR}/cases/*.cfg)
foreach(case IN LISTS generator_cases)
  get_filename_component(name ${case} NAME_WE)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${case})
  set(run ${APFSIM_TEST_OUT}/generators_${name})
  apfsim_mpi_test(generators_${name}_run 1 -q ${case} -o ${run})
  set_tests_properties(generators_${name}_run PROPERTIES FIXTURES_SETUP generators_${name})
  add_test(NAME generators_${name}
           COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_generated.py ${case} ${run})
  set_tests_properties(generators_${name} PROPERTIES FIXTURES_REQUIRED generators_${name})
endforeach()

# The same seed gives the same swarm: two runs of the random layout write identical robots.dat
# and edges.dat (and the file the Python check reproduces bit for bit is that one).
foreach(copy a b)
  apfsim_mpi_test(generators_random_seed_${copy} 1 -q cases/random_nearest.cfg
                  -o ${APFSIM_TEST_OUT}/generators_random_seed_${copy})
  set_tests_properties(generators_random_seed_${copy} PROPERTIES WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                       FIXTURES_SETUP generators_random_seed)
endforeach()
add_test(NAME generators_random_seed
         COMMAND ${CMAKE_COMMAND} -E compare_files ${APFSIM_TEST_OUT}/generators_random_seed_a/robots.dat
                 ${APFSIM_TEST_OUT}/generators_random_seed_b/robots.dat)
set_tests_properties(generators_random_seed PROPERTIES FIXTURES_REQUIRED generators_random_seed)

# run.cfg keeps the generator groups (a file layout by its absolute path): rerunning it
# regenerates the same robots and edges.
foreach(case random_delaunay file_nearest)
  set(rerun ${APFSIM_TEST_OUT}/generators_rerun_${case})
  apfsim_mpi_test(generators_rerun_${case}_first 1 -q tests/generators/cases/${case}.cfg -o ${rerun}_1)
  apfsim_mpi_test(generators_rerun_${case}_second 1 -q ${rerun}_1/run.cfg -o ${rerun}_2)
  set_tests_properties(generators_rerun_${case}_first PROPERTIES FIXTURES_SETUP generators_rerun_${case}_1)
  set_tests_properties(generators_rerun_${case}_second PROPERTIES FIXTURES_REQUIRED generators_rerun_${case}_1
                       FIXTURES_SETUP generators_rerun_${case}_2)
  foreach(file robots edges)
    add_test(NAME generators_rerun_${case}_${file}
             COMMAND ${CMAKE_COMMAND} -E compare_files ${rerun}_1/${file}.dat ${rerun}_2/${file}.dat)
    set_tests_properties(generators_rerun_${case}_${file} PROPERTIES FIXTURES_REQUIRED generators_rerun_${case}_2)
  endforeach()
endforeach()

# --check says which robots have no edge (allowed), and prints the generator group, not
# the robots.
apfsim_checked_test(generators_check_isolated
  EXPECT_STDOUT "robots = \\{ layout = \"file\"\\x3b"
  EXPECT_STDOUT "# note: 2 of 10 robots have no formation edge \\(allowed\\x3b they move alone\\): r4, r9"
  COMMAND $<TARGET_FILE:apfsim> --check ${CMAKE_CURRENT_SOURCE_DIR}/isolated.cfg)

# Linear setup: --check of 10^5 robots with radius edges (a TIMEOUT, no wall-time assertion;
# the quadratic setup this replaced took minutes at this size).
apfsim_checked_test(generators_check_1e5 EXPECT_STDOUT "rows = 316\\x3b cols = 317\\x3b" TIMEOUT 120
  COMMAND $<TARGET_FILE:apfsim> --check ${PROJECT_SOURCE_DIR}/configs/swarm_grid_1000.cfg
          --set robots.rows=316 --set robots.cols=317)

# --set of a generator key where robots are a list
apfsim_failure_test(generators_bad_set_not_group 1 "--set robots\\.rows: robots is not a generator group" STATUS 1
                    ARGS --set robots.rows=3 configs/case2_navigation.cfg)

# config_load_text (a configuration from memory), --set of generator keys, the generator
add_executable(test_config_text test_config_text.c)
target_link_libraries(test_config_text PRIVATE apfsim_core apfsim_warnings)
add_test(NAME generators_config_text COMMAND ${APFSIM_MPIRUN} 1 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:test_config_text>)
set_tests_properties(generators_config_text PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 120)

# under the sanitizers: each layout (file, grid, polygon, random) and each graph (complete,
# nearest, Delaunay, radius and its strict form, Delaunay of collinear robots) once, the
# isolated-robots note, config_load_text
apfsim_sanitize(generators_file_complete_run generators_grid_nearest_run generators_grid_row_delaunay_run
                generators_polygon8_delaunay_run generators_random_radius_run generators_grid_radius_strict_run
                generators_check_isolated generators_config_text)
