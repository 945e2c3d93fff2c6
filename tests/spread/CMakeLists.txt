# Spread swarms (parallel/spread.c): each rank makes only its share of a grid, polygon,
# random or file layout with radius or nearest edges. Label neighbor (rank comparisons); two
# runs under the sanitizers (spread_sanitized: the sort, the candidates, the random tiles'
# phases and the nearest closure on 4 ranks; spread_file_neighbor_np3: a file's parts).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(spread_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(spread_out ${APFSIM_TEST_OUT}/spread)
set(spread_check ${APFSIM_VENV_PYTHON} ${spread_dir}/check_spread.py ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:apfsim>)

apfsim_checked_test(spread_identical EXPECT "check_spread: 0 failed" TIMEOUT 600
  COMMAND ${spread_check} ${spread_out}/identity identity ${spread_dir}/grid_nearest_start.cfg
          ${spread_dir}/polygon_radius.cfg ${spread_dir}/random_separated.cfg ${spread_dir}/random_nearest.cfg)
apfsim_checked_test(spread_share EXPECT "check_spread: 0 failed"
  COMMAND ${spread_check} ${spread_out}/share share ${spread_dir}/grid_share.cfg 4)
set_tests_properties(spread_identical spread_share PROPERTIES LABELS neighbor)
# the stability advisor's peak within the run's (10^6 robots on 2 ranks, advisor on and off)
apfsim_checked_test(spread_advisor_memory EXPECT "check_memory: ok"
  COMMAND ${APFSIM_VENV_PYTHON} ${spread_dir}/check_memory.py ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:apfsim>
          ${spread_out}/memory ${PROJECT_SOURCE_DIR}/configs/swarm_grid_1000.cfg 1000 2)
set_tests_properties(spread_advisor_memory PROPERTIES LABELS neighbor)

apfsim_run_test(spread_sanitized 4 EXPECT "ghosts per rank" REJECT "apfsim: error"
  ARGS ${spread_dir}/random_nearest.cfg --set simulation.exchange="neighbor" -o ${spread_out}/sanitized)
set_tests_properties(spread_sanitized PROPERTIES LABELS "neighbor")
apfsim_sanitize(spread_sanitized)

# ---------------------------------------------------------------------------------------
# The file layout: each rank reads its own part of the robots file (byte ranges cut at
# line ends), and bad rows still get file:line messages in any rank's part. The files come
# from make_csv.py at test time (fixed-width lines: known lines sit on the parts'
# boundaries; see its docstring).
# ---------------------------------------------------------------------------------------
set(sp_files ${CMAKE_CURRENT_BINARY_DIR}/files)
set(make_csv ${CMAKE_CURRENT_SOURCE_DIR}/make_csv.py)
set(same_files ${PROJECT_SOURCE_DIR}/tests/same_files.py)

# the files: 300 robots (names, x, y, vx, vy, mass), and one spoilt row each
set(bad_cases
    # name        spoilt line   ranks  the message
    "number|5:number|4|bad_number\\.csv:5: y: expected a finite number, got \"1\\.0x\""
    "name_last|290:name|4|bad_name_last\\.csv:290: name: expected 1 to 63 letters, digits, '_', '-' or '\\.', got \"bad name!\""
    "fields_across|78:fields|4|bad_fields_across\\.csv:78: expected 6 comma-separated fields \\(as the header\\), got 5"
    "mass_rank1|79:mass|4|bad_mass_rank1\\.csv:79: mass: expected a number > 0, got \"-1\""
    "number_rank2|155:number|4|bad_number_rank2\\.csv:155: y: expected a finite number, got \"1\\.0x\""
    "fields_rank2of3|206:fields|3|bad_fields_rank2of3\\.csv:206: expected 6 comma-separated fields \\(as the header\\), got 5"
    "duplicate|200:duplicate=3|4|robots\\.path: .*bad_duplicate\\.csv:200: duplicate robot name \"n[0-9]+\" \\(also line 3\\)"
    "duplicate_across|79:duplicate=78|4|robots\\.path: .*bad_duplicate_across\\.csv:79: duplicate robot name \"n[0-9]+\" \\(also line 78\\)")
set(config_tests spread_files_good spread_files_start)
add_test(NAME spread_files_good COMMAND ${APFSIM_VENV_PYTHON} ${make_csv} ${sp_files} good)
add_test(NAME spread_files_start COMMAND ${APFSIM_VENV_PYTHON} ${make_csv} ${sp_files} start --obstacle-at 200)
foreach(case IN LISTS bad_cases)
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 1 spoilt)
  add_test(NAME spread_files_bad_${name} COMMAND ${APFSIM_VENV_PYTHON} ${make_csv} ${sp_files} bad_${name} --bad ${spoilt})
  list(APPEND config_tests spread_files_bad_${name})
endforeach()
set_tests_properties(${config_tests} PROPERTIES FIXTURES_SETUP spread_files LABELS neighbor)

