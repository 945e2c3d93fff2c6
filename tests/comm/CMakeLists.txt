# A run on its own communicator: two runs side by side in one 4-rank job (two halves,
# exchange_split), case 2 with text output and five robots with HDF5 output, each compared
# byte for byte with the same configuration run alone on 2 ranks.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
add_executable(two_runs two_runs.c)
target_link_libraries(two_runs PRIVATE apfsim_core apfsim_warnings)
set(case2 configs/case2_navigation.cfg)
set(five tests/configs/five_robots.cfg)
# 2000 steps; under the sanitizers (the two runs in one job, and the standalone runs they
# are compared with) 500 at the same step size: the same path, a quarter of the HDF5
# rows, whose allocations LeakSanitizer unwinds in full
set(t_end 1.0)
set(steps 2000)
if(APFSIM_SANITIZE)
  set(t_end 0.25)
  set(steps 500)
endif()
set(short simulation.t_end=${t_end} simulation.steps=${steps})
set(dir ${APFSIM_TEST_OUT}/comm)
apfsim_mpi_test(comm_alone_case2 2 -q ${case2} --set simulation.t_end=${t_end} --set simulation.steps=${steps}
                -o ${dir}/alone_case2)
apfsim_mpi_test(comm_alone_five 2 -q ${five} --set simulation.t_end=${t_end} --set simulation.steps=${steps}
                --set simulation.output_format="hdf5" -o ${dir}/alone_five)
apfsim_checked_test(comm_two_runs EXPECT "half 0 \\(2 ranks\\).*status 0" "half 1 \\(2 ranks\\).*status 0"
                    CLEAN ${dir}/together_case2 ${dir}/together_five
                    COMMAND ${APFSIM_MPIRUN} 4 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:two_runs> ${MPIEXEC_POSTFLAGS}
                            ${case2} ${dir}/together_case2 ${short} --
                            ${five} ${dir}/together_five ${short} simulation.output_format="hdf5")
set_tests_properties(comm_two_runs PROPERTIES FIXTURES_SETUP comm_runs)
set_tests_properties(comm_two_runs PROPERTIES FIXTURES_REQUIRED comm_runs_alone)
set_tests_properties(comm_alone_case2 comm_alone_five PROPERTIES FIXTURES_SETUP comm_runs_alone)
add_test(NAME comm_two_runs_case2_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/alone_case2 ${dir}/together_case2)
add_test(NAME comm_two_runs_five_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/same_h5.py ${dir}/alone_five/trajectory.h5
                 ${dir}/together_five/trajectory.h5)
set_tests_properties(comm_two_runs_case2_identical comm_two_runs_five_identical PROPERTIES FIXTURES_REQUIRED comm_runs)

# under the sanitizers: two runs on their own communicators in one job (the standalone
# runs it needs come as its fixture)
apfsim_sanitize(comm_two_runs)

# A run stepped in pieces (sim_begin, sim_advance_to, sim_finish), case 2 on 3 ranks, its
# files compared byte for byte with the executable's run (comm_alone_case2's settings)
add_executable(stepped_run stepped_run.c)
target_link_libraries(stepped_run PRIVATE apfsim_core apfsim_warnings)
apfsim_mpi_test(comm_whole_case2 3 -q ${case2} --set simulation.t_end=${t_end} --set simulation.steps=${steps}
                --set simulation.diagnostics=true -o ${dir}/whole_case2)
apfsim_checked_test(comm_stepped_run EXPECT "in [0-9]+ pieces, 0 ended wrong: status 0"
                    CLEAN ${dir}/stepped_case2
                    COMMAND ${APFSIM_MPIRUN} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:stepped_run> ${MPIEXEC_POSTFLAGS}
                            ${case2} ${dir}/stepped_case2 ${short} simulation.diagnostics=true)
add_test(NAME comm_stepped_run_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/same_files.py ${dir}/whole_case2 ${dir}/stepped_case2)
add_test(NAME comm_stepped_run_diagnostics_identical
         COMMAND ${CMAKE_COMMAND} -E compare_files ${dir}/whole_case2/diagnostics.dat ${dir}/stepped_case2/diagnostics.dat)
set_tests_properties(comm_whole_case2 comm_stepped_run PROPERTIES FIXTURES_SETUP comm_stepped)
set_tests_properties(comm_stepped_run_identical comm_stepped_run_diagnostics_identical
                     PROPERTIES FIXTURES_REQUIRED comm_stepped)
apfsim_sanitize(comm_stepped_run)
