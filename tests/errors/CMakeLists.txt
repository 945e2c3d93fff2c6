# Write errors and the overwrite rule (issue 9, "No lost results"; docs/output.md).
#
# Each write-error test runs apfsim through tests/errors/check_errors.py (under
# tests/run_check.py), every rank through tests/rank_record.sh, and checks: status 1 on
# every rank by itself (no hang), exactly one "apfsim: error:" line naming the file and
# the OS error, only complete rows in every data file left, no zero-length file. The
# errors come from: the file size limit (ulimit -f with SIGXFSZ ignored, per rank: on
# mpirun itself it breaks Open MPI's shared memory), an LD_PRELOAD shim (shim.c: a disk
# that fills up, a directory that vanishes) and a 64 KiB tmpfs (root and mount rights
# needed; skipped otherwise). Ranks talk over TCP here (btl self,tcp): Open MPI's shared
# memory segments are files, which the file size limit would cut too.
# Expected from the parent: the apfsim_* functions, APFSIM_TEST_OUT, APFSIM_VENV_PYTHON.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)

add_library(apfsim_shim SHARED shim.c)
target_link_libraries(apfsim_shim PRIVATE apfsim_warnings ${CMAKE_DL_LIBS})
# the sanitizers' runtime wants to come first; the shim is preloaded before it
set(shim_env LD_PRELOAD=$<TARGET_FILE:apfsim_shim>)
if(APFSIM_SANITIZE)
  list(APPEND shim_env
       ASAN_OPTIONS=exitcode=86:detect_leaks=1:abort_on_error=0:verify_asan_link_order=0)
endif()

set(errors_out ${APFSIM_TEST_OUT}/errors)
set(case2 configs/case2_navigation.cfg)
set(short --set simulation.t_end=1.0 --set simulation.steps=2000)
set(errors_env "${APFSIM_MPI_ENV};OMPI_MCA_orte_abort_on_non_zero_status=0;OMPI_MCA_btl=self,tcp")

# errors_test(NAME RANKS PATH REGEX REASON TEXT [MIN_ROWS FILE:N...] [WRAP ARG...] [TMPFS SIZE]
#             ARGS ...)
# WRAP: what runs each rank's rank_record.sh (a shell with a limit, env with the shim).
# TMPFS SIZE: the run's directory is a tmpfs of that size, mounted by check_errors.py (a
# real full disk); skipped, status 77, where it cannot be mounted, so not through
# run_check.py, which would count 77 as a failure: ctest checks check_errors.py's status,
# 0 only after every check held (no PASS_REGULAR_EXPRESSION, which would ignore it).
function(errors_test name ranks)
  cmake_parse_arguments(PARSE_ARGV 2 E "" "PATH;REASON;TMPFS" "MIN_ROWS;WRAP;ARGS")
  set(dir ${errors_out}/${name})
  set(records ${errors_out}/${name}_records)
  set(check ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_errors.py --dir ${dir} --records ${records}
            --ranks ${ranks})
  if(E_TMPFS)
    list(APPEND check --tmpfs ${E_TMPFS})
  endif()
  list(APPEND check --path "${dir}/${E_PATH}" --reason "${E_REASON}")
  foreach(spec IN LISTS E_MIN_ROWS)
    list(APPEND check --min-rows ${spec})
  endforeach()
  # (WRAP stays inline: a list built from it would split its shell command at the "\;")
  if(E_TMPFS)
    add_test(NAME ${name}
             COMMAND ${check} --timeout 90 -- ${APFSIM_MPIRUN} ${ranks} ${MPIEXEC_PREFLAGS} ${E_WRAP}
                     ${APFSIM_TESTS_DIR}/rank_record.sh ${records} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS}
                     -q ${E_ARGS} -o ${dir}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120
                         FAIL_REGULAR_EXPRESSION "check_errors: FAIL")
  else()
    apfsim_checked_test(${name} EXPECT "check_errors: ok" TIMEOUT 120
      COMMAND ${check} --timeout 90 -- ${APFSIM_MPIRUN} ${ranks} ${MPIEXEC_PREFLAGS} ${E_WRAP}
              ${APFSIM_TESTS_DIR}/rank_record.sh ${records} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS}
              -q ${E_ARGS} -o ${dir})
  endif()
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${errors_env}" LABELS errors)
endfunction()

