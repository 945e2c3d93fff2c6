# The C API (include/apfsim/apfsim.h, docs/api.md): a client program against the shared
# libapfsim of the build (test_api.c), and examples/ built against the installed package
# and run on 3 ranks, its files compared with the executable's run of case 2.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(dir ${APFSIM_TEST_OUT}/api)
set(case2 configs/case2_navigation.cfg)

add_executable(test_api test_api.c)
target_link_libraries(test_api PRIVATE apfsim_shared apfsim_warnings)
apfsim_checked_test(api_client EXPECT_STDOUT "15 robot states compared" "test_api: 0 failures"
                    REJECT "apfsim: error" CLEAN ${dir}/client ${dir}/client_collision
                    COMMAND ${APFSIM_MPIRUN} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:test_api> ${MPIEXEC_POSTFLAGS}
                            ${case2} ${dir}/client tests/bad/steps_negative.cfg A,B,C tests/runs/collision_last_rank.cfg)

# apf_write_checkpoint's checkpoint (step 250 of the client's run) continued by
# `apfsim --restart` in a copy of the client's directory: the same files as the client's
# run to its end
apfsim_checked_test(api_restart_from_checkpoint
                    COMMAND sh -c "rm -rf \"$1\" && cp -r \"$0\" \"$1\" && exec \"$2\" \"$3\" 3 \"$4\" -q --restart \"$1/checkpoint.bin\""
                            ${dir}/client ${dir}/client_restarted ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG}
                            $<TARGET_FILE:apfsim>)
add_test(NAME api_restart_from_checkpoint_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/client ${dir}/client_restarted)
set_tests_properties(api_client PROPERTIES FIXTURES_SETUP api_client_run)
set_tests_properties(api_restart_from_checkpoint PROPERTIES FIXTURES_REQUIRED api_client_run FIXTURES_SETUP api_restarted)
set_tests_properties(api_restart_from_checkpoint_identical PROPERTIES FIXTURES_REQUIRED api_restarted)

# the same checkpoint continued through the API (apf_open_checkpoint) on 2 ranks, in
# pieces: the same files again
add_executable(api_restart api_restart.c)
target_link_libraries(api_restart PRIVATE apfsim_shared apfsim_warnings)
apfsim_checked_test(api_open_checkpoint EXPECT_STDOUT "restarted at step 250, ended at step 2000"
                    REJECT "apfsim: error" "failed"
                    COMMAND sh -c "rm -rf \"$1\" && cp -r \"$0\" \"$1\" && exec \"$2\" \"$3\" 2 \"$4\" \"$1/checkpoint.bin\""
                            ${dir}/client ${dir}/client_api_restarted ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG}
                            $<TARGET_FILE:api_restart>)
add_test(NAME api_open_checkpoint_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/client ${dir}/client_api_restarted)
set_tests_properties(api_open_checkpoint PROPERTIES FIXTURES_REQUIRED api_client_run FIXTURES_SETUP api_api_restarted)
set_tests_properties(api_open_checkpoint_identical PROPERTIES FIXTURES_REQUIRED api_api_restarted)

# apf_open_args: the executable's command line through the library, the same files as
# the executable's with the same arguments; bad arguments refused
add_executable(api_args api_args.c)
target_link_libraries(api_args PRIVATE apfsim_shared apfsim_warnings)
apfsim_checked_test(api_open_args EXPECT_STDOUT "api_args: 0 failures" CLEAN ${dir}/args
                    COMMAND ${APFSIM_MPIRUN} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:api_args> ${MPIEXEC_POSTFLAGS}
                            ${case2} ${dir}/args)
apfsim_checked_test(api_open_args_refused STATUS 1 EXPECT_STDOUT "api_args: 0 failures"
                    EXPECT "unknown option --bogus" "--check is the executable's" REJECT "Usage: apfsim"
                    COMMAND ${APFSIM_MPIRUN} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:api_args> ${MPIEXEC_POSTFLAGS}
                            refuse ${case2})
