# Tests of the benchmark scripts (scripts/bench_*.py, issue 8): pytest on this folder. No
# timings are asserted: the summary parser on today's and the expected summary forms, the
# grid networks against scipy's cKDTree, the Hilbert ghost census against a brute-force
# count, the network model's arithmetic, and a short LAMMPS run of a generated data file
# (skipped when `lmp` is not installed). Expected from the parent: APFSIM_VENV_PYTHON.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)

add_test(NAME bench_pytest
         COMMAND ${APFSIM_VENV_PYTHON} -m pytest -q -p no:cacheprovider
                 --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-tmp ${CMAKE_CURRENT_SOURCE_DIR}
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(bench_pytest PROPERTIES
  ENVIRONMENT "${APFSIM_MPI_ENV};APFSIM=$<TARGET_FILE:apfsim>"
  TIMEOUT 300
  LABELS bench)
