# apfsim --sweep (issue 16): members equal standalone runs, the same table on any ranks and
# ranks_per_member, statuses as rows, each bad sweep file refused on every rank, the values
# of the members recomputed, stop and resume. Checks by tests/sweep/sweep_check.py.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(sweep_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(sweep_out ${APFSIM_TEST_OUT}/sweep)
set(sweep_check ${APFSIM_VENV_PYTHON} ${sweep_dir}/sweep_check.py)
set(case2 configs/case2_navigation.cfg)
set(apfsim_np1 ${APFSIM_MPIRUN} 1 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS})
# case 2 over 4 s (8000 steps): members of about 15 ms
set(short --set simulation.t_end=4.0 --set simulation.steps=8000)

# sweep_run(NAME RANKS ARGS...): apfsim --sweep on RANKS ranks into ${sweep_out}/NAME, a fixture
function(sweep_run name ranks)
  apfsim_run_test(sweep_${name}_run ${ranks} ARGS --overwrite ${ARGN} -o ${sweep_out}/${name})
  set_tests_properties(sweep_${name}_run PROPERTIES FIXTURES_SETUP sweep_${name} LABELS sweep)
endfunction()
# sweep_test(NAME FIXTURES COMMAND...): a check of the runs of FIXTURES
function(sweep_test name fixtures)
  apfsim_checked_test(sweep_${name} EXPECT "sweep_check [a-z]+: [1-9][0-9]* passed, 0 failed" COMMAND ${ARGN})
  set(required)
  foreach(f ${fixtures})
    list(APPEND required sweep_${f})
  endforeach()
  set_tests_properties(sweep_${name} PROPERTIES FIXTURES_REQUIRED "${required}" LABELS sweep)
endfunction()

# member identity: 6 members of a 2-axis product, each row against a standalone run
sweep_run(identity 2 --sweep ${sweep_dir}/identity.sweep ${case2} ${short})
sweep_test(identity identity ${sweep_check} identity ${sweep_out}/identity ${sweep_out}/identity_standalone
           ${case2} --set simulation.t_end=4.0 --set simulation.steps=8000 --need-arrival -- ${apfsim_np1})

# a 3-D sweep (simulation.dimension = 3): a random start.offset [dx, dy, dz] (three
# columns) crossed with an axis, each row against a standalone run, the draws in Python
set(tetrahedron configs/3d/case2_tetrahedron.cfg)
set(space_sets --set simulation.t_end=8.0 --set simulation.steps=16000 --set simulation.output_every=1)
sweep_run(space 2 --sweep ${sweep_dir}/space.sweep ${tetrahedron} ${space_sets})
sweep_test(space space ${sweep_check} identity ${sweep_out}/space ${sweep_out}/space_standalone
           ${tetrahedron} ${space_sets} --need-arrival -- ${apfsim_np1})
sweep_test(space_values space ${sweep_check} values ${sweep_out}/space
           --bounds "[[\"start.offset[0]\", -0.5, 0.5], [\"start.offset[1]\", -0.5, 0.5], [\"start.offset[2]\", -0.5, 1.0]]")

# the same table on 1, 2 and 3 ranks (ranks_per_member 1), and on 2 and 4 ranks with
# ranks_per_member 2 (one group of two, two groups of two)
set(ranks_sets --set simulation.t_end=2.0 --set simulation.steps=4000)
foreach(np 1 2 3)
  sweep_run(ranks_np${np} ${np} --sweep ${sweep_dir}/ranks.sweep ${case2} ${ranks_sets})
endforeach()
foreach(np 2 4)
  sweep_run(ranks_rpm2_np${np} ${np} --sweep ${sweep_dir}/ranks_rpm2.sweep ${case2} ${ranks_sets})
endforeach()
sweep_test(same_tables "ranks_np1;ranks_np2;ranks_np3;ranks_rpm2_np2;ranks_rpm2_np4"
           ${sweep_check} same ${sweep_out}/ranks_np1 ${sweep_out}/ranks_np2 ${sweep_out}/ranks_np3
           ${sweep_out}/ranks_rpm2_np2 ${sweep_out}/ranks_rpm2_np4)

# statuses are rows: collisions, a departure from the workspace, starts inside the obstacle
# and outside the workspace; exit 0
sweep_run(statuses 2 --sweep ${sweep_dir}/statuses.sweep ${sweep_dir}/statuses.cfg)
sweep_test(statuses statuses ${sweep_check} statuses ${sweep_out}/statuses
           collision completed left_workspace invalid invalid collision)
sweep_run(unstable 2 --sweep ${sweep_dir}/unstable.sweep ${case2} --set simulation.stability=refuse)
sweep_test(unstable unstable ${sweep_check} statuses ${sweep_out}/unstable completed unstable unstable)

# the members' values: ranges, product order, zip, the random draws (SplitMix64 here in Python)
sweep_run(values 2 --sweep ${sweep_dir}/values.sweep ${case2} --set simulation.t_end=0.5 --set simulation.steps=1000)
sweep_test(values values ${sweep_check} values ${sweep_out}/values
           --ranges "[{\"key\": \"control.gain\", \"from\": 2.0, \"to\": 8.0, \"count\": 4}, {\"key\": \"potential.kappa\", \"from\": 1.0, \"to\": 4.0, \"count\": 3, \"spacing\": \"log\"}]"
           --bounds "[[\"start.offset[0]\", -0.5, 0.5], [\"start.offset[1]\", -0.25, 0.25], [\"robots[1].mass\", 0.5, 2.0]]")
