# DIR/summary.json (issue 9; docs/output.md, "summary.json"), all labelled "summary".
# Included from tests/CMakeLists.txt, whose APFSIM_VENV_PYTHON, APFSIM_TEST_OUT and runners
# (apfsim_run_test, apfsim_failure_test, apfsim_checked_test: each checks its exact exit
# status) it uses. Each run is a fixture; check_summary.py then reads its summary.json with
# json.load and checks it against the run's own files. Regexes cannot hold ";": \x3b.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(summary_out ${APFSIM_TEST_OUT}/summary)
set(summary_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_summary.py)
set(summary_case2 configs/case2_navigation.cfg)
set(summary_short --set simulation.t_end=1.0 --set simulation.steps=2000) # output_every stays 1
set(summary_passed "check_summary: [1-9][0-9]* passed, 0 failed")
set(summary_tests)

# summary_checked(NAME FIXTURE CHECK_ARGS...): check_summary.py after the fixture's run
function(summary_checked name fixture)
  apfsim_checked_test(${name} EXPECT "${summary_passed}" COMMAND ${summary_check} ${ARGN})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED "${fixture}")
endfunction()

# Case 2 on 1, 2 and 3 ranks (2 ranks with -q: the file is written, no text is): each
# summary against its Robot files and the config; then the three agree but for timings.
set(summary_dirs)
foreach(np 1 2 3)
  set(dir ${summary_out}/case2_np${np})
  set(log ${summary_out}/case2_np${np}.log)
  if(np EQUAL 2)
    apfsim_run_test(summary_case2_np${np}_run ${np} REJECT "final centroid|timers  " LOG ${log}
                    FILES ${dir}/summary.json ARGS -q ${summary_case2} ${summary_short} -o ${dir})
    set(quiet --quiet-log ${log})
  else()
    apfsim_run_test(summary_case2_np${np}_run ${np} EXPECT_STDOUT "steps            2000 to t = 1 "
                    FILES ${dir}/summary.json ARGS ${summary_case2} ${summary_short} -o ${dir})
    set(quiet)
  endif()
  set_tests_properties(summary_case2_np${np}_run PROPERTIES FIXTURES_SETUP summary_case2_np${np})
  summary_checked(summary_case2_np${np} summary_case2_np${np} run ${dir} --config ${summary_case2} --ranks ${np}
                  --steps 2000 --status completed --exit-status 0 ${quiet})
  list(APPEND summary_dirs ${dir})
  list(APPEND summary_tests summary_case2_np${np}_run summary_case2_np${np})
endforeach()
summary_checked(summary_case2_same "summary_case2_np1;summary_case2_np2;summary_case2_np3" same ${summary_dirs})
list(APPEND summary_tests summary_case2_same)
# the neighbor exchange: ghosts and bytes per rank (their sum is ghosts_total)
set(neighbor ${summary_out}/case2_neighbor)
apfsim_run_test(summary_case2_neighbor_run 2 FILES ${neighbor}/summary.json
                ARGS -q ${summary_case2} --set simulation.t_end=0.1 --set simulation.steps=200
                     --set simulation.exchange="neighbor" -o ${neighbor})
set_tests_properties(summary_case2_neighbor_run PROPERTIES FIXTURES_SETUP summary_case2_neighbor)
summary_checked(summary_case2_neighbor summary_case2_neighbor run ${neighbor} --config ${summary_case2} --ranks 2
                --steps 200 --status completed --exit-status 0 --exchange neighbor)
list(APPEND summary_tests summary_case2_neighbor_run summary_case2_neighbor)

# A failed run writes it too: the 2005 paper's step leaves the workspace at t = 0.62 (status
# 1 on every rank: the runner checks each rank's own status, and check_summary.py that it is
# the summary's exit_status); a collision of the last rank's robot (its message reaches rank
# 0, which writes the file), with -q.
set(paper ${summary_out}/paper)
apfsim_failure_test(summary_paper_run 2 "robot B left the workspace \\(center \\(0, 0\\), radius 5\\.2\\) at t = 0\\.62 "
                    KEPT ${paper}/RobotB.dat MIN_ROWS 124 ARGS configs/2005/case2_paper.cfg -o ${paper})
