# The parallel HDF5 writer alone, on 1, 2 and 3 ranks, robots interleaved over ranks, rows
# crossing the writer's block size; checked with h5py and meshio.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
add_executable(hdf5_writer hdf5_writer.c)
target_link_libraries(hdf5_writer PRIVATE apfsim_core apfsim_warnings)
foreach(np 1 2 3)
  set(dir ${APFSIM_TEST_OUT}/hdf5_writer_np${np})
  add_test(NAME hdf5_writer_np${np}_run
           COMMAND ${CMAKE_COMMAND} -E env ${APFSIM_MPI_ENV} ${APFSIM_MPIRUN} ${np} ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:hdf5_writer> ${MPIEXEC_POSTFLAGS} tests/configs/five_robots.cfg ${dir} 5000
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(hdf5_writer_np${np}_run PROPERTIES FIXTURES_SETUP hdf5_writer_np${np} TIMEOUT 300)
  add_test(NAME hdf5_writer_np${np}
           COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_hdf5.py ${dir} 5000 A B C D E F)
  set_tests_properties(hdf5_writer_np${np} PROPERTIES FIXTURES_REQUIRED hdf5_writer_np${np})
endforeach()

# apfsim's own HDF5 output: the same run as text (2 ranks) and as HDF5 on 1, 2 and 3
# ranks, neighbor exchange on 3 (robots not in blocks): bitwise the text's numbers,
# identical files, read by meshio and apfsim_plot
set(case2 configs/case2_navigation.cfg)
set(short --set simulation.t_end=1.0 --set simulation.steps=2000)
apfsim_mpi_test(hdf5_run_text 2 -q ${case2} ${short} -o ${APFSIM_TEST_OUT}/hdf5_run_text)
set_tests_properties(hdf5_run_text PROPERTIES FIXTURES_SETUP hdf5_run)
set(h5dirs)
foreach(np 1 2 3)
  apfsim_mpi_test(hdf5_run_np${np} ${np} -q ${case2} ${short} --set simulation.output_format="hdf5"
                  -o ${APFSIM_TEST_OUT}/hdf5_run_np${np})
  set_tests_properties(hdf5_run_np${np} PROPERTIES FIXTURES_SETUP hdf5_run)
  list(APPEND h5dirs ${APFSIM_TEST_OUT}/hdf5_run_np${np})
endforeach()
# (rows every 25 steps, 201 rows: the XDMF view of each row is costly under the sanitizers;
# there, where only the run is a test, a fifth of it: 1000 steps, 41 rows)
set(neighbor_length)
if(APFSIM_SANITIZE)
  set(neighbor_length --set simulation.t_end=2.0 --set simulation.steps=1000)
endif()
apfsim_mpi_test(hdf5_run_neighbor 3 -q tests/configs/five_robots.cfg --set simulation.exchange="neighbor"
                --set simulation.output_format="hdf5" --set simulation.output_every=25 ${neighbor_length}
                -o ${APFSIM_TEST_OUT}/hdf5_run_neighbor)
apfsim_mpi_test(hdf5_run_neighbor_text 2 -q tests/configs/five_robots.cfg --set simulation.output_every=25
                -o ${APFSIM_TEST_OUT}/hdf5_run_neighbor_text)
set_tests_properties(hdf5_run_neighbor hdf5_run_neighbor_text PROPERTIES FIXTURES_SETUP hdf5_run)
apfsim_checked_test(hdf5_run_check EXPECT "check_run: [0-9]+ rows of 3 robots, 3 HDF5 runs: ok"
                    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts
                            ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_run.py
                            ${APFSIM_TEST_OUT}/hdf5_run_text ${h5dirs})
apfsim_checked_test(hdf5_run_check_neighbor EXPECT "check_run: [0-9]+ rows of 6 robots, 1 HDF5 runs: ok"
                    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts
                            ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_run.py
                            ${APFSIM_TEST_OUT}/hdf5_run_neighbor_text ${APFSIM_TEST_OUT}/hdf5_run_neighbor)
set_tests_properties(hdf5_run_check hdf5_run_check_neighbor PROPERTIES FIXTURES_REQUIRED hdf5_run)

# under the sanitizers: apfsim's HDF5 output with robots not in blocks (neighbor exchange;
# in blocks: tests/summary, tests/restart). The writer alone crosses its 4096-row block in
# release only: past a few hundred rows under the sanitizers the XDMF view costs minutes
# (about 40 ms a row, see tests/restart).
apfsim_sanitize(hdf5_run_neighbor)
