# The safety filter's arithmetic (issue 23: src/model/safety.c; docs/model.md, "Safety
# filter"), all labelled "safety" and "quick". Included from tests/CMakeLists.txt, whose
# APFSIM_VENV_PYTHON and apfsim_checked_test (exact exit status and the tally line) it uses.
# test_safety is the C side: its own checks, and the modes that check_safety.py feeds with
# instances to compare against quadprog, scipy's linprog and numpy (check_safety.py's header).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
add_executable(test_safety test_safety.c)
target_link_libraries(test_safety PRIVATE apfsim_core apfsim_warnings)
set(safety_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_safety.py $<TARGET_FILE:test_safety>)

apfsim_checked_test(safety_unit EXPECT "^test_safety: [1-9][0-9]* passed, 0 failed$"
                    COMMAND $<TARGET_FILE:test_safety> selftest)
# 2000 QPs (2-D and 3-D, each also with its rows reversed) against quadprog and linprog
apfsim_checked_test(safety_qp EXPECT "^check_safety qp: [1-9][0-9]* passed, 0 failed$"
                    COMMAND ${safety_check} qp --instances 2000)
# 2000 barrier states against numpy and dh/dt by finite differences
apfsim_checked_test(safety_barrier EXPECT "^check_safety barrier: [1-9][0-9]* passed, 0 failed$"
                    COMMAND ${safety_check} barrier --instances 2000)
# closed loops in 2-D and 3-D: the certificate holds where the QPs were feasible
apfsim_checked_test(safety_loop EXPECT "^check_safety loop: [1-9][0-9]* passed, 0 failed$"
                    COMMAND ${safety_check} loop)
set_tests_properties(safety_unit safety_qp safety_barrier safety_loop PROPERTIES LABELS "safety;quick")
# under the sanitizers: the C checks, and the QPs, which run the solver through every path
# (infeasible, degenerate, 3-D planes); the barrier and loop parts repeat paths to check numbers
apfsim_sanitize(safety_unit safety_qp)

# the filter in runs (control.safety; integrate/safety_filter.c): check_filter.py's modes
# (its header) against numpy and quadprog, labelled "safety" and "filter"
set(safety_out ${APFSIM_TEST_OUT}/safety)
set(filter_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_filter.py ${MPIEXEC_EXECUTABLE}
    $<TARGET_FILE:apfsim>)
set(filter_on --set control.max_acceleration=4.0 --set control.safety.type="barrier" --set control.safety.range=2.0)
# the closed loop against numpy's RK4 with quadprog at every stage (the swap; with an obstacle and the workspace)
apfsim_checked_test(safety_filter_loop EXPECT "^check_filter loop: [1-9][0-9]* passed, 0 failed$" TIMEOUT 300
                    COMMAND ${filter_check} ${safety_out}/loop loop)
