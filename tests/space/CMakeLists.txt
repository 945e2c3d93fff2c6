# 3-D runs (issue 24 item 1; docs/model.md, "3-D"), labelled "space". check_space.py
# launches apfsim itself (1 to 4 ranks) and compares with numpy / scipy written from the
# formulas (its header says what each mode checks).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(space_out ${APFSIM_TEST_OUT}/space)
set(space_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space.py)
set(space_launch --apfsim $<TARGET_FILE:apfsim> --mpiexec ${MPIEXEC_EXECUTABLE} --np-flag=${MPIEXEC_NUMPROC_FLAG})
foreach(mode config model ranks restart hdf5 grid)
  apfsim_checked_test(space_${mode} EXPECT "^check_space ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${space_check} ${mode} ${space_launch} --out ${space_out}/${mode})
  set_tests_properties(space_${mode} PROPERTIES LABELS "space")
endforeach()
# 3-D layouts and edge generators against cKDTree and scipy.spatial.Delaunay (check_space_layouts.py)
set(space_layouts_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_layouts.py)
foreach(mode edges layouts refusals)
  apfsim_checked_test(space_layouts_${mode} EXPECT "^check_space_layouts ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${space_layouts_check} ${mode} ${space_launch} --out ${space_out}/layouts_${mode})
  set_tests_properties(space_layouts_${mode} PROPERTIES LABELS "space")
endforeach()

# a 2-D run lifted onto a tilted plane of R^3 gives the 2-D trajectories turned (issue 24's
# first check): both potentials, both laws, RK4 and ARKode; the 3-D run on 3 ranks
apfsim_checked_test(space_tilt EXPECT "^check_space_tilt: [1-9][0-9]* passed, 0 failed$"
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_tilt.py ${space_launch}
                            --out ${space_out}/tilt)
set_tests_properties(space_tilt PROPERTIES LABELS "space")

# the robot models, the actuator limit, IMEX, the step coupling and plugins in 3-D
# (check_space_models.py: its header says what each mode checks)
set(space_models_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_models.py)
foreach(mode single limit imex step plugin)
  apfsim_checked_test(space_models_${mode} EXPECT "^check_space_models ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${space_models_check} ${mode} ${space_launch} --out ${space_out}/models_${mode})
  set_tests_properties(space_models_${mode} PROPERTIES LABELS "space")
endforeach()

# Spread 3-D swarms (check_space_spread.py; its header says what each mode checks), and
# the 3-D Hilbert key against the script's own curve (hilbert_keys.c prints apfsim's).
add_executable(hilbert_keys hilbert_keys.c)
target_link_libraries(hilbert_keys PRIVATE apfsim_core)
set(spread_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_spread.py)
foreach(mode ranks restart hilbert bench)
  apfsim_checked_test(space_spread_${mode} EXPECT "^check_space_spread ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${spread_check} ${mode} ${space_launch} --hilbert-keys $<TARGET_FILE:hilbert_keys>
                              --out ${space_out}/spread_${mode})
  set_tests_properties(space_spread_${mode} PROPERTIES LABELS "space")
endforeach()

# Spread 3-D random (ball, box), polygon and file layouts and nearest edges, against
# cKDTree and the whole swarm (check_space_spread_layouts.py; its header says what each mode checks)
set(spread_layouts_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_spread_layouts.py)
foreach(mode ball tiles box polygon file nearest restart)
  apfsim_checked_test(space_spread_layouts_${mode}
                      EXPECT "^check_space_spread_layouts ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${spread_layouts_check} ${mode} ${space_launch} --out ${space_out}/spread_layouts_${mode})
  set_tests_properties(space_spread_layouts_${mode} PROPERTIES LABELS "space")
endforeach()

# the analyses in 3-D (rigidity, the stability advisor, the energy budget): check_space_analysis.py
set(space_analysis_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_analysis.py)
foreach(mode rigidity stability budget)
  apfsim_checked_test(space_analysis_${mode} EXPECT "^check_space_analysis ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${space_analysis_check} ${mode} ${space_launch} --out ${space_out}/analysis_${mode})
  set_tests_properties(space_analysis_${mode} PROPERTIES LABELS "space")
endforeach()

# bodies and robot-robot contact in 3-D (check_space_contact.py: its header says what each
# mode checks; contacts against scipy's cKDTree and closed forms)
set(space_contact_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_contact.py)
foreach(mode whole headon bodies spread restart refusals)
  apfsim_checked_test(space_contact_${mode} EXPECT "^check_space_contact ${mode}: [1-9][0-9]* passed, 0 failed$"
                      COMMAND ${space_contact_check} ${mode} ${space_launch} --out ${space_out}/contact_${mode})
  set_tests_properties(space_contact_${mode} PROPERTIES LABELS "space;contact" TIMEOUT 600)
endforeach()

# the safety filter in 3-D (check_space_filter.py: its header says what each mode checks):
# 3-D QPs against scipy's SLSQP and the KKT conditions, the closed loop against numpy's RK4
# with quadprog, head-on swaps and an obstacle sphere, the same files on 1 to 4 ranks, a
# restart on another rank count, ARKode and the energy budget, bodies with the contact search
set(space_filter_check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_space_filter.py)
apfsim_checked_test(space_filter_qp EXPECT "^check_space_filter qp: [1-9][0-9]* passed, 0 failed$"
                    COMMAND ${space_filter_check} qp --test-safety $<TARGET_FILE:test_safety>)
foreach(mode loop headon obstacle ranks restart arkode bodies tetrahedra deadlock)
  apfsim_checked_test(space_filter_${mode} EXPECT "^check_space_filter ${mode}: [1-9][0-9]* passed, 0 failed$"
                      TIMEOUT 400 COMMAND ${space_filter_check} ${mode} ${space_launch} --out ${space_out}/filter_${mode})
endforeach()
apfsim_checked_test(space_filter_loop_obstacle EXPECT "^check_space_filter loop: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 400 COMMAND ${space_filter_check} loop --obstacle ${space_launch}
                            --out ${space_out}/filter_loop_obstacle)
apfsim_checked_test(space_filter_loop_deadlock EXPECT "^check_space_filter loop: [1-9][0-9]* passed, 0 failed$"
                    TIMEOUT 400 COMMAND ${space_filter_check} loop --deadlock ${space_launch}
                            --out ${space_out}/filter_loop_deadlock)
set_tests_properties(space_filter_qp space_filter_loop space_filter_loop_obstacle space_filter_headon
                     space_filter_obstacle space_filter_ranks space_filter_restart space_filter_arkode
                     space_filter_bodies space_filter_tetrahedra space_filter_deadlock space_filter_loop_deadlock
                     PROPERTIES LABELS "space;safety")
