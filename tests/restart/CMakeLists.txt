# Clean stops, checkpoints and restarts (issue 9), each scenario of restart_check.py run
# from outside: signals to a rank and to mpirun, SIGKILL of a rank, restarts on another
# rank count compared byte for byte with the uninterrupted run (text, diagnostics.dat,
# trajectory.h5 and its XDMF, run.cfg), bad checkpoints refused.
# apfsim with a duty that waits at step APFSIM_WAIT_AT_STEP for a signal (apfsim_wait.c):
# the scenarios signal or kill a run that cannot have finished first.
add_executable(apfsim_wait apfsim_wait.c)
target_link_libraries(apfsim_wait PRIVATE apfsim_core apfsim_warnings)
set(check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/restart_check.py)
set(launch --apfsim $<TARGET_FILE:apfsim> --rank-record ${APFSIM_TESTS_DIR}/rank_record.sh
           --mpirun "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG}")
set(long --set simulation.steps=240000 --set simulation.output_every=20)

function(restart_test name expect)
  # the longest, restart_sigint_mpirun_hdf5, took 424 s under the sanitizers in CI
  apfsim_checked_test(${name} EXPECT ${expect} TIMEOUT 900
                      COMMAND ${check} ${ARGN} ${launch} --out ${APFSIM_TEST_OUT}/${name})
  set_tests_properties(${name} PROPERTIES LABELS restart)
endfunction()

restart_test(restart_sigint_rank_stage_text "restart_check signal: ok: SIGINT to rank on 3 ranks"
             signal --ranks 3 --restart-ranks 2 --signal INT --to rank ${long})
if(NOT APFSIM_SANITIZE) # under the sanitizers (3-5x slower) the other four cover the code paths
restart_test(restart_sigterm_rank_step_text "restart_check signal: ok: SIGTERM to rank on 2 ranks"
             signal --ranks 2 --restart-ranks 3 --signal TERM --to rank --set simulation.coupling=step
             --set simulation.steps=1000000 --set simulation.output_every=50) # one exchange a step: fast
restart_test(restart_sigint_mpirun_text "restart_check signal: ok: SIGINT to mpirun on 3 ranks"
             signal --ranks 3 --restart-ranks 3 --signal INT --to mpirun ${long})
endif()
restart_test(restart_sigint_mpirun_hdf5 "restart_check signal: ok: SIGINT to mpirun on 2 ranks"
             signal --ranks 2 --restart-ranks 3 --signal INT --to mpirun --set simulation.steps=1200000
             --set simulation.output_every=600 --set simulation.output_format=hdf5)
# (the signal comes 1 s after trajectory.h5 appears and mpirun passes it on 5 s later, when
# the run must still be going: 1200000 steps take about 11 s here in the release build)
if(NOT APFSIM_SANITIZE)
restart_test(restart_sigterm_rank_arkode_fixed "restart_check signal: ok: SIGTERM to rank on 3 ranks"
             signal --ranks 3 --restart-ranks 1 --signal TERM --to rank --set simulation.integrator=arkode
             --set arkode.method=ARKODE_DORMAND_PRINCE_7_4_5 --set simulation.steps=100000
             --set simulation.output_every=20)
endif()
restart_test(restart_sigkill_rank "restart_check kill: ok: SIGKILL of one rank of 3"
             kill --ranks 3 --restart-ranks 2 ${long} --set simulation.checkpoint_every=6000)
restart_test(restart_sigkill_rank_hdf5 "restart_check kill: ok: SIGKILL of one rank of 3"
             kill --ranks 3 --restart-ranks 2 --set simulation.steps=600000 --set simulation.output_every=300
             --set simulation.output_format=hdf5 --set simulation.checkpoint_every=30000)
if(NOT APFSIM_SANITIZE)
restart_test(restart_sigterm_rank_hdf5_checkpoints "restart_check signal: ok: SIGTERM to rank on 3 ranks"
             signal --ranks 3 --restart-ranks 1 --signal TERM --to rank --set simulation.steps=600000
             --set simulation.output_every=100 --set simulation.output_format=hdf5
             --set simulation.checkpoint_every=20000)
endif()
restart_test(restart_second_signal "restart_check second: ok: the second SIGINT ended the stop"
             second --set simulation.steps=100000000 --set simulation.output_every=2000
             --shim $<TARGET_FILE:apfsim_shim>) # 1 rank: about 10 minutes uninterrupted
restart_test(restart_refused "restart_check refuse: ok: 5 bad restarts refused"
             refuse --ranks 3 --set simulation.steps=2000 --set simulation.checkpoint_every=500)
