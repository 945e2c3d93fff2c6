# Per-robot goals and actuator limits (issue 23 items 2 and 4; docs/model.md, "Per-robot
# goals" and "Actuator limits"), all labelled "goals". Included from tests/CMakeLists.txt,
# whose APFSIM_VENV_PYTHON, APFSIM_TEST_OUT and apfsim_checked_test (exact exit status and
# the tally line) it uses. check_goals.py launches apfsim itself (on 1 to 3 ranks) and
# compares with scipy (its header says what each mode checks).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(goals_out ${APFSIM_TEST_OUT}/goals)
set(goals_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_goals.py)
set(goals_launch --apfsim $<TARGET_FILE:apfsim> --mpiexec ${MPIEXEC_EXECUTABLE} --np-flag=${MPIEXEC_NUMPROC_FLAG})

# the limited single robot against solve_ivp (RK4 and ARKode), the count on 1-3 ranks, a
# limit that never binds against none
apfsim_checked_test(goals_limit EXPECT "^check_goals limit: [1-9][0-9]* passed, 0 failed$"
                    COMMAND ${goals_check} limit ${goals_launch} --out ${goals_out}/limit)
# per-robot goals: the antipodal swap and a spread polygon with target_offset against
# solve_ivp on 1-3 ranks, the navigation function's own goal, the metrics, a restart
apfsim_checked_test(goals_goals EXPECT "^check_goals goals: [1-9][0-9]* passed, 0 failed$"
                    COMMAND ${goals_check} goals ${goals_launch} --out ${goals_out}/goals)
# alpha <= 0, a word, the step coupling, ARKode IMEX; target_offset with start.rotation, a
# goal outside the workspace: refused with file, line and key
apfsim_checked_test(goals_limit_bad EXPECT "^check_goals bad: [1-9][0-9]* passed, 0 failed$"
                    COMMAND ${goals_check} bad ${goals_launch} --out ${goals_out}/bad)
set_tests_properties(goals_limit goals_goals goals_limit_bad PROPERTIES LABELS "goals")
