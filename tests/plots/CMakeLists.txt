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
  apfsim_mpi_test(plots_fixture_case2_stage 3 -q configs/case2_navigation.cfg
                  --set simulation.t_end=1.0 -o ${APFSIM_PLOT_RUN_DIR})
  apfsim_mpi_test(plots_fixture_case2_step 3 -q configs/case2_navigation.cfg
                  --set simulation.t_end=1.0 --set simulation.coupling=step
                  -o ${APFSIM_PLOT_RUN_DIR_B})
  set_tests_properties(plots_fixture_case2_stage plots_fixture_case2_step PROPERTIES
                       FIXTURES_SETUP plot_runs)
endif()

# through tests/run_check.py: status 0, at least one test passed, none failed or skipped
apfsim_checked_test(plots_pytest TIMEOUT 900 EXPECT "[1-9][0-9]* passed" REJECT "[0-9]+ (failed|skipped|errors?)\\b"
                    COMMAND ${APFSIM_VENV_PYTHON} -m pytest -q -p no:cacheprovider
                            --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-tmp ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(plots_pytest PROPERTIES
  FIXTURES_REQUIRED plot_runs
  ENVIRONMENT "${APFSIM_MPI_ENV};PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts;APFSIM=$<TARGET_FILE:apfsim>;APFSIM_RUN_DIR=${APFSIM_PLOT_RUN_DIR};APFSIM_RUN_DIR_B=${APFSIM_PLOT_RUN_DIR_B};APFSIM_PHI=$<TARGET_FILE:apfsim_phi>;APFSIM_PLOTS_STRICT=1;MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig"
  TIMEOUT 1800
  LABELS plots)
