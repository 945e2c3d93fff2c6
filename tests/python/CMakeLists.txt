# The Python package apfsim (python/apfsim, docs/api.md "Python") on 3 ranks through mpi4py:
# case 2 stepped in pieces, its states read between the pieces equal to the Robot*.dat rows
# and its files byte for byte the executable's; bad configurations raising apfsim.Error on
# every rank; the context manager closing the run. The package loads the build's libapfsim
# (APFSIM_LIBRARY). mpi4py in .venv is built against the system's Open MPI (bootstrap), so
# an MPICH build skips them.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(dir ${APFSIM_TEST_OUT}/python)
set(case2 configs/case2_navigation.cfg)
set(python_run ${APFSIM_MPIRUN} 3 ${MPIEXEC_PREFLAGS} ${APFSIM_VENV_PYTHON})

apfsim_mpi_test(python_executable_case2 3 -q ${case2} -o ${dir}/executable_case2)
apfsim_checked_test(python_case2_pieces EXPECT_STDOUT "27 robot states compared at steps .*, 0 failures"
                    REJECT "apfsim: error" "Traceback" CLEAN ${dir}/case2
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/case2_pieces.py ${case2} ${dir}/case2)
add_test(NAME python_case2_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/executable_case2 ${dir}/case2)
set_tests_properties(python_executable_case2 python_case2_pieces PROPERTIES FIXTURES_SETUP python_case2)
set_tests_properties(python_case2_identical PROPERTIES FIXTURES_REQUIRED python_case2)

apfsim_checked_test(python_bad_config
                    EXPECT_STDOUT "3 of 3 ranks raised apfsim.Error with file:line: key for each bad input"
                    REJECT "Traceback" CLEAN ${dir}/after_bad
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/bad_config.py tests/bad/steps_negative.cfg
                            ${case2} ${dir}/after_bad)
apfsim_checked_test(python_context_manager EXPECT_STDOUT "context manager: 0 problems on 3 ranks"
                    REJECT "Traceback" "apfsim: error" CLEAN ${dir}/context
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/context.py ${case2} ${dir}/context)
apfsim_checked_test(python_restart EXPECT_STDOUT "restart: ([3-9]|[1-9][0-9]) of \\1 files identical to the whole run's, 0 problems"
                    REJECT "Traceback" "apfsim: error" CLEAN ${dir}/restart
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/restart.py ${case2} ${dir}/restart)
apfsim_mpi_test(python_executable_swarm_10k 3 -q tests/configs/swarm_10k.cfg -o ${dir}/executable_swarm_10k)
apfsim_checked_test(python_swarm_10k EXPECT_STDOUT "swarm: 10000 robots on 3 ranks, owned sets a partition: True, 0 ranks"
                    REJECT "Traceback" "apfsim: error" CLEAN ${dir}/swarm_10k
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/swarm.py tests/configs/swarm_10k.cfg ${dir}/swarm_10k)
add_test(NAME python_swarm_10k_identical
         COMMAND sh -c "\"$0\" \"$1\" \"$2/trajectory.h5\" \"$3/trajectory.h5\" && cmp \"$2/diagnostics.dat\" \"$3/diagnostics.dat\""
                 ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/comm/same_h5.py ${dir}/executable_swarm_10k
                 ${dir}/swarm_10k)
set_tests_properties(python_executable_swarm_10k python_swarm_10k PROPERTIES FIXTURES_SETUP python_swarm)
set_tests_properties(python_swarm_10k_identical PROPERTIES FIXTURES_REQUIRED python_swarm)
# the same from the installed package (tests/api's prefix: cmake --install of this build),
# the library the package loads named by APFSIM_LIBRARY
apfsim_checked_test(python_installed_swarm_10k EXPECT_STDOUT "swarm: 10000 robots on 3 ranks, owned sets a partition: True, 0 ranks"
                    "library: .*/api/installed/prefix/lib/libapfsim.so"
                    REJECT "Traceback" "apfsim: error" CLEAN ${dir}/installed_swarm_10k
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/swarm.py tests/configs/swarm_10k.cfg ${dir}/installed_swarm_10k)
set_property(TEST python_installed_swarm_10k APPEND PROPERTY ENVIRONMENT
             APFSIM_LIBRARY=${APFSIM_TEST_OUT}/api/installed/prefix/lib/libapfsim.so)
set_tests_properties(python_installed_swarm_10k PROPERTIES FIXTURES_REQUIRED api_example FIXTURES_SETUP python_installed)
add_test(NAME python_installed_swarm_10k_identical
         COMMAND sh -c "\"$0\" \"$1\" \"$2/trajectory.h5\" \"$3/trajectory.h5\" && cmp \"$2/diagnostics.dat\" \"$3/diagnostics.dat\""
                 ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/comm/same_h5.py ${dir}/executable_swarm_10k
                 ${dir}/installed_swarm_10k)
set_tests_properties(python_installed_swarm_10k_identical PROPERTIES FIXTURES_REQUIRED "python_swarm;python_installed")
apfsim_checked_test(python_contact_metrics EXPECT_STDOUT "contact metrics: [1-9][0-9]* contacts, separation -[0-9.e-]+, 0 problems on 3 ranks"
                    REJECT "Traceback" CLEAN ${dir}/contact
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/contact_metrics.py configs/safety/antipodal_swap.cfg
                            ${dir}/contact)

apfsim_checked_test(python_driver EXPECT_STDOUT "driver: 400 callbacks, filtered [1-9][0-9]* stages, 0 problems on 3 ranks"
                    REJECT "Traceback" CLEAN ${dir}/driver
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/driver.py configs/safety/antipodal_swap_filter.cfg
                            ${dir}/driver)