set_tests_properties(summary_paper_run PROPERTIES FIXTURES_SETUP summary_paper)
summary_checked(summary_paper summary_paper run ${paper} --config configs/2005/case2_paper.cfg --ranks 2 --steps 2000
                --status failed --failure left_workspace --exit-status 1
                --records ${APFSIM_TEST_OUT}/summary_paper_run_records
                --reason "^robot B left the workspace \\(center \\(0, 0\\), radius 5\\.2\\) at t = 0\\.62 \\(step 124 of 2000\\)")
set(last_rank ${summary_out}/collision_last_rank)
apfsim_failure_test(summary_collision_last_rank_run 3 "robot C hit obstacle 1 \\(center \\(0, 0\\), radius 1\\)"
                    REJECT "final centroid" ARGS -q tests/runs/collision_last_rank.cfg -o ${last_rank})
set_tests_properties(summary_collision_last_rank_run PROPERTIES FIXTURES_SETUP summary_collision_last_rank)
summary_checked(summary_collision_last_rank summary_collision_last_rank run ${last_rank}
                --config tests/runs/collision_last_rank.cfg --ranks 3 --steps 400 --status failed --failure collision
                --exit-status 1 --records ${APFSIM_TEST_OUT}/summary_collision_last_rank_run_records
                --reason "^robot C hit obstacle 1 \\(center \\(0, 0\\), radius 1\\) at t = 0\\.7 \\(step 70 of 400\\)")
# an integrator's failure (ARKode out of steps): its messages, one a line, are the reason
set(arkode_fails ${summary_out}/arkode_max_steps)
apfsim_failure_test(summary_arkode_max_steps_run 2 "more than arkode\\.max_steps = 1 steps"
                    ARGS -q configs/case2_arkode.cfg --set arkode.max_steps=1 -o ${arkode_fails})
set_tests_properties(summary_arkode_max_steps_run PROPERTIES FIXTURES_SETUP summary_arkode_max_steps)
summary_checked(summary_arkode_max_steps summary_arkode_max_steps run ${arkode_fails} --config configs/case2_arkode.cfg
                --ranks 2 --steps 16000 --status failed --failure failed --exit-status 1
                --records ${APFSIM_TEST_OUT}/summary_arkode_max_steps_run_records
                --reason "^ARKode: the integration from t = 0 to t = 0\\.01 failed\\nARKode: .*ARK_TOO_MUCH_WORK.*\\nARKode: more than arkode\\.max_steps = 1 steps in one output interval$")
# a state that is no longer finite (case 1 at h = 0.8, the advisor ignored; its figures
# overflow: only how it ended is checked)
set(non_finite ${summary_out}/non_finite)
apfsim_failure_test(summary_non_finite_run 2 "robot A: non-finite state .* at t = 3\\.2 \\(step 4 of 10\\)"
                    ARGS -q configs/case1_quadratic.cfg --set simulation.steps=10 --set simulation.stability="ignore"
                         -o ${non_finite})
set_tests_properties(summary_non_finite_run PROPERTIES FIXTURES_SETUP summary_non_finite)
summary_checked(summary_non_finite summary_non_finite kind ${non_finite} failed non_finite 1
                "^robot A: non-finite state")
list(APPEND summary_tests summary_paper_run summary_paper summary_collision_last_rank_run summary_collision_last_rank
     summary_arkode_max_steps_run summary_arkode_max_steps
     summary_non_finite_run summary_non_finite)

# Writing it fails (a directory named summary.json is in the way): one message naming the
# file, status 1 on every rank, and no summary.json.tmp left behind.
set(in_the_way ${summary_out}/write_failure)
apfsim_failure_test(summary_write_failure_run 2
                    "summary\\.json: cannot rename summary\\.json\\.tmp to it: Is a directory"
                    MKDIR ${in_the_way}/summary.json
                    ARGS -q ${summary_case2} --set simulation.t_end=0.1 --set simulation.steps=200 -o ${in_the_way})
