# 3-D runs (issue 24 item 1; docs/model.md, "3-D"), labelled "space". check_space.py
# launches apfsim itself (1 to 4 ranks) and compares with numpy / scipy written from the
# formulas (its header says what each mode checks).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(space_out ${APFSIM_TEST_OUT}/space)
set(space_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space.py)
set(space_launch --apfsim $<TARGET_FILE:apfsim> --mpiexec ${MPIEXEC_EXECUTABLE} --np-flag=${MPIEXEC_NUMPROC_FLAG})
foreach(mode config model ranks restart hdf5 grid)
  apfsim_checked_test(space_${mode} EXPECT "^check_space ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${space_check} ${mode} ${space_launch} --out ${space_out}/${mode})
  set_tests_properties(space_${mode} PROPERTIES LABELS "space")
endforeach()
# the analyses in 3-D (rigidity, the stability advisor, the energy budget): check_space_analysis.py
set(space_analysis_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_analysis.py)
foreach(mode rigidity stability budget)
  apfsim_checked_test(space_analysis_${mode} EXPECT "^check_space_analysis ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${space_analysis_check} ${mode} ${space_launch} --out ${space_out}/analysis_${mode})
  set_tests_properties(space_analysis_${mode} PROPERTIES LABELS "space")
endforeach()