# ---------------------------------------------------------------------------------------
# The file size limit: 16 KiB (bash counts 1024-byte blocks), or 200 KiB for rows kept
# ---------------------------------------------------------------------------------------
set(limit16 bash -c "trap '' XFSZ\; ulimit -f 16\; exec \"$@\"" sh)
set(limit200 bash -c "trap '' XFSZ\; ulimit -f 200\; exec \"$@\"" sh)
foreach(np 1 3)
  # text: the robot files' first block does not fit: cut back to the header
  errors_test(errors_ulimit_text_np${np} ${np} PATH "RobotA\\.dat: write failed" REASON "File too large"
              WRAP ${limit16} ARGS ${case2} ${short})
  # hdf5: the first block is refused before HDF5 writes it (no rank waits in a collective)
  errors_test(errors_ulimit_hdf5_np${np} ${np} PATH "trajectory\\.h5: writing rows 0 to [0-9]+ failed"
              REASON "File too large" WRAP ${limit16}
              ARGS ${case2} ${short} --set simulation.output_format=\"hdf5\")
endforeach()
# a 200 KiB limit: diagnostics.dat's second 512-row block (about 220 KB in all) fails first
# and is cut back; every rank stops at the next agreement, the rows before stay, whole
errors_test(errors_ulimit_rows_kept_np3 3 PATH "diagnostics\\.dat: write failed" REASON "File too large"
            MIN_ROWS RobotA.dat:1000 RobotB.dat:1000 RobotC.dat:1000 diagnostics.dat:500
            WRAP ${limit200} ARGS ${case2} --set simulation.t_end=2.0 --set simulation.steps=4000)

# ---------------------------------------------------------------------------------------
# The shim: a disk that fills (on rank 1 alone, or on all), a directory that vanishes
# ---------------------------------------------------------------------------------------
errors_test(errors_enospc_rank1_np3 3 PATH "RobotB\\.dat: write failed" REASON "No space left on device"
            # all stop after B's failure, which comes at the first flush past 100000 bytes (row
            # 1040 or later: A and C keep at least that); what B keeps is its rows up to its last
            # flush before it, a wall-clock matter (a flush a second): 0 to 1040 rows, complete
            MIN_ROWS RobotA.dat:500 RobotC.dat:500
            WRAP env ${shim_env} APFSIM_SHIM_DIR=${errors_out}/errors_enospc_rank1_np3 APFSIM_SHIM_RANK=1
                 APFSIM_SHIM_ENOSPC_AFTER=100000
            ARGS ${case2} ${short})
errors_test(errors_enospc_text_np1 1 PATH "RobotA\\.dat: write failed" REASON "No space left on device"
            WRAP env ${shim_env} APFSIM_SHIM_DIR=${errors_out}/errors_enospc_text_np1 APFSIM_SHIM_ENOSPC_AFTER=100000
            ARGS ${case2} ${short})
errors_test(errors_enospc_hdf5_np3 3 PATH "trajectory\\.h5: writing rows 0 to [0-9]+ failed"
            REASON "No space left on device"
            WRAP env ${shim_env} APFSIM_SHIM_DIR=${errors_out}/errors_enospc_hdf5_np3 APFSIM_SHIM_ENOSPC_AFTER=100000
            ARGS ${case2} ${short} --set simulation.output_format=\"hdf5\")
# rank 0 opens RobotA.dat and diagnostics.dat at the start (and robots.dat.tmp and
# edges.dat.tmp, as every rank does); its next open (RobotA.dat at the end) finds the
# directory gone
errors_test(errors_vanish_np1 1 PATH "RobotA\\.dat: cannot open for writing" REASON "No such file or directory"
            WRAP env ${shim_env} APFSIM_SHIM_DIR=${errors_out}/errors_vanish_np1 APFSIM_SHIM_VANISH_AFTER=6
            ARGS ${case2} ${short})
# rank 2 alone: its RobotC.dat header is written (after its opens of robots.dat.tmp and
# edges.dat.tmp, which every rank writes its share of), the directory is gone for its rows; the
# others keep their rows up to the step where every rank stopped: the first stop agreement
# after rank 2's first flush (a second of wall time or more: 500 to 800 rows measured on an
# idle machine, 64 on a loaded one). The first agreement comes after 64 steps (3 robots),
# so 64 rows is what any machine keeps, however slow.
errors_test(errors_vanish_rank2_np3 3 PATH "RobotC\\.dat: cannot open for writing" REASON "No such file or directory"
            MIN_ROWS RobotA.dat:64 RobotB.dat:64
            WRAP env ${shim_env} APFSIM_SHIM_DIR=${errors_out}/errors_vanish_rank2_np3 APFSIM_SHIM_RANK=2
                 APFSIM_SHIM_VANISH_AFTER=3
            ARGS ${case2} ${short})

# ---------------------------------------------------------------------------------------
# A real full disk: a 64 KiB tmpfs (errors_test's TMPFS: skipped where it cannot be mounted)
# ---------------------------------------------------------------------------------------
# Which file meets the full disk first depends on when each rank flushes (rank 0: RobotA.dat
# and diagnostics.dat, rank 1: RobotB.dat and RobotC.dat); the message names that one.
errors_test(errors_tmpfs_np2 2 PATH "(Robot[ABC]|diagnostics)\\.dat: write failed" REASON "No space left on device"
            TMPFS 64k
            ARGS ${case2} ${short})
# HDF5 filling the disk in mid-run: the first 4096-row block (1.1 MB) fits in 3 MiB beside
# diagnostics.dat, the second does not
errors_test(errors_tmpfs_hdf5_np3 3 PATH "trajectory\\.h5: writing rows 4096 to [0-9]+ failed"
            REASON "No space left on device" TMPFS 3m MIN_ROWS trajectory.h5:4096
            ARGS ${case2} --set simulation.steps=64000 --set simulation.output_format=\"hdf5\")

# ---------------------------------------------------------------------------------------
# The overwrite rule
# ---------------------------------------------------------------------------------------
apfsim_checked_test(errors_overwrite EXPECT "overwrite: [1-9][0-9]* checks, 0 failed" TIMEOUT 200
                    COMMAND ${APFSIM_VENV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/overwrite.py $<TARGET_FILE:apfsim>
                            ${APFSIM_MPIRUN} -- ${errors_out}/overwrite)
# refused on every rank, by one message (the directory named by the setting, not -o, so
# that the runner does not empty it)
set(refuse_dir ${errors_out}/overwrite_refused_run)
apfsim_mpi_test(errors_overwrite_refused_setup 1 -q ${case2} --set simulation.t_end=0.05 --set simulation.steps=100
                -o ${refuse_dir})
set_tests_properties(errors_overwrite_refused_setup PROPERTIES FIXTURES_SETUP errors_refused)
apfsim_rank_test(errors_overwrite_refused 3
                 "holds an earlier run \\(run\\.cfg, 3 Robot\\*\\.dat\\)\\x3b pass --overwrite to replace it, or choose another -o DIR"
                 ARGS -q ${case2} --set simulation.t_end=0.05 --set simulation.steps=100
                      --set simulation.output_dir=\"${refuse_dir}\")
set_tests_properties(errors_overwrite_refused PROPERTIES FIXTURES_REQUIRED errors_refused LABELS errors)
set_tests_properties(errors_overwrite errors_overwrite_refused_setup PROPERTIES LABELS errors)

# under the sanitizers: each source of write errors once (the file size limit on text, on
# HDF5 and in mid-run with rows kept; a full disk on one rank and on HDF5; a vanished
# directory) and the overwrite rule's refusal (overwrite.py's ten runs: release)
apfsim_sanitize(errors_ulimit_text_np1 errors_ulimit_hdf5_np3 errors_ulimit_rows_kept_np3 errors_enospc_rank1_np3
                errors_enospc_hdf5_np3 errors_vanish_np1 errors_overwrite_refused)
