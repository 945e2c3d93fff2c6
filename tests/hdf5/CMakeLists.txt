# The parallel HDF5 writer alone, on 1, 2 and 3 ranks, robots interleaved over ranks, rows
# crossing the writer's block size; checked with h5py and meshio.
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
