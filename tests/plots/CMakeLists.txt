# Tests of the plotting package scripts/apfsim_plot (issues 4 and 9): pytest on this
# folder, with its inputs in the environment (see conftest.py): two short case-2 runs made
# by the fixture plot_runs (stage and step coupling), apfsim_phi, which prints apfsim's own
# phi, and apfsim itself (apfsim_plot resolves config files with apfsim --check). The
# package is imported from this source tree: scripts/ is on PYTHONPATH.
#
# Expected from the parent: APFSIM_VENV_PYTHON, and APFSIM_PLOT_RUN_DIR /
# APFSIM_PLOT_RUN_DIR_B with the fixture plot_runs that writes them. When the parent does
# not define the run directories, the fixture is defined here.

if(NOT DEFINED APFSIM_PLOT_RUN_DIR)
  set(APFSIM_PLOT_RUN_DIR ${APFSIM_TEST_OUT}/plots_case2_stage)
  set(APFSIM_PLOT_RUN_DIR_B ${APFSIM_TEST_OUT}/plots_case2_step)
  # (the first second of case 2 at its own step, h = 8/16000: 2001 rows, not the 16001
  # of 16000 steps to t = 1 that every plot test read and drew before)
  apfsim_mpi_test(plots_fixture_case2_stage 3 -q configs/case2_navigation.cfg
                  --set simulation.t_end=1.0 --set simulation.steps=2000 -o ${APFSIM_PLOT_RUN_DIR})
  apfsim_mpi_test(plots_fixture_case2_step 3 -q configs/case2_navigation.cfg
                  --set simulation.t_end=1.0 --set simulation.steps=2000 --set simulation.coupling=step
                  -o ${APFSIM_PLOT_RUN_DIR_B})
  set_tests_properties(plots_fixture_case2_stage plots_fixture_case2_step PROPERTIES
                       FIXTURES_SETUP plot_runs)
endif()

# One ctest test per file (plots_<file>, e.g. plots_lazy for test_lazy.py), so that they
# run side by side (one pytest of them all took 200 s of CPU alone: the longest test of the
# suite); each through tests/run_check.py: status 0, at least one test passed, none failed
# or skipped. The session's fixtures (conftest.py) are cheap, made again per file.
file(GLOB plot_test_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
if(NOT plot_test_files)
  message(FATAL_ERROR "tests/plots: no test_*.py")
endif()
foreach(file IN LISTS plot_test_files)
  get_filename_component(stem ${file} NAME_WE)
  string(REGEX REPLACE "^test_" "plots_" name ${stem})
  apfsim_checked_test(${name} TIMEOUT 900 EXPECT "[1-9][0-9]* passed" REJECT "[0-9]+ (failed|skipped|errors?)\\b"
                      COMMAND ${APFSIM_VENV_PYTHON} -m pytest -q -p no:cacheprovider
                              --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-tmp-${stem} ${file})
  set_tests_properties(${name} PROPERTIES
    FIXTURES_REQUIRED plot_runs
    ENVIRONMENT "${APFSIM_MPI_ENV};PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts;APFSIM=$<TARGET_FILE:apfsim>;APFSIM_RUN_DIR=${APFSIM_PLOT_RUN_DIR};APFSIM_RUN_DIR_B=${APFSIM_PLOT_RUN_DIR_B};APFSIM_PHI=$<TARGET_FILE:apfsim_phi>;APFSIM_PLOTS_STRICT=1;MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig"
    LABELS plots)
endforeach()
# the longest of them (about 30 to 45 s of CPU each: 10^5 robots, the large runs, every
# command on every input) start first under ctest -j, also in a fresh build (no
# Testing/Temporary/CTestCostData.txt yet)
set_tests_properties(plots_lazy plots_large plots_outputs PROPERTIES COST 40)
