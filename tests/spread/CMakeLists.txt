# Spread swarms (parallel/spread.c): each rank makes only its share of a grid, polygon or
# random layout with radius or nearest edges. Label neighbor (rank comparisons); one run
# under the sanitizers (spread_sanitized: the sort, the candidates, the random tiles'
# phases and the nearest closure on 4 ranks).
set(spread_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(spread_out ${APFSIM_TEST_OUT}/spread)
set(spread_check ${APFSIM_VENV_PYTHON} ${spread_dir}/check_spread.py ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:apfsim>)

apfsim_checked_test(spread_identical EXPECT "check_spread: 0 failed" TIMEOUT 600
  COMMAND ${spread_check} ${spread_out}/identity identity ${spread_dir}/grid_nearest_start.cfg
          ${spread_dir}/polygon_radius.cfg ${spread_dir}/random_separated.cfg ${spread_dir}/random_nearest.cfg)
apfsim_checked_test(spread_share EXPECT "check_spread: 0 failed"
  COMMAND ${spread_check} ${spread_out}/share share ${spread_dir}/grid_share.cfg 4)
set_tests_properties(spread_identical spread_share PROPERTIES LABELS neighbor)

apfsim_run_test(spread_sanitized 4 EXPECT "ghosts per rank" REJECT "apfsim: error"
  ARGS ${spread_dir}/random_nearest.cfg --set simulation.exchange="neighbor" -o ${spread_out}/sanitized)
set_tests_properties(spread_sanitized PROPERTIES LABELS "neighbor")
apfsim_sanitize(spread_sanitized)
