# Tests of the plotting package scripts/apfsim_plot (issues 4 and 9): pytest on this
# folder, with its inputs in the environment (see conftest.py): two short case-2 runs made
# by the fixture plot_runs (stage and step coupling), apfsim_phi, which prints apfsim's own
# phi, and apfsim itself (apfsim_plot resolves config files with apfsim --check). The
# package is imported from this source tree: scripts/ is on PYTHONPATH.
#
# Expected from the parent: APFSIM_VENV_PYTHON, and APFSIM_PLOT_RUN_DIR /
# APFSIM_PLOT_RUN_DIR_B with the fixture plot_runs that writes them. When the parent does
# not define the run directories, the fixture is defined here.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)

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
# The lighter files (plot_session_files) run in one pytest session, plots_session (a
# fixture: session.py run), so that Python, matplotlib, h5py and the fixtures load once
# (about 1.5 s of CPU per file, most of such a file's time); their tests plots_<file> read
# their file's results from it (session.py report), with the same checks.
file(GLOB plot_test_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
if(NOT plot_test_files)
  message(FATAL_ERROR "tests/plots: no test_*.py")
endif()
set(plot_session_files data energy errors hdf5 interrupted potential sweep_plot)
set(plot_env "${APFSIM_MPI_ENV};PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts;APFSIM=$<TARGET_FILE:apfsim>;APFSIM_RUN_DIR=${APFSIM_PLOT_RUN_DIR};APFSIM_RUN_DIR_B=${APFSIM_PLOT_RUN_DIR_B};APFSIM_PHI=$<TARGET_FILE:apfsim_phi>;APFSIM_PLOTS_STRICT=1;MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig")
set(plot_session_xml ${CMAKE_CURRENT_BINARY_DIR}/plots_session.xml)
set(session_paths "")
foreach(file IN LISTS plot_test_files)
  get_filename_component(stem ${file} NAME_WE)
  string(REGEX REPLACE "^test_" "plots_" name ${stem})
  string(REGEX REPLACE "^test_" "" short ${stem})
  if(short IN_LIST plot_session_files)
    list(APPEND session_paths ${file})
    apfsim_checked_test(${name} EXPECT "${stem}: [1-9][0-9]* passed" REJECT "[0-9]+ (failed|skipped|errors?)\\b"
                        COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/session.py report ${plot_session_xml} ${file})
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED plots_session LABELS plots)
  else()
    apfsim_checked_test(${name} TIMEOUT 900 EXPECT "[1-9][0-9]* passed" REJECT "[0-9]+ (failed|skipped|errors?)\\b"
                        COMMAND ${APFSIM_VENV_PYTHON} -m pytest -q -p no:cacheprovider
                                --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-tmp-${stem} ${file})
    set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED plot_runs ENVIRONMENT "${plot_env}" LABELS plots)
  endif()
endforeach()
list(LENGTH plot_session_files expected)
list(LENGTH session_paths found)
if(NOT expected EQUAL found)
  message(FATAL_ERROR "tests/plots: plot_session_files names ${expected} files, ${found} found")
endif()
apfsim_checked_test(plots_session TIMEOUT 900 EXPECT "pytest exited [01]: .*passed"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/session.py run ${plot_session_xml} --
                            -q -p no:cacheprovider --continue-on-collection-errors
                            --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-tmp-session ${session_paths})
set_tests_properties(plots_session PROPERTIES FIXTURES_REQUIRED plot_runs FIXTURES_SETUP plots_session
                     ENVIRONMENT "${plot_env}" LABELS plots)
# the longest of them (about 15 to 25 s of CPU each: 10^5 robots, the large runs, every
# command on every input, the session) start first under ctest -j, also in a fresh build
# (no Testing/Temporary/CTestCostData.txt yet)
set_tests_properties(plots_lazy plots_large plots_outputs plots_session PROPERTIES COST 40)
