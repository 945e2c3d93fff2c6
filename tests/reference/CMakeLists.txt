# Tests against independent references (tests/reference/README.md), all labelled "quick".
# Included from tests/CMakeLists.txt, whose APFSIM_TEST_OUT, APFSIM_VENV_PYTHON and runners
# (apfsim_run_test, apfsim_failure_test, apfsim_checked_test: tests/run_check.py) it uses.
# Every run starts from an empty output directory (the runner empties "-o DIR") and must
# exit with the expected status; every comparison must exit 0 and print its PASS line.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(reference_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(reference_out ${APFSIM_TEST_OUT}/reference)

# reference_input(PATH): a test input that must exist (a missing one is a configure error)
function(reference_input path)
  if(NOT EXISTS ${path})
    message(FATAL_ERROR "tests/reference: missing test input ${path}")
  endif()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${path})
endfunction()

# reference_run(NAME RANKS OUTDIR [EXPECT REGEX...] [LOG FILE] ARGS...): apfsim on RANKS
# ranks from an empty OUTDIR, status 0, no error (apfsim_run_test); LOG FILE keeps its
# output for a comparison that reads the summary; sets up fixture NAME.
function(reference_run name ranks outdir)
  cmake_parse_arguments(PARSE_ARGV 3 R "" "LOG" "EXPECT;ARGS")
  set(options)
  if(R_EXPECT)
    list(APPEND options EXPECT ${R_EXPECT})
  endif()
  if(R_LOG)
    list(APPEND options LOG ${R_LOG})
  endif()
  apfsim_run_test(${name} ${ranks} ${options} ARGS ${R_ARGS} -o ${outdir})
  set_tests_properties(${name} PROPERTIES LABELS quick FIXTURES_SETUP ${name})
endfunction()

# reference_compare(NAME FIXTURE PASS_LINE COMMAND...): a comparison of a run (fixture
# FIXTURE) with its reference: status 0 and its PASS_LINE printed
function(reference_compare name fixture pass_line)
  apfsim_checked_test(${name} EXPECT "^${pass_line}$" REJECT "FAIL" COMMAND ${ARGN})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED ${fixture} LABELS quick)
endfunction()

# ---------------------------------------------------------------------------------------
# Regression against the independent DOP853 references (README.md explains each tolerance
# from RK4's measured error at the step used here). tolerances.txt, one line per case:
#   case steps tol vtol ranks output_every config
# ---------------------------------------------------------------------------------------
reference_input(${reference_dir}/tolerances.txt)
reference_input(${PROJECT_SOURCE_DIR}/tests/compare.py)
file(STRINGS ${reference_dir}/tolerances.txt tolerance_lines)
set(number "[0-9]+(\\.[0-9]*)?([eE][-+]?[0-9]+)?")
set(n_cases 0)
foreach(line IN LISTS tolerance_lines)
  if(line MATCHES "^#" OR line MATCHES "^[ \t]*$")
    continue()
  endif()
  string(REPLACE " " ";" fields "${line}")
  list(LENGTH fields n_fields)
  set(bad "")
  if(NOT n_fields EQUAL 7)
    set(bad "${n_fields} fields")
  else()
    list(GET fields 0 case)
    list(GET fields 1 steps)
    list(GET fields 2 tol)
    list(GET fields 3 vtol)
    list(GET fields 4 ranks)
    list(GET fields 5 every)
    list(GET fields 6 config)
    if(NOT case MATCHES "^[a-z0-9_]+$")
      set(bad "case \"${case}\"")
    elseif(NOT steps MATCHES "^[1-9][0-9]*$")
      set(bad "steps \"${steps}\"")
    elseif(NOT tol MATCHES "^${number}$")
      set(bad "tol \"${tol}\"")
    elseif(NOT vtol MATCHES "^${number}$")
      set(bad "vtol \"${vtol}\"")
    elseif(NOT ranks MATCHES "^[1-9][0-9]*(,[1-9][0-9]*)*$")
      set(bad "ranks \"${ranks}\"")
    elseif(NOT every MATCHES "^[1-9][0-9]*$")
      set(bad "output_every \"${every}\"")
    elseif(NOT config MATCHES "^[A-Za-z0-9_./-]+\\.cfg$")
      set(bad "config \"${config}\"")
    endif()
  endif()
  if(bad)
    message(FATAL_ERROR "tests/reference/tolerances.txt: cannot parse the line \"${line}\" (${bad}): expected "
                        "\"case steps tol vtol ranks output_every config\", single spaces, ranks comma-separated")
  endif()
  string(REPLACE "," ";" rank_list "${ranks}")
  reference_input(${PROJECT_SOURCE_DIR}/${config})
  reference_input(${reference_dir}/${case})
  file(GLOB ref_files ${reference_dir}/${case}/Robot*.dat)
  if(NOT ref_files)
    message(FATAL_ERROR "tests/reference/${case}: no Robot<name>.dat")
  endif()
  foreach(np IN LISTS rank_list)
    set(run ${reference_out}/regression_${case}_np${np})
    reference_run(regression_${case}_np${np}_run ${np} ${run}
                  ARGS -q ${config} --set simulation.steps=${steps} --set simulation.output_every=${every})
    reference_compare(regression_${case}_np${np} regression_${case}_np${np}_run "compare\\.py: PASS"
                      ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/compare.py ${run} ${reference_dir}/${case}
                      --tol ${tol} --vtol ${vtol})
  endforeach()
  math(EXPR n_cases "${n_cases} + 1")