apfsim_checked_test(python_inputs EXPECT_STDOUT "inputs: double_integrator .* 0 problems on 3 ranks"
                    REJECT "Traceback" CLEAN ${dir}/inputs
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/inputs.py ${dir}/inputs)
# the library in 3-D: 6-double states, 3-component inputs and metrics against numpy's RK4
apfsim_checked_test(python_space EXPECT_STDOUT "space: 3-D states .* 0 problems on 3 ranks"
                    REJECT "Traceback" CLEAN ${dir}/space
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/space.py ${dir}/space)

# a Python controller reimplementing the gradient law (apfsim.Run(controller=fn), through the
# controller plugin ABI) against the executable's built-in gradient law on case 2, 3 ranks:
# the same trajectories (byte for byte: the same arithmetic, -k_f grad phi from the same
# gradient); a controller that raises or returns the wrong shape stops the run on every rank
set(gradient_case2 control.law=gradient simulation.t_end=2 simulation.steps=4000)
apfsim_mpi_test(python_executable_gradient 3 -q ${case2} --set control.law=gradient --set simulation.t_end=2
                --set simulation.steps=4000 -o ${dir}/executable_gradient)
apfsim_checked_test(python_controller EXPECT_STDOUT "python controller: 0 problems on 3 ranks"
                    REJECT "Traceback" CLEAN ${dir}/controller
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/controller.py ${case2} ${dir}/controller
                            ${gradient_case2})
add_test(NAME python_controller_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/executable_gradient
                 ${dir}/controller/gradient)
set_tests_properties(python_executable_gradient python_controller PROPERTIES FIXTURES_SETUP python_controller)
set_tests_properties(python_controller_identical PROPERTIES FIXTURES_REQUIRED python_controller)

# ... and in 3-D (configs/3d/case2_tetrahedron.cfg: u of 3 a robot, the context's dimension)
set(tetrahedron configs/3d/case2_tetrahedron.cfg)
set(gradient_3d control.law=gradient simulation.t_end=2 simulation.steps=4000 simulation.diagnostics=true
                simulation.output_every=1)
set(gradient_3d_args)
foreach(set IN LISTS gradient_3d)
  list(APPEND gradient_3d_args --set ${set})
endforeach()
apfsim_mpi_test(python_executable_gradient_3d 3 -q ${tetrahedron} ${gradient_3d_args} -o ${dir}/executable_gradient_3d)
apfsim_checked_test(python_controller_3d EXPECT_STDOUT "python controller: 0 problems on 3 ranks"
                    REJECT "Traceback" CLEAN ${dir}/controller_3d
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/controller.py ${tetrahedron} ${dir}/controller_3d
                            ${gradient_3d})
add_test(NAME python_controller_3d_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/executable_gradient_3d
                 ${dir}/controller_3d/gradient)
set_tests_properties(python_executable_gradient_3d python_controller_3d PROPERTIES FIXTURES_SETUP python_controller_3d)
set_tests_properties(python_controller_3d_identical PROPERTIES FIXTURES_REQUIRED python_controller_3d)

# ... and on a 10^4-robot spread swarm (100 x 100 grid, radius edges, ghosts) on 3 ranks
set(swarm_sets robots.rows=100 robots.cols=100 simulation.t_end=0.1 simulation.steps=100 simulation.output_every=10
               simulation.output_format=text)
set(swarm_args)
foreach(set IN LISTS swarm_sets)
  list(APPEND swarm_args --set ${set})
endforeach()
apfsim_mpi_test(python_executable_swarm 3 -q configs/swarm_grid_1000.cfg ${swarm_args} -o ${dir}/executable_swarm)
apfsim_checked_test(python_controller_swarm
                    EXPECT_STDOUT "gradient_controller: 10000 of 10000 robots driven by the Python law on 3 ranks"
                    REJECT "Traceback" "apfsim: error" CLEAN ${dir}/controller_swarm
                    COMMAND ${python_run} ${CMAKE_CURRENT_SOURCE_DIR}/gradient_controller.py
                            configs/swarm_grid_1000.cfg ${dir}/controller_swarm ${swarm_sets})
add_test(NAME python_controller_swarm_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/executable_swarm
                 ${dir}/controller_swarm)
set_tests_properties(python_executable_swarm python_controller_swarm PROPERTIES FIXTURES_SETUP python_swarm)
set_tests_properties(python_controller_swarm_identical PROPERTIES FIXTURES_REQUIRED python_swarm)

set(python_tests python_executable_case2 python_case2_pieces python_case2_identical python_bad_config
                 python_context_manager python_restart python_executable_swarm_10k python_swarm_10k
                 python_swarm_10k_identical python_installed_swarm_10k python_installed_swarm_10k_identical
                 python_contact_metrics python_driver python_inputs python_space python_executable_gradient python_controller
                 python_controller_identical python_executable_gradient_3d python_controller_3d python_controller_3d_identical python_executable_swarm python_controller_swarm
                 python_controller_swarm_identical)
set_property(TEST python_case2_pieces python_bad_config python_context_manager python_restart python_swarm_10k
             python_contact_metrics python_driver python_inputs python_space python_controller python_controller_3d python_controller_swarm APPEND PROPERTY ENVIRONMENT
             APFSIM_LIBRARY=$<TARGET_FILE:apfsim_shared>)
set_property(TEST ${python_tests} APPEND PROPERTY LABELS python)
apfsim_needs(openmpi ${python_tests})