# ---------------------------------------------------------------------------------------
# Byte-identical Robot*.dat: the spread file on 1, 2, 3, 4 ranks = the whole file
# (allgather) on 1 and 3 = the same robots as a list (never spread) on 2 and 4; and
# diagnostics.dat, whose sums follow the partition, = the list's on the same ranks
# ---------------------------------------------------------------------------------------
set(dirs)
set(runs)
foreach(run neighbor:1 neighbor:2 neighbor:3 neighbor:4 allgather:1 allgather:3 list:2 list:4)
  string(REPLACE ":" ";" parts ${run})
  list(GET parts 0 kind)
  list(GET parts 1 np)
  set(dir ${spread_out}/file/good_${kind}_np${np})
  if(kind STREQUAL "list")
    apfsim_mpi_test(spread_file_${kind}_np${np} ${np} -q good.cfg -o ${dir})
    set_tests_properties(spread_file_${kind}_np${np} PROPERTIES WORKING_DIRECTORY ${sp_files}/list)
  else()
    apfsim_mpi_test(spread_file_${kind}_np${np} ${np} -q good.cfg --set simulation.exchange="${kind}" -o ${dir})
    set_tests_properties(spread_file_${kind}_np${np} PROPERTIES WORKING_DIRECTORY ${sp_files})
  endif()
  set_tests_properties(spread_file_${kind}_np${np} PROPERTIES FIXTURES_REQUIRED spread_files
                       FIXTURES_SETUP spread_file_runs LABELS neighbor)
  list(APPEND dirs ${dir})
endforeach()
add_test(NAME spread_file_identical COMMAND ${APFSIM_VENV_PYTHON} ${same_files} ${dirs})
set(checks spread_file_identical)
foreach(pair neighbor_np1:allgather_np1 neighbor_np2:list_np2 neighbor_np4:list_np4)
  string(REPLACE ":" ";" parts ${pair})
  list(GET parts 0 a)
  list(GET parts 1 b)
  add_test(NAME spread_file_diagnostics_${a}
           COMMAND ${CMAKE_COMMAND} -E compare_files ${spread_out}/file/good_${a}/diagnostics.dat ${spread_out}/file/good_${b}/diagnostics.dat)
  list(APPEND checks spread_file_diagnostics_${a})
endforeach()
# robots.dat and edges.dat, written by every rank from its own robots and counted edges
# (edges.dat names both ends: a ghost's name comes from its owner)
foreach(np 2 3 4)
  foreach(table robots edges)
    add_test(NAME spread_file_${table}_np${np}
             COMMAND ${CMAKE_COMMAND} -E compare_files ${spread_out}/file/good_allgather_np1/${table}.dat
                     ${spread_out}/file/good_neighbor_np${np}/${table}.dat)
    list(APPEND checks spread_file_${table}_np${np})
  endforeach()
endforeach()
# the neighbor runs were spread, each rank holding less than the whole swarm
add_test(NAME spread_file_was_spread
         COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_setup.py 300 ${spread_out}/file/good_neighbor_np1
                 ${spread_out}/file/good_neighbor_np2 ${spread_out}/file/good_neighbor_np3 ${spread_out}/file/good_neighbor_np4)
list(APPEND checks spread_file_was_spread)
set_tests_properties(${checks} PROPERTIES FIXTURES_REQUIRED spread_file_runs LABELS neighbor)

# ---------------------------------------------------------------------------------------
# Bad rows in rank 0's part, the last rank's, across a part boundary and on the first line
# of a part; duplicate names within and across parts: the whole file's message (file:line),
# printed once, exit status 1 on every rank
# ---------------------------------------------------------------------------------------
set(bad_tests)
foreach(case IN LISTS bad_cases)
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 2 np)
  list(GET parts 3 expect)
  apfsim_failure_test(spread_file_bad_${name} ${np} "${expect}" ARGS -q ${sp_files}/bad_${name}.cfg -o ${spread_out}/file/bad_${name})
  list(APPEND bad_tests spread_file_bad_${name})
endforeach()
# the whole file's reader (allgather) says the same
apfsim_failure_test(spread_file_bad_fields_across_whole 4
                    "bad_fields_across\\.csv:78: expected 6 comma-separated fields \\(as the header\\), got 5"
                    ARGS -q ${sp_files}/bad_fields_across.cfg --set simulation.exchange="allgather"
                         -o ${spread_out}/file/bad_fields_across_whole)
# start = { ... } and the start-position check on a spread file: the robot of line 200,
# turned and moved, starts in an obstacle
apfsim_failure_test(spread_file_start_in_obstacle 3
                    "start\\.cfg:[0-9]+: robots \\(/.*/start\\.csv line 200\\): robot \"n[0-9]+\" starts at .*inside obstacle 1 .*expected a position in free space"
                    ARGS -q ${sp_files}/start.cfg -o ${spread_out}/file/start_in_obstacle)
list(APPEND bad_tests spread_file_bad_fields_across_whole spread_file_start_in_obstacle)
set_tests_properties(${bad_tests} PROPERTIES FIXTURES_REQUIRED spread_files LABELS neighbor)

# under the sanitizers: the spread file's setup once (every piece: the parts, the scans,
# the duplicate check, the owners' names and velocities)
apfsim_sanitize(spread_file_neighbor_np3)
