# 64-bit global indices (apf_index, params.h): the pure functions fed indices above 2^31
# (test_index64.c), and the loader's limits on swarms too large to build here: a 10^5 x 10^5
# grid with radius edges (10^10 robots) passes the configuration and is refused by the
# spread setup's per-rank check (its share of 10^10 robots, more than one rank's int arrays
# hold) before anything is made; one robot row above APF_ROBOTS_MAX (10^12) is refused
# naming it; a whole (allgather) swarm above APF_WHOLE_ROBOTS_MAX, and --check on a spread
# swarm above it, likewise; libconfig's 32-bit integers (below). Each refusal comes before any per-robot allocation (well under
# a second). Label quick.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(index64_cfg ${PROJECT_SOURCE_DIR}/configs/swarm_grid_1000.cfg)
set(index64_out ${APFSIM_TEST_OUT}/index64)

add_executable(test_index64 test_index64.c)
target_link_libraries(test_index64 PRIVATE apfsim_core apfsim_warnings)
apfsim_checked_test(index64_unit EXPECT "test_index64: [1-9][0-9]* passed, 0 failed" COMMAND $<TARGET_FILE:test_index64>)

apfsim_run_test(index64_grid_1e10_accepted 1 STATUS 1
  EXPECT "apfsim: error: 10000000000 robots on 1 rank are 10000000000 a rank, more than the 536870911 one rank holds \\(its local indices are int\\): expected at least 19 ranks"
  REJECT "configs/swarm_grid_1000\\.cfg:"
  ARGS ${index64_cfg} --set robots.rows=100000 --set robots.cols=100000 -o ${index64_out}/grid_1e10)
apfsim_run_test(index64_grid_above_limit 1 STATUS 1
  EXPECT "swarm_grid_1000\\.cfg:26: robots: a grid of 1000001 x 1000000 is more than 1000000000000 robots, the most apfsim runs"
  ARGS ${index64_cfg} --set robots.rows=1000001 --set robots.cols=1000000 -o ${index64_out}/above)
# libconfig 1.5 wraps an integer beyond 32 bits round unless it ends in L: a file's is
# refused, a --set value taken as written (3 x 10^9 robots, refused by the share check)
apfsim_run_test(index64_wide_literal_refused 1 STATUS 1
  EXPECT "grid_wide_literal\\.cfg:29: the integer 3000000000 is beyond 32 bits, which libconfig reads wrapped round without its suffix: expected 3000000000L"
  ARGS ${CMAKE_CURRENT_SOURCE_DIR}/grid_wide_literal.cfg -o ${index64_out}/wide)
# ... and in every file it @includes, at any depth: the message names the included file and
# line; with the suffix there the number is read whole (5 x 10^9 rows, not 705032704)
apfsim_run_test(index64_wide_literal_included_refused 1 STATUS 1
  EXPECT "apfsim: error: tests/index64/include_rows_wide\\.inc:2: the integer 5000000000 is beyond 32 bits, which libconfig reads wrapped round without its suffix: expected 5000000000L \\(in the file @include'd at tests/index64/include_robots\\.inc:2\\)"
  ARGS tests/index64/include_wide.cfg -o ${index64_out}/wide_included)
apfsim_run_test(index64_wide_literal_included_suffixed 1 STATUS 1
  EXPECT "include_suffixed\\.cfg:28: robots: a grid of 5000000000 x 1000 is more than 1000000000000 robots"
  REJECT "beyond 32 bits"
  ARGS tests/index64/include_suffixed.cfg -o ${index64_out}/wide_included_suffixed)
apfsim_run_test(index64_wide_set_taken 1 STATUS 1
  EXPECT "apfsim: error: 3000000000 robots on 1 rank are 3000000000 a rank, more than the 536870911"
  ARGS ${index64_cfg} --set robots.rows=3000000000 --set robots.cols=1 -o ${index64_out}/wide_set)
apfsim_run_test(index64_whole_above_limit 1 STATUS 1
  EXPECT "robots: 100010000 robots, more than the 100000000 of a swarm every rank holds whole\\x3b a grid, polygon, random or file layout with formation\\.edges of type \"radius\" or \"nearest\" and simulation\\.exchange other than \"allgather\" is spread over the ranks instead \\(up to 1000000000000 robots\\)"
  ARGS ${index64_cfg} --set robots.rows=10001 --set robots.cols=10000 --set simulation.exchange=\"allgather\"
       -o ${index64_out}/whole)
apfsim_run_test(index64_check_above_whole 1 STATUS 1
  EXPECT "robots: --check makes a spread swarm whole to show it, up to 100000000 robots: this one has 400000000 \\(a run makes each rank's share\\)"
  ARGS --check ${index64_cfg} --set robots.rows=20000 --set robots.cols=20000)
set_tests_properties(index64_unit index64_grid_1e10_accepted index64_grid_above_limit index64_wide_literal_refused
                     index64_wide_literal_included_refused index64_wide_literal_included_suffixed index64_wide_set_taken index64_whole_above_limit index64_check_above_whole PROPERTIES LABELS quick)
apfsim_sanitize(index64_unit index64_grid_1e10_accepted)
