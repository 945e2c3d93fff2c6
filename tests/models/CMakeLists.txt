# Robot models (issue 24 item 2; docs/model.md, "Robot models"), labelled "models".
# check_models.py launches apfsim itself (1 to 3 ranks) and compares with numpy / scipy
# written from the formulas (its header says what each mode checks).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(models_out ${APFSIM_TEST_OUT}/models)
set(models_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_models.py)
set(models_launch --apfsim $<TARGET_FILE:apfsim> --mpiexec ${MPIEXEC_EXECUTABLE} --np-flag=${MPIEXEC_NUMPROC_FLAG})
foreach(mode si unicycle case2 ranks bad)
  apfsim_checked_test(models_${mode} EXPECT "^check_models ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${models_check} ${mode} ${models_launch} --out ${models_out}/${mode})
  set_tests_properties(models_${mode} PROPERTIES LABELS "models")
endforeach()