apfsim_mpi_test(api_open_args_executable 3 -q --set simulation.steps=500 ${case2} -o ${dir}/args_executable)
add_test(NAME api_open_args_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/args_executable ${dir}/args)
set_tests_properties(api_open_args api_open_args_executable PROPERTIES FIXTURES_SETUP api_args_runs)
set_tests_properties(api_open_args_identical PROPERTIES FIXTURES_REQUIRED api_args_runs)
apfsim_sanitize(api_open_args)

# a driver's calls (the sweep's members): a step callback (the files still the
# executable's), a run without files, the ends' kinds and reasons, the filter's ledger
add_executable(api_callback api_callback.c)
target_link_libraries(api_callback PRIVATE apfsim_shared apfsim_warnings)
apfsim_checked_test(api_step_callback EXPECT_STDOUT "api_callback: 0 failures" CLEAN ${dir}/driver
                    COMMAND ${APFSIM_MPIRUN} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:api_callback> ${MPIEXEC_POSTFLAGS}
                            ${case2} ${dir}/driver tests/bad/steps_negative.cfg
                            configs/safety/antipodal_swap_filter.cfg)
add_test(NAME api_step_callback_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/args_executable
                 ${dir}/driver/callback)
set_tests_properties(api_step_callback PROPERTIES FIXTURES_SETUP api_callback_run)
set_tests_properties(api_step_callback_identical PROPERTIES FIXTURES_REQUIRED "api_callback_run;api_args_runs")
apfsim_sanitize(api_step_callback)

# the executable's run and the installed example's, byte for byte
apfsim_mpi_test(api_executable_case2 3 -q ${case2} -o ${dir}/executable_case2)
apfsim_checked_test(api_installed_example EXPECT_STDOUT "centroid distance [0-9.e-]+ at t = 8"
                    "exports [0-9]+ apf_ functions and nothing else"
                    "case2_static \\(libapfsim.a\\): the same Robot"
                    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/installed_example.sh ${PROJECT_BINARY_DIR}
                            ${PROJECT_SOURCE_DIR} ${dir}/installed ${dir}/example_case2 ${MPIEXEC_EXECUTABLE}
                            ${MPIEXEC_NUMPROC_FLAG})
set_tests_properties(api_installed_example PROPERTIES TIMEOUT 600)
add_test(NAME api_installed_example_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/executable_case2
                 ${dir}/example_case2)
# the 10^4-robot swarm: trajectory.h5 (every dataset and attribute but the directory's
# name) and diagnostics.dat
apfsim_mpi_test(api_executable_swarm_10k 3 -q tests/configs/swarm_10k.cfg -o ${dir}/executable_swarm_10k)
add_test(NAME api_installed_example_swarm_10k_identical
         COMMAND sh -c "\"$0\" \"$1\" \"$2/trajectory.h5\" \"$3/trajectory.h5\" && cmp \"$2/diagnostics.dat\" \"$3/diagnostics.dat\""
                 ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/comm/same_h5.py ${dir}/executable_swarm_10k
                 ${dir}/example_case2_swarm_10k)
set_tests_properties(api_executable_case2 api_executable_swarm_10k api_installed_example PROPERTIES FIXTURES_SETUP api_example)
set_tests_properties(api_installed_example_identical api_installed_example_swarm_10k_identical PROPERTIES FIXTURES_REQUIRED api_example)
set_property(TEST api_client api_restart_from_checkpoint api_restart_from_checkpoint_identical api_open_checkpoint
             api_open_checkpoint_identical api_open_args api_open_args_refused api_open_args_executable api_open_args_identical
             api_executable_case2 api_executable_swarm_10k api_installed_example_swarm_10k_identical
             api_installed_example api_installed_example_identical APPEND PROPERTY LABELS api)
# under the sanitizers: the API's paths (opens that fail, a run in pieces, a checkpoint, a
# failing run); the installed example is a build of its own, release only
apfsim_sanitize(api_client)