endforeach()
if(n_cases EQUAL 0)
  message(FATAL_ERROR "tests/reference/tolerances.txt: no cases")
endif()

# ---------------------------------------------------------------------------------------
# The 2005 scheme and probe against scheme2005.py, an independent Python implementation
# (README.md, "The 2005 scheme"): every step replayed from apfsim's state (defect <= 1e-12;
# a differing probe decision only at a near tie, listed), the free run within the measured
# rounding growth x 10, and the README's figures.
# ---------------------------------------------------------------------------------------
set(scheme2005 ${APFSIM_VENV_PYTHON} ${reference_dir}/scheme2005.py)
set(scheme2005_pass "scheme2005\\.py: PASS")
reference_input(${reference_dir}/scheme2005.py)

# configs/2005/case2_2005.cfg: h = 5e-4, 16000 steps; max edge error 0.0133 (README),
# asserted from the independent run, from apfsim's rows and from apfsim's summary line
set(case2005 configs/2005/case2_2005.cfg)
reference_input(${PROJECT_SOURCE_DIR}/${case2005})
set(run ${reference_out}/scheme2005_case2_2005)
reference_run(scheme2005_case2_2005_run 3 ${run} LOG ${run}/apfsim.log
              EXPECT "formation error  max \\| \\|r_ij\\| - d_ij \\| = 0\\.0133[0-9]* \\(edge"
              ARGS ${case2005} --set simulation.output_every=1)
reference_compare(scheme2005_case2_2005 scheme2005_case2_2005_run ${scheme2005_pass}
                  ${scheme2005} ${case2005} --run ${run} --log ${run}/apfsim.log --tol 1e-10 --vtol 1e-8
                  --replay-tol 1e-12 --expect-edge-error 0.0133)

# configs/2005/case2_paper.cfg: h = 5e-3; apfsim stops at t = 0.62 (step 124) with robot B
# outside the workspace, exit status 1 on every rank, one rank printing it (README: "stops
# case2_paper.cfg at t = 0.62 with robot B left the workspace"), keeping the 124 rows
# t = 0..0.615; the independent run agrees on robot, disc and step, reaches edge error 0.5
# at t = 0.515 and is NaN at 0.66
set(paper configs/2005/case2_paper.cfg)
reference_input(${PROJECT_SOURCE_DIR}/${paper})
set(run ${reference_out}/scheme2005_case2_paper)
apfsim_failure_test(scheme2005_case2_paper_run 3
  "apfsim: error: robot B left the workspace \\(center \\(0, 0\\), radius 5\\.2\\) at t = 0\\.62 \\(step 124 of 2000\\)"
  STATUS 1 KEPT ${run}/RobotA.dat MIN_ROWS 124 ARGS -q ${paper} -o ${run})
set_tests_properties(scheme2005_case2_paper_run PROPERTIES LABELS quick FIXTURES_SETUP scheme2005_case2_paper_run)
reference_compare(scheme2005_case2_paper scheme2005_case2_paper_run ${scheme2005_pass}
                  ${scheme2005} ${paper} --run ${run} --tol 2e-9 --vtol 1e-6 --replay-tol 1e-12 --expect-rows 124
                  --expect-stop B,workspace,0.62 --expect-edge-error-reaches 0.5,0.51,0.52
                  --expect-nan-after 0.655,0.66)

# tests/configs/step2005_masses.cfg: the 2005 scheme with what the 2005 cases lack (masses
# 1.0, 1.3, 0.7, k_d = 15, an initial velocity), t = 0..2, h = 5e-4
set(step_masses tests/configs/step2005_masses.cfg)
reference_input(${PROJECT_SOURCE_DIR}/${step_masses})
set(run ${reference_out}/scheme2005_step_masses)
reference_run(scheme2005_step_masses_run 3 ${run} ARGS -q ${step_masses} --set simulation.output_every=1)
reference_compare(scheme2005_step_masses scheme2005_step_masses_run ${scheme2005_pass}
                  ${scheme2005} ${step_masses} --run ${run} --tol 5e-12 --vtol 1e-11 --replay-tol 1e-12)

# under the sanitizers: a later t_start on 2 ranks, the 2005 paper's step leaving the
# workspace
apfsim_sanitize(regression_shifted_start_np2_run scheme2005_case2_paper_run)
