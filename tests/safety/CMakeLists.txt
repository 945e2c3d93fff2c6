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