apfsim_checked_test(safety_filter_loop_obstacle EXPECT "^check_filter loop: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 300 COMMAND ${filter_check} ${safety_out}/loop_obstacle loop --obstacle)
apfsim_checked_test(safety_filter_swap EXPECT "^check_filter swap: [1-9][0-9]* passed, 0 failed$" TIMEOUT 300
                    COMMAND ${filter_check} ${safety_out}/swap swap)
apfsim_checked_test(safety_filter_triangles EXPECT "^check_filter triangles: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 300 COMMAND ${filter_check} ${safety_out}/triangles triangles)
apfsim_checked_test(safety_filter_restart EXPECT "^check_filter restart: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 300 COMMAND ${filter_check} ${safety_out}/restart restart)
apfsim_checked_test(safety_filter_sweep EXPECT "^check_filter sweep: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 300 COMMAND ${filter_check} ${safety_out}/sweep sweep)
apfsim_checked_test(safety_filter_infeasible EXPECT "^check_filter infeasible: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 300 COMMAND ${filter_check} ${safety_out}/infeasible infeasible)
# the same files on 1 to 4 ranks: the swap whole (allgather, neighbor: no edges, only the
# filter's ghosts), the contracting 12 x 12 grid spread (neighbor) and whole (allgather)
foreach(exchange allgather neighbor)
  apfsim_checked_test(safety_filter_ranks_swap_${exchange} EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
    TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_swap_${exchange} ranks
    ${PROJECT_SOURCE_DIR}/configs/safety/antipodal_swap.cfg 1 2 3 4 ${filter_on}
    --set simulation.exchange="${exchange}" --set simulation.t_end=3.0 --set simulation.steps=600)
endforeach()
# ARKode's explicit RK4 table: the filter in its right-hand side, the same files on 1 and 2 ranks
apfsim_checked_test(safety_filter_ranks_arkode EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_arkode ranks
  ${PROJECT_SOURCE_DIR}/configs/safety/two_triangles.cfg 1 2 --set simulation.integrator="arkode"
  --set simulation.contact="count")
set(grid_filter --set control.max_acceleration=1.0 --set control.safety.type="barrier" --set control.safety.range=1.2)
apfsim_checked_test(safety_filter_ranks_grid_spread EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_grid_spread ranks
  ${PROJECT_SOURCE_DIR}/tests/contact/grid_contract.cfg 1 2 3 4 ${grid_filter})
apfsim_checked_test(safety_filter_ranks_grid_whole EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_grid_whole ranks
  ${PROJECT_SOURCE_DIR}/tests/contact/grid_contract.cfg 1 2 3 4 ${grid_filter} --set simulation.exchange="allgather")
# the same grid packed (spacing 0.7 for D_s = 0.6: pair rows bind at most stages, some
# infeasible): a pair's row shared by its two owned robots (safety_filter.c, "Shared pairs")
# must be the bits each makes alone, since the partition decides which pairs are shared
# (the rows of a ghost pair are made on both ranks); a row taken off by one ulp fails it
apfsim_checked_test(safety_filter_ranks_grid_packed EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_grid_packed ranks
  ${PROJECT_SOURCE_DIR}/tests/contact/grid_contract.cfg 1 2 3 4 ${grid_filter} --set robots.spacing=0.7
  --set simulation.exchange="allgather")
# the deadlock rule (control.safety.deadlock = "right_hand"; docs/model.md, "Deadlocks"): the
# closed loop against numpy's own turn, the swaps it resolves (4 to 16 robots, two rows
# head-on: separation >= D_s - 1e-9, every goal within 0.05), the same files on 1 to 4 ranks
# (neighbor exchange), under ARKode's explicit table on 1 and 2, and a spread grid on 1 to 4
apfsim_checked_test(safety_filter_loop_deadlock EXPECT "^check_filter loop: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 300 COMMAND ${filter_check} ${safety_out}/loop_deadlock loop --deadlock)
apfsim_checked_test(safety_filter_deadlock EXPECT "^check_filter deadlock: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 300 COMMAND ${filter_check} ${safety_out}/deadlock deadlock)
apfsim_checked_test(safety_filter_ranks_deadlock EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_deadlock ranks
  ${PROJECT_SOURCE_DIR}/configs/safety/antipodal_swap_filter.cfg 1 2 3 4 --set simulation.exchange="neighbor"
  --set simulation.t_end=4.0 --set simulation.steps=800)
apfsim_checked_test(safety_filter_ranks_deadlock_arkode EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_deadlock_arkode ranks
  ${PROJECT_SOURCE_DIR}/configs/safety/antipodal_swap_filter.cfg 1 2 --set simulation.integrator="arkode"
  --set simulation.t_end=4.0)
# the rule on the contracting 12 x 12 grid, spread (neighbor exchange): the filter's ghosts turn it too
apfsim_checked_test(safety_filter_ranks_deadlock_grid_spread EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_deadlock_grid_spread ranks
  ${PROJECT_SOURCE_DIR}/tests/contact/grid_contract.cfg 1 2 3 4 ${grid_filter} --set control.safety.deadlock="right_hand")
set_tests_properties(safety_filter_loop safety_filter_loop_obstacle safety_filter_swap safety_filter_triangles
  safety_filter_restart safety_filter_sweep safety_filter_infeasible safety_filter_ranks_swap_allgather safety_filter_ranks_swap_neighbor
  safety_filter_ranks_grid_spread safety_filter_ranks_grid_whole safety_filter_ranks_grid_packed safety_filter_ranks_arkode
  safety_filter_loop_deadlock safety_filter_deadlock safety_filter_ranks_deadlock safety_filter_ranks_deadlock_arkode
  safety_filter_ranks_deadlock_grid_spread PROPERTIES LABELS "safety;filter")

# bad input (issue 23 item 8): every problem of bad_filter.cfg at once, with file, line and
# key, before any step (no Robot file), on 3 ranks; every rank exits 1 by itself, one prints
set(bad_filter ${CMAKE_CURRENT_SOURCE_DIR}/bad_filter.cfg)
apfsim_run_test(safety_filter_bad 3 STATUS 1
  EXPECT "bad_filter.cfg:11: control.safety.gamma: expected a number > 0, got 0"
         "bad_filter.cfg:15: robots\\[2\\]\\.position: robots B and C overlap at the start"
         "bad_filter.cfg:8: control.safety.type: \"barrier\" needs the acceleration limit"
         "bad_filter.cfg:8: control.safety.type: the filter with the 2005 scheme's step coupling is not supported"
         "bad_filter.cfg:9: control.safety.distance: expected a safe distance D_s >= r_i \\+ r_j"
         "bad_filter.cfg:10: control.safety.range: expected a range >= the safe distance D_s = 0.25"
  REJECT "Robot|step 1"
  ARGS ${bad_filter} -o ${safety_out}/bad)
apfsim_rank_test(safety_filter_bad_ranks 3 "control.safety.range: expected a range"
  ARGS ${bad_filter} -o ${safety_out}/bad_ranks)
# alpha <= 0, and ARKode's IMEX split, each with the key's line
apfsim_run_test(safety_filter_bad_alpha 2 STATUS 1
  EXPECT "control.max_acceleration: expected a number > 0 or \"none\", got 0"
  ARGS ${PROJECT_SOURCE_DIR}/configs/safety/two_triangles.cfg --set control.max_acceleration=0.0
       -o ${safety_out}/bad_alpha)
apfsim_run_test(safety_filter_bad_imex 2 STATUS 1
  EXPECT "two_triangles.cfg:23: control.safety.type: the filter acts on u_i - f_i together, which ARKode's IMEX"
  ARGS ${PROJECT_SOURCE_DIR}/configs/safety/two_triangles.cfg --set simulation.integrator="arkode"
       --set arkode.imex=true -o ${safety_out}/bad_imex)
# a spread grid whose spacing puts bodies over each other: refused by the configuration check
# (file, line, key robots.spacing) with the positions the setup would make, on 3 ranks
apfsim_run_test(safety_filter_bad_spread_overlap 3 STATUS 1
  EXPECT "grid_contract.cfg:[0-9]+: robots.spacing: robots r0 and r1 overlap at the start: positions \\(-2\\.844931814, -4\\.481772276\\)"
  ARGS ${PROJECT_SOURCE_DIR}/tests/contact/grid_contract.cfg --set robots.spacing=0.5 --set start.rotation=0.5
       --set "start.offset=[1.0, 2.0]" --set control.max_acceleration=1.0 --set control.safety.type="barrier"
       --set control.safety.range=1.2 -o ${safety_out}/bad_spread_overlap)
# the deadlock rule's keys: a turn beyond 1.5 rad and the rule without the filter, both at
# once with their lines, on 3 ranks; an unknown rule
apfsim_run_test(safety_filter_bad_deadlock 3 STATUS 1
  EXPECT "bad_deadlock.cfg:9: control.safety.deflection: expected a number > 0 and <= 1.5, got 2"
         "bad_deadlock.cfg:8: control.safety.deadlock: \"right_hand\" turns the safety filter's nominal acceleration"
  REJECT "Robot|step 1"
  ARGS ${CMAKE_CURRENT_SOURCE_DIR}/bad_deadlock.cfg -o ${safety_out}/bad_deadlock)
apfsim_run_test(safety_filter_bad_deadlock_choice 2 STATUS 1
  EXPECT "bad_deadlock_choice.cfg:8: control.safety.deadlock: expected one of \"none\", \"right_hand\", got \"left\""
         "bad_deadlock_choice.cfg:9: control.safety.deflection: expected a number > 0 and <= 1.5, got 0"
  REJECT "Robot|step 1"
  ARGS ${CMAKE_CURRENT_SOURCE_DIR}/bad_deadlock_choice.cfg -o ${safety_out}/bad_deadlock_choice)
set_tests_properties(safety_filter_bad safety_filter_bad_ranks safety_filter_bad_alpha safety_filter_bad_imex
  safety_filter_bad_spread_overlap safety_filter_bad_deadlock safety_filter_bad_deadlock_choice
  PROPERTIES LABELS "safety;filter;quick")
# the shipped 10^4-robot spread swarm with the filter (configs/safety/swarm_obstacles_filter.cfg):
# no contact where the same file without the filter counts about 2 * 10^4
apfsim_run_test(safety_filter_swarm_obstacles 2 TIMEOUT 400
  EXPECT "robot contact +count: 0 contacts, min separation 0\\.0" "safety filter +barrier"
  ARGS ${PROJECT_SOURCE_DIR}/configs/safety/swarm_obstacles_filter.cfg -o ${safety_out}/swarm_obstacles_filter)
set_tests_properties(safety_filter_swarm_obstacles PROPERTIES LABELS "safety;filter")
# the filter's lists, halo and duty under ASan and UBSan too (the asan preset's label; a robot
# with no candidate once passed a null array to qsort)
apfsim_sanitize(safety_filter_loop_obstacle safety_filter_restart safety_filter_ranks_grid_spread
                safety_filter_infeasible safety_filter_bad)
# the deadlock rule's turn on 1 to 4 ranks, and its keys' refusals
apfsim_sanitize(safety_filter_ranks_deadlock safety_filter_bad_deadlock safety_filter_bad_deadlock_choice)