set_tests_properties(summary_write_failure_run PROPERTIES FIXTURES_SETUP summary_write_failure)
summary_checked(summary_write_failure summary_write_failure none ${in_the_way})
# The disk is full: summary.json.tmp is a link to /dev/full (every write fails with ENOSPC),
# made in a directory the run is pointed at by its setting (run_check.py empties a -o DIR).
set(disk_full ${summary_out}/disk_full)
apfsim_checked_test(summary_disk_full_setup COMMAND sh -c
                    "rm -rf '${disk_full}' && mkdir -p '${disk_full}' && ln -s /dev/full '${disk_full}/summary.json.tmp'")
set_tests_properties(summary_disk_full_setup PROPERTIES FIXTURES_SETUP summary_disk_full_dir)
apfsim_failure_test(summary_disk_full_run 2 "summary\\.json\\.tmp: cannot write: No space left on device"
                    ARGS -q ${summary_case2} --set simulation.t_end=0.1 --set simulation.steps=200
                         --set simulation.output_dir="${disk_full}")
set_tests_properties(summary_disk_full_run PROPERTIES FIXTURES_REQUIRED summary_disk_full_dir
                     FIXTURES_SETUP summary_disk_full)
summary_checked(summary_disk_full summary_disk_full none ${disk_full})
list(APPEND summary_tests summary_write_failure_run summary_write_failure summary_disk_full_setup
     summary_disk_full_run summary_disk_full)

# Every output format writes it, naming its files and rows (diagnostics.dat and the budget
# with any format; none with simulation.diagnostics = false).
foreach(format none hdf5)
  set(dir ${summary_out}/format_${format})
  apfsim_run_test(summary_format_${format}_run 2 FILES ${dir}/summary.json
                  ARGS -q ${summary_case2} --set simulation.t_end=0.1 --set simulation.steps=200
                       --set simulation.output_format="${format}" -o ${dir})
  set_tests_properties(summary_format_${format}_run PROPERTIES FIXTURES_SETUP summary_format_${format})
  summary_checked(summary_format_${format} summary_format_${format} output ${dir} ${format} 201)
  list(APPEND summary_tests summary_format_${format}_run summary_format_${format})
endforeach()
set(dir ${summary_out}/format_none_no_diagnostics)
apfsim_run_test(summary_no_diagnostics_run 2 FILES ${dir}/summary.json
                ARGS -q ${summary_case2} --set simulation.t_end=0.1 --set simulation.steps=200
                     --set simulation.output_format="none" --set simulation.diagnostics=false -o ${dir})
set_tests_properties(summary_no_diagnostics_run PROPERTIES FIXTURES_SETUP summary_no_diagnostics)
summary_checked(summary_no_diagnostics summary_no_diagnostics output ${dir} none 201 --no-diagnostics)
list(APPEND summary_tests summary_no_diagnostics_run summary_no_diagnostics)

# The JSON writer alone (no MPI): strings that need escaping, bytes that are not UTF-8,
# NaN and infinities.
add_executable(summary_writer summary_writer.c)
target_link_libraries(summary_writer PRIVATE apfsim_core apfsim_warnings)
apfsim_checked_test(summary_strings_run CLEAN ${summary_out}/strings COMMAND $<TARGET_FILE:summary_writer>
                    ${summary_out}/strings)
set_tests_properties(summary_strings_run PROPERTIES FIXTURES_SETUP summary_strings)
summary_checked(summary_strings summary_strings strings ${summary_out}/strings)
list(APPEND summary_tests summary_strings_run summary_strings)

set_tests_properties(${summary_tests} PROPERTIES LABELS summary)

# under the sanitizers: the neighbor exchange's counts, an integrator's failure, both
# write failures, output none, the JSON writer (HDF5: tests/restart, tests/hdf5)
apfsim_sanitize(summary_case2_neighbor_run summary_arkode_max_steps_run summary_write_failure_run
                summary_disk_full_run summary_format_none_run summary_strings_run)
