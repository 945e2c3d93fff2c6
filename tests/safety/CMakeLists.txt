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
set(grid_filter --set control.max_acceleration=1.0 --set control.safety.type="barrier" --set control.safety.range=1.2)
apfsim_checked_test(safety_filter_ranks_grid_spread EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_grid_spread ranks
  ${PROJECT_SOURCE_DIR}/tests/contact/grid_contract.cfg 1 2 3 4 ${grid_filter})
apfsim_checked_test(safety_filter_ranks_grid_whole EXPECT "^check_filter ranks: [1-9][0-9]* passed, 0 failed$"
  TIMEOUT 400 COMMAND ${filter_check} ${safety_out}/ranks_grid_whole ranks
  ${PROJECT_SOURCE_DIR}/tests/contact/grid_contract.cfg 1 2 3 4 ${grid_filter} --set simulation.exchange="allgather")
set_tests_properties(safety_filter_loop safety_filter_loop_obstacle safety_filter_swap safety_filter_triangles
  safety_filter_infeasible safety_filter_ranks_swap_allgather safety_filter_ranks_swap_neighbor
  safety_filter_ranks_grid_spread safety_filter_ranks_grid_whole PROPERTIES LABELS "safety;filter")