sweep_run(zip 1 --sweep ${sweep_dir}/zip.sweep ${case2} --set simulation.t_end=0.5 --set simulation.steps=1000)
sweep_test(zip zip ${sweep_check} values ${sweep_out}/zip)

# the start setting (start.rotation about the centroid, then start.offset), listed robots
# and a generated polygon
sweep_test(start_listed "" ${sweep_check} start ${case2} ${sweep_out}/start_listed -- $<TARGET_FILE:apfsim>)
sweep_test(start_generated "" ${sweep_check} start ${sweep_dir}/polygon.cfg ${sweep_out}/start_generated
           --rotation -1.1 --offset 0.5 0.75 -- $<TARGET_FILE:apfsim>)

# stop and resume: SIGINT to every rank once 4 rows are in and a member waits at its start
# (hold_shim.c: members 6 on wait for the signal), --resume, the uninterrupted table
add_library(apfsim_hold_shim SHARED hold_shim.c)
target_link_libraries(apfsim_hold_shim PRIVATE apfsim_warnings ${CMAKE_DL_LIBS})
apfsim_checked_test(sweep_resume EXPECT "sweep_check resume: [1-9][0-9]* passed, 0 failed" TIMEOUT 600
                    COMMAND ${sweep_check} resume ${sweep_out}/resume_stopped ${sweep_out}/resume_full --after 4
                            --hold-shim $<TARGET_FILE:apfsim_hold_shim> --hold-from 6
                            -- ${APFSIM_MPIRUN} 2 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS}
                               --sweep ${sweep_dir}/resume.sweep ${case2})
set_tests_properties(sweep_resume PROPERTIES LABELS sweep)

# a bad sweep file: refused before any member runs, on every rank (status 1 each, one
# message): each tests/sweep/bad/*.sweep names its message on its first line
file(GLOB bad_sweeps ${sweep_dir}/bad/*.sweep)
foreach(bad IN LISTS bad_sweeps)
  get_filename_component(name ${bad} NAME_WE)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${bad})
  file(STRINGS ${bad} head LIMIT_COUNT 1)
  if(NOT head MATCHES "^# expect: (.+)$")
    message(FATAL_ERROR "${bad}: the first line must be \"# expect: REGEX\"")
  endif()
  apfsim_rank_test(sweep_bad_${name} 2 "${CMAKE_MATCH_1}" ARGS --sweep ${bad} ${case2} -o ${sweep_out}/bad_${name})
  set_tests_properties(sweep_bad_${name} PROPERTIES LABELS sweep)
endforeach()
apfsim_rank_test(sweep_bad_restart 2 "--sweep with --restart"
                 ARGS --sweep ${sweep_dir}/identity.sweep --restart ${sweep_out}/none.bin ${case2} -o ${sweep_out}/bad_restart)
apfsim_rank_test(sweep_bad_missing_file 2 "nonexistent\\.sweep: cannot read the sweep file"
                 ARGS --sweep ${sweep_dir}/nonexistent.sweep ${case2} -o ${sweep_out}/bad_missing)
apfsim_rank_test(sweep_bad_base 2 "--set: control\\.gain: expected a number >= 0, got -1"
                 ARGS --sweep ${sweep_dir}/identity.sweep ${case2} --set control.gain=-1 -o ${sweep_out}/bad_base)
# an earlier sweep in DIR is refused without --overwrite or --resume (--output=DIR: the
# test runner empties the directories given as "-o DIR")
apfsim_rank_test(sweep_bad_existing 2 "holds an earlier sweep \\(sweep\\.csv\\). pass --overwrite"
                 ARGS --sweep ${sweep_dir}/statuses.sweep ${sweep_dir}/statuses.cfg --output=${sweep_out}/statuses)
apfsim_rank_test(sweep_bad_space_pair 2 "space_pair\\.sweep:4: sweep\\.random\\[0\\]\\.lower: expected three numbers \\[x, y, z\\]"
                 ARGS --sweep ${sweep_dir}/space_pair.sweep ${tetrahedron} -o ${sweep_out}/bad_space_pair)
set_tests_properties(sweep_bad_space_pair PROPERTIES LABELS sweep)
set_tests_properties(sweep_bad_restart sweep_bad_missing_file sweep_bad_base sweep_bad_existing PROPERTIES LABELS sweep)
set_tests_properties(sweep_bad_existing PROPERTIES FIXTURES_REQUIRED sweep_statuses)

# the plot command on a real sweep's table (tests/plots checks the figures themselves)
apfsim_checked_test(sweep_plot EXPECT_STDOUT "wrote .*sweep\\.png: start of 6 members"
                    COMMAND ${APFSIM_VENV_PYTHON} -m apfsim_plot sweep ${sweep_out}/statuses)
set_tests_properties(sweep_plot PROPERTIES FIXTURES_REQUIRED sweep_statuses LABELS sweep
                     ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/scripts;APFSIM=$<TARGET_FILE:apfsim>;MPLBACKEND=Agg;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/mplconfig")

# under the sanitizers (see the top of tests/CMakeLists.txt): a sweep whose members collide,
# leave the workspace and start inside the obstacle, members of 2 ranks each on 4 ranks
# (their own communicators), a bad sweep file and --sweep with --restart
apfsim_sanitize(sweep_statuses_run sweep_ranks_rpm2_np4_run sweep_bad_restart sweep_bad_missing_file)
