# Clean stops, checkpoints and restarts (issue 9), each scenario of restart_check.py run
# from outside: signals to a rank and to mpirun, SIGKILL of a rank, a rank without mpirun,
# restarts on another rank count compared byte for byte with the uninterrupted run (text,
# diagnostics.dat, trajectory.h5 and its XDMF, run.cfg), bad checkpoints refused.
#
# The run that is interrupted is apfsim_wait's (apfsim with one more duty, apfsim_wait.c,
# never installed; APFSIM_WAIT_AT_STEP=N: it waits at step N, rows and periodic
# checkpoints written, until the signal; restart_check.py waits for its
# DIR/waiting_at_step, then signals): no scenario races the end of a run, so each is a few
# thousand steps (h = 0.0005 as in case 2, t_end shortened) and takes seconds. The
# uninterrupted run and the restart are apfsim's own. The waiting steps N fall between rows
# and between periodic checkpoints.
# restart_hilbert_3_to_2_and_4: a checkpoint written by 3 ranks of the Hilbert partition
# (each rank's share many pieces of the file) read back on 2 and on 4 ranks.
# Label restart; most also sanitize, each its own code path: step coupling and ARKode
# (their held forces and FSAL states), HDF5 stopped and killed, a signal to mpirun, to one
# rank without mpirun, SIGKILL, the second signal, the refusals, the printed restart
# command. In release only: the same stop to a rank (stage coupling, text) and to mpirun
# (text), and restart_sigterm_rank_hdf5_checkpoints, 6001 rows across trajectory.h5's
# first 4096-row block and diagnostics.dat's 512-row blocks. The HDF5 ones under the
# sanitizers keep 101 rows: the XDMF view costs about 40 ms a row there (an HDF5 virtual
# dataset per row and column, every allocation unwound in full for LeakSanitizer).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
add_executable(apfsim_wait apfsim_wait.c)
target_link_libraries(apfsim_wait PRIVATE apfsim_core apfsim_warnings)
set(check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/restart_check.py)
set(launch --apfsim $<TARGET_FILE:apfsim> --apfsim-wait $<TARGET_FILE:apfsim_wait>
           --rank-record ${APFSIM_TESTS_DIR}/rank_record.sh --mpirun "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG}")
set(short --set simulation.t_end=1.0 --set simulation.steps=2000)

function(restart_test name expect)
  apfsim_checked_test(${name} EXPECT ${expect} TIMEOUT 300
                      COMMAND ${check} ${ARGN} ${launch} --out ${APFSIM_TEST_OUT}/${name})
  set_tests_properties(${name} PROPERTIES LABELS "restart;sanitize")
endfunction()
# (the same, release only)
function(restart_release_test name)
  restart_test(${ARGV})
  set_tests_properties(${name} PROPERTIES LABELS restart)
endfunction()

restart_release_test(restart_sigint_rank_stage_text "restart_check signal: ok: SIGINT to rank on 3 ranks"
             signal --ranks 3 --restart-ranks 2 --signal INT --to rank --wait-at 1235 ${short}
             --set simulation.output_every=2)
# the step coupling's limit is h = 0.000333 for case 2: h = 0.00025 here
restart_test(restart_sigterm_rank_step_text "restart_check signal: ok: SIGTERM to rank on 2 ranks"
             signal --ranks 2 --restart-ranks 3 --signal TERM --to rank --wait-at 2503 --set simulation.coupling=step
             --set simulation.t_end=1.0 --set simulation.steps=4000 --set simulation.output_every=5)
restart_release_test(restart_sigint_mpirun_text "restart_check signal: ok: SIGINT to mpirun on 3 ranks"
             signal --ranks 3 --restart-ranks 3 --signal INT --to mpirun --wait-at 1111 ${short}
             --set simulation.output_every=2)
restart_test(restart_sigint_mpirun_hdf5 "restart_check signal: ok: SIGINT to mpirun on 2 ranks"
             signal --ranks 2 --restart-ranks 3 --signal INT --to mpirun --wait-at 1234 ${short}
             --set simulation.output_every=20 --set simulation.output_format=hdf5)
