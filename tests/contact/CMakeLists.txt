# Robot-robot contact (issue 23 items 1, 3: body_radius, simulation.contact; run/duty_contact.c,
# parallel/contact_halo.c), label contact. check_contact.py holds the runs against numpy's
# brute force over all pairs of the Robot*.dat positions (its header): the count of entries
# into contact and the smallest separation, the stopping pair and step, and the same files
# on 1 to 4 ranks, whole (allgather and neighbor) and spread.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(contact_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(contact_out ${APFSIM_TEST_OUT}/contact)
set(contact_check ${APFSIM_VENV_PYTHON} ${contact_dir}/check_contact.py ${MPIEXEC_EXECUTABLE} $<TARGET_FILE:apfsim>
    ${contact_out})

# whole: a list of 6 robots crossing, allgather (auto) and neighbor (no edges: only the contact ghosts)
foreach(exchange allgather neighbor)
  apfsim_checked_test(contact_crossing_${exchange} EXPECT "check_contact: 0 failed" TIMEOUT 400
    COMMAND ${contact_check} reference ${contact_dir}/crossing.cfg 1 2 3 4 --set simulation.exchange="${exchange}")
  apfsim_checked_test(contact_crossing_${exchange}_stop EXPECT "check_contact: 0 failed" TIMEOUT 400
    COMMAND ${contact_check} stop ${contact_dir}/crossing.cfg 1 2 3 4 --set simulation.exchange="${exchange}")
  set_tests_properties(contact_crossing_${exchange}_stop PROPERTIES DEPENDS contact_crossing_${exchange})
endforeach()
# spread: a contracting 12 x 12 grid with the neighbor exchange; the same grid whole (allgather)
apfsim_checked_test(contact_grid_spread EXPECT "check_contact: 0 failed" TIMEOUT 400
  COMMAND ${contact_check} reference ${contact_dir}/grid_contract.cfg 1 2 3 4)
apfsim_checked_test(contact_grid_spread_stop EXPECT "check_contact: 0 failed" TIMEOUT 400
  COMMAND ${contact_check} stop ${contact_dir}/grid_contract.cfg 1 2 3 4)
set_tests_properties(contact_grid_spread_stop PROPERTIES DEPENDS contact_grid_spread)
# a pair that comes into contact between two builds of the candidate list (a skin of 1.5:
# rare builds; headon.cfg): numpy's count and first contact, whole, on 1 and 2 ranks
apfsim_checked_test(contact_headon EXPECT "check_contact: 0 failed" TIMEOUT 400
  COMMAND ${contact_check} reference ${contact_dir}/headon.cfg 1 2)
apfsim_checked_test(contact_headon_stop EXPECT "check_contact: 0 failed" TIMEOUT 400
  COMMAND ${contact_check} stop ${contact_dir}/headon.cfg 1 2)
set_tests_properties(contact_headon_stop PROPERTIES DEPENDS contact_headon)
set_tests_properties(contact_headon contact_headon_stop PROPERTIES LABELS contact)
apfsim_checked_test(contact_grid_whole EXPECT "check_contact: 0 failed" TIMEOUT 400
  COMMAND ${contact_check} reference ${contact_dir}/grid_contract.cfg 1 3 --set simulation.exchange="allgather")

# the shipped safety configs (configs/safety, issue 23 item 7), shortened: the two triangles
# meet (numpy's brute force finds the contacts summary.json counts, on 1 and 2 ranks) and,
# with contact "stop", the run ends with robot_collision at numpy's first contact; the 10^4
# spread swarm runs its default on 2 ranks and counts contacts
set(two_triangles_short --set simulation.contact="count" --set simulation.output_every=1
    --set simulation.t_end=3.0 --set simulation.steps=600
    --set control.safety.type="none" --set control.max_acceleration="none") # the file without its filter
apfsim_checked_test(contact_safety_two_triangles EXPECT "check_contact: 0 failed" TIMEOUT 400
  COMMAND ${contact_check} reference ${PROJECT_SOURCE_DIR}/configs/safety/two_triangles.cfg 1 2 ${two_triangles_short})
apfsim_checked_test(contact_safety_two_triangles_stop EXPECT "check_contact: 0 failed" TIMEOUT 400
  COMMAND ${contact_check} stop ${PROJECT_SOURCE_DIR}/configs/safety/two_triangles.cfg 1 2 ${two_triangles_short})
set_tests_properties(contact_safety_two_triangles_stop PROPERTIES DEPENDS contact_safety_two_triangles)
apfsim_run_test(contact_safety_swarm_obstacles 2 TIMEOUT 400
  EXPECT "robot contact +count: [1-9][0-9]* contacts, min separation -"
  ARGS ${PROJECT_SOURCE_DIR}/configs/safety/swarm_obstacles.cfg -o ${contact_out}/swarm_obstacles)
