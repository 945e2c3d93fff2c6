# Every term of the equations of motion against an independent evaluation, the RK4 weights
# and the step coupling's held forces (test_terms.c), on 1 rank. Label quick. Included from
# tests/CMakeLists.txt, whose APFSIM_MPIRUN and APFSIM_MPI_ENV it uses.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
add_executable(test_terms test_terms.c)
target_include_directories(test_terms PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../unit)
target_link_libraries(test_terms PRIVATE apfsim_core apfsim_warnings)
add_test(NAME terms COMMAND ${APFSIM_MPIRUN} 1 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:test_terms> ${MPIEXEC_POSTFLAGS})
set_tests_properties(terms PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 120 LABELS "quick;sanitize")