restart_test(restart_sigterm_rank_arkode_fixed "restart_check signal: ok: SIGTERM to rank on 3 ranks"
             signal --ranks 3 --restart-ranks 1 --signal TERM --to rank --wait-at 1357 ${short}
             --set simulation.integrator=arkode --set arkode.method=ARKODE_DORMAND_PRINCE_7_4_5)
# one rank, no mpirun (a singleton MPI start), stopped and restarted
restart_test(restart_sigint_direct "restart_check signal: ok: SIGINT to rank on 1 rank without mpirun"
             signal --launch direct --ranks 1 --restart-ranks 1 --signal INT --to rank --wait-at 777 ${short})
restart_test(restart_sigkill_rank "restart_check kill: ok: SIGKILL of one rank of 3"
             kill --ranks 3 --restart-ranks 2 --wait-at 1234 ${short} --set simulation.output_every=2
             --set simulation.checkpoint_every=500)
restart_test(restart_sigkill_rank_hdf5 "restart_check kill: ok: SIGKILL of one rank of 3"
             kill --ranks 3 --restart-ranks 2 --wait-at 1010 ${short} --set simulation.output_every=20
             --set simulation.output_format=hdf5 --set simulation.checkpoint_every=300)
# 6001 rows: the stop at step 4500 is past trajectory.h5's first 4096-row block, eight of
# diagnostics.dat's 512-row blocks and four periodic checkpoints
restart_release_test(restart_sigterm_rank_hdf5_checkpoints "restart_check signal: ok: SIGTERM to rank on 3 ranks"
             signal --ranks 3 --restart-ranks 1 --signal TERM --to rank --wait-at 4500 --set simulation.t_end=3.0
             --set simulation.steps=6000 --set simulation.output_format=hdf5 --set simulation.checkpoint_every=1000)
# Written on 3 ranks of the Hilbert partition (each rank's robots scattered over the
# global order: its checkpoint share is many pieces of the file), restarted from the same
# stopped directory on 2 and on 4 ranks: the 30 Robot files, robots.dat and edges.dat byte
# for byte the uninterrupted run's each time.
restart_test(restart_hilbert_3_to_2_and_4 "restart_check signal: ok: SIGTERM to rank on 3 ranks .*restarted on 2 and 4 ranks"
             signal --ranks 3 --restart-ranks 2,4 --signal TERM --to rank --wait-at 1235
             --config ${PROJECT_SOURCE_DIR}/configs/swarm_grid_1000.cfg --set robots.rows=6 --set robots.cols=5
             --set "robots.origin=[-2.0,-2.5]" --set simulation.exchange="neighbor" --set simulation.output_format="text"
             ${short} --set simulation.output_every=2 --set simulation.checkpoint_every=500)
restart_test(restart_second_signal "restart_check second: ok: the second SIGINT ended the stop"
             second --wait-at 1000 ${short} --shim $<TARGET_FILE:apfsim_shim>)
restart_test(restart_refused "restart_check refuse: ok: 8 bad restarts refused"
             refuse --ranks 3 --set simulation.steps=2000 --set simulation.checkpoint_every=500)

# The stop message's "continue with" command, run as printed (no CONFIG: the checkpoint's
# own configuration; the run was started with -o and --set), gives the uninterrupted files.
apfsim_checked_test(restart_continue_as_printed EXPECT "continue_as_printed: [1-9][0-9]* files compared, 0 failed"
                    TIMEOUT 300
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/continue_as_printed.py
                            $<TARGET_FILE:apfsim> $<TARGET_FILE:apfsim_wait> ${MPIEXEC_EXECUTABLE}
                            ${MPIEXEC_NUMPROC_FLAG} ${APFSIM_TEST_OUT}/restart_continue_as_printed)
set_tests_properties(restart_continue_as_printed PROPERTIES LABELS "restart;sanitize")