# the antipodal swap's bodies (radius 0.3) overlap at the centre: numpy's count and smallest
# separation are summary.json's (its paths are checked by tests/goals)
apfsim_checked_test(contact_safety_antipodal_swap EXPECT "check_contact: 0 failed" TIMEOUT 400
  COMMAND ${contact_check} reference ${PROJECT_SOURCE_DIR}/configs/safety/antipodal_swap.cfg 1 2
          --set simulation.output_every=1 --set simulation.t_end=3.0 --set simulation.steps=600)
set_tests_properties(contact_safety_two_triangles contact_safety_two_triangles_stop
  contact_safety_swarm_obstacles contact_safety_antipodal_swap PROPERTIES LABELS contact)

# bad input, refused before any step with file, line, key or with both robots named
apfsim_run_test(contact_negative_radius 2 STATUS 1
  EXPECT "negative_layout\\.cfg:6: robots\\.body_radius: expected a number >= 0"
  ARGS ${contact_dir}/negative_layout.cfg -o ${contact_out}/negative)
apfsim_run_test(contact_negative_radius_list 1 STATUS 1
  EXPECT "negative_list\\.cfg:8: robots\\[2\\]\\.body_radius: expected a number >= 0"
  ARGS ${contact_dir}/negative_list.cfg -o ${contact_out}/negative_list)
apfsim_run_test(contact_overlap_start_spread 3 STATUS 1
  EXPECT "robots r0 and r1 overlap at the start: positions \\(-5\\.5, -5\\.5\\) and \\(-5, -5\\.5\\)"
  REJECT "collided"
  ARGS --set robots.spacing=0.5 ${contact_dir}/grid_contract.cfg -o ${contact_out}/overlap_spread)
apfsim_run_test(contact_overlap_start_list 2 STATUS 1
  EXPECT "robots a0 and a1 overlap at the start"
  ARGS --set "robots[1].position=[-4.0, -0.6]" ${contact_dir}/crossing.cfg -o ${contact_out}/overlap_list)
apfsim_run_test(contact_no_reach 1 STATUS 1
  EXPECT "simulation\\.contact: \"count\" with every body_radius 0 needs simulation\\.contact_skin > 0"
  ARGS --set simulation.contact="count" ${PROJECT_SOURCE_DIR}/configs/case1_quadratic.cfg -o ${contact_out}/no_reach)
# a body against an obstacle: the body's radius counts (the point alone would pass)
apfsim_run_test(contact_body_obstacle 1 STATUS 1
  EXPECT "robot a's body hit obstacle 1 \\(center \\(-2, 0\\.65\\), radius 0\\.2\\) at t = 1\\.48 \\(step 148 of 400\\)"
  ARGS ${contact_dir}/body_obstacle.cfg -o ${contact_out}/body_obstacle)
apfsim_run_test(contact_point_passes 1 REJECT "hit obstacle"
  ARGS --set "robots[0].body_radius=0.0" ${contact_dir}/body_obstacle.cfg -o ${contact_out}/point_passes)

set_tests_properties(contact_crossing_allgather contact_crossing_allgather_stop contact_crossing_neighbor
  contact_crossing_neighbor_stop contact_grid_spread contact_grid_spread_stop contact_grid_whole
  contact_negative_radius contact_negative_radius_list contact_overlap_start_spread contact_overlap_start_list
  contact_no_reach contact_body_obstacle contact_point_passes PROPERTIES LABELS contact)

# sweep.csv's min_robot_separation (and robot_collision status with "stop") against standalone
# runs of each member (tests/sweep/sweep_check.py identity compares every figure)
set(contact_np1 ${APFSIM_MPIRUN} 1 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS})
foreach(mode count stop)
  apfsim_run_test(contact_sweep_${mode}_run 2 ARGS --overwrite --sweep ${contact_dir}/contact.sweep
    ${contact_dir}/crossing.cfg --set simulation.contact="${mode}" -o ${contact_out}/sweep_${mode})
  apfsim_checked_test(contact_sweep_${mode} EXPECT "sweep_check [a-z]+: [1-9][0-9]* passed, 0 failed"
    COMMAND ${APFSIM_VENV_PYTHON} ${PROJECT_SOURCE_DIR}/tests/sweep/sweep_check.py identity ${contact_out}/sweep_${mode}
            ${contact_out}/sweep_${mode}_standalone ${contact_dir}/crossing.cfg --set simulation.contact="${mode}"
            -- ${contact_np1})
  set_tests_properties(contact_sweep_${mode}_run PROPERTIES FIXTURES_SETUP contact_sweep_${mode} LABELS contact)
  set_tests_properties(contact_sweep_${mode} PROPERTIES FIXTURES_REQUIRED contact_sweep_${mode} LABELS contact)
endforeach()

# a restart carries the count and the smallest separation (checkpoint section "contact")
apfsim_checked_test(contact_restart EXPECT "check_contact: 0 failed" TIMEOUT 300
  COMMAND ${contact_check} restart ${contact_dir}/crossing.cfg 2 3)
set_tests_properties(contact_restart PROPERTIES LABELS contact)
# the halo, the lists and the duty under ASan and UBSan too (the asan preset's label)
apfsim_sanitize(contact_grid_spread contact_crossing_neighbor contact_overlap_start_spread contact_restart)
