# Tests of the partition, the neighbor exchange and the output at size (issue 8), all
# labelled "neighbor". Included from tests/CMakeLists.txt, whose APFSIM_MPI_ENV,
# APFSIM_MPIRUN, APFSIM_TEST_OUT, APFSIM_VENV_PYTHON, apfsim_mpi_test and
# apfsim_failure_test it uses. The configs are written at test time by make_grid.py
# (explicit robots and edges, positions from a fixed seed).
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(nb_out ${APFSIM_TEST_OUT}/neighbor)
set(nb_cfg ${CMAKE_CURRENT_BINARY_DIR}/configs)
set(make_grid ${CMAKE_CURRENT_SOURCE_DIR}/make_grid.py)
set(same_files ${PROJECT_SOURCE_DIR}/tests/same_files.py)
set(compare ${PROJECT_SOURCE_DIR}/tests/compare.py)
set(check_outputs ${CMAKE_CURRENT_SOURCE_DIR}/check_outputs.py)

add_executable(bench_grid bench_grid.c)
target_link_libraries(bench_grid PRIVATE apfsim_core apfsim_warnings)

# the configs: a 12 x 17 grid (radius-1.5 edges, quadratic, gradient law), a random
# swarm of 90 with three obstacles (navigation function, normalized law), 200 robots for
# the open-files test, a 4 x 6 grid for IMEX. Under the sanitizers, where these runs
# stand for their code paths only (their comparisons run in release), the grid, the swarm
# and the IMEX grid run a quarter of the steps at the same step size (0.005, 0.002, 0.01).
if(APFSIM_SANITIZE)
  set(nb_grid_length --steps 100 --t-end 0.5)
  set(nb_swarm_length --steps 375 --t-end 0.75)
  set(nb_grid24_length --steps 25 --t-end 0.25)
else()
  set(nb_grid_length --steps 400 --t-end 2)
  set(nb_swarm_length --steps 1500 --t-end 3)
  set(nb_grid24_length --steps 100 --t-end 1)
endif()
# MPICH's ranks poll (tests/mpich): the IMEX grid's GMRES, a reduction per Krylov vector,
# took 33 s and 92 s on 3 ranks at full length; the MPICH build runs a quarter of it too
if(APFSIM_MPI_VENDOR STREQUAL "MPICH")
  set(nb_grid24_length --steps 25 --t-end 0.25)
endif()
add_test(NAME neighbor_config_grid
         COMMAND ${APFSIM_VENV_PYTHON} ${make_grid} grid 12 17 ${nb_cfg}/grid.cfg ${nb_grid_length})
add_test(NAME neighbor_config_swarm
         COMMAND ${APFSIM_VENV_PYTHON} ${make_grid} swarm 90 ${nb_cfg}/swarm.cfg ${nb_swarm_length})
add_test(NAME neighbor_config_grid200
         COMMAND ${APFSIM_VENV_PYTHON} ${make_grid} grid 10 20 ${nb_cfg}/grid200.cfg --steps 50 --t-end 0.5)
add_test(NAME neighbor_config_grid24
         COMMAND ${APFSIM_VENV_PYTHON} ${make_grid} grid 4 6 ${nb_cfg}/grid24.cfg ${nb_grid24_length})
set_tests_properties(neighbor_config_grid neighbor_config_swarm neighbor_config_grid200 neighbor_config_grid24 PROPERTIES
                     FIXTURES_SETUP neighbor_configs LABELS neighbor)

# neighbor_runs(NAME CONFIG RUNS... [SETS KEY=VALUE...]): apfsim once per run, each run
# "EXCHANGE:RANKS", into ${nb_out}/NAME_EXCHANGE_npRANKS; fixture neighbor_NAME; the tests'
# names in neighbor_tests.
function(neighbor_runs name config)
  cmake_parse_arguments(PARSE_ARGV 2 R "" "" "RUNS;SETS")
  set(dirs)
  set(tests)
  set(sets)
  foreach(s IN LISTS R_SETS)
    list(APPEND sets --set ${s})
  endforeach()
  foreach(run IN LISTS R_RUNS)
    string(REPLACE ":" ";" parts ${run})
    list(GET parts 0 exchange)
    list(GET parts 1 np)
    set(dir ${nb_out}/${name}_${exchange}_np${np})
    apfsim_mpi_test(neighbor_${name}_${exchange}_np${np} ${np} -q ${config} --set simulation.exchange="${exchange}"
                    ${sets} -o ${dir})
    set_tests_properties(neighbor_${name}_${exchange}_np${np} PROPERTIES FIXTURES_SETUP neighbor_${name}
                         FIXTURES_REQUIRED neighbor_configs LABELS neighbor)
    list(APPEND dirs ${dir})
    list(APPEND tests neighbor_${name}_${exchange}_np${np})
  endforeach()
  set(neighbor_dirs ${dirs} PARENT_SCOPE)
  set(neighbor_tests ${tests} PARENT_SCOPE)
endfunction()

# neighbor_same(NAME DIRS...): the runs' Robot*.dat files are byte-identical.
function(neighbor_same name)
  add_test(NAME neighbor_${name}_identical COMMAND ${APFSIM_VENV_PYTHON} ${same_files} ${ARGN})
  set_tests_properties(neighbor_${name}_identical PROPERTIES FIXTURES_REQUIRED neighbor_${name} LABELS neighbor)
endfunction()

# ---------------------------------------------------------------------------------------
# Byte-identical files: neighbor on 1, 2, 3, 4 ranks = allgather on 1, 2, 3 ranks
# ---------------------------------------------------------------------------------------
neighbor_runs(grid ${nb_cfg}/grid.cfg RUNS neighbor:1 neighbor:2 neighbor:3 neighbor:4 allgather:1 allgather:2
              allgather:3 auto:4)
neighbor_same(grid ${neighbor_dirs})
neighbor_runs(swarm ${nb_cfg}/swarm.cfg RUNS neighbor:1 neighbor:2 neighbor:3 neighbor:4 allgather:1 allgather:3)
neighbor_same(swarm ${neighbor_dirs})
# the hand-written RK4's step coupling (the 2005 scheme) too
neighbor_runs(grid_step ${nb_cfg}/grid.cfg RUNS neighbor:1 neighbor:3 allgather:2 SETS simulation.coupling="step")
neighbor_same(grid_step ${neighbor_dirs})
# ARKode at fixed steps: its vector operations are per element, so bitwise too
neighbor_runs(arkode_fixed ${nb_cfg}/grid.cfg RUNS neighbor:1 neighbor:2 neighbor:3 neighbor:4 allgather:2
              SETS simulation.integrator="arkode" arkode.method="ARKODE_DORMAND_PRINCE_7_4_5")
neighbor_same(arkode_fixed ${neighbor_dirs})

# ---------------------------------------------------------------------------------------
# Open MPI's TCP transport (OMPI_MCA_btl=tcp,self), the path messages take between nodes:
# the same files as the shared-memory runs above
# ---------------------------------------------------------------------------------------
neighbor_runs(grid_tcp ${nb_cfg}/grid.cfg RUNS neighbor:3 allgather:3)
set(tcp_tests ${neighbor_tests})
# the 2-rank run says that its messages went over TCP (btl_base_verbose: the TCP
# transport's connect() to the other rank), so that shared memory cannot stand in unnoticed
apfsim_run_test(neighbor_grid_tcp_neighbor_np2 2 EXPECT "btl: ?tcp: attempting to connect\\(\\) to"
                ARGS -q ${nb_cfg}/grid.cfg --set simulation.exchange="neighbor" -o ${nb_out}/grid_tcp_neighbor_np2)
set_tests_properties(neighbor_grid_tcp_neighbor_np2 PROPERTIES FIXTURES_SETUP neighbor_grid_tcp
                     FIXTURES_REQUIRED neighbor_configs LABELS neighbor)
list(APPEND tcp_tests neighbor_grid_tcp_neighbor_np2)
neighbor_runs(swarm_tcp ${nb_cfg}/swarm.cfg RUNS neighbor:3)
list(APPEND tcp_tests ${neighbor_tests})
set_tests_properties(${tcp_tests} PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV};OMPI_MCA_btl=tcp,self")
set_tests_properties(neighbor_grid_tcp_neighbor_np2 PROPERTIES
                     ENVIRONMENT "${APFSIM_MPI_ENV};OMPI_MCA_btl=tcp,self;OMPI_MCA_btl_base_verbose=30")
foreach(name grid swarm)
  add_test(NAME neighbor_${name}_tcp_identical
           COMMAND ${APFSIM_VENV_PYTHON} ${same_files} ${nb_out}/${name}_neighbor_np1 ${nb_out}/${name}_tcp_neighbor_np3)
  set_tests_properties(neighbor_${name}_tcp_identical PROPERTIES FIXTURES_REQUIRED "neighbor_${name};neighbor_${name}_tcp"
                       LABELS neighbor)
  list(APPEND tcp_tests neighbor_${name}_tcp_identical)
endforeach()
add_test(NAME neighbor_grid_tcp_all_identical
         COMMAND ${APFSIM_VENV_PYTHON} ${same_files} ${nb_out}/grid_neighbor_np2 ${nb_out}/grid_tcp_neighbor_np2
                 ${nb_out}/grid_tcp_allgather_np3)
set_tests_properties(neighbor_grid_tcp_all_identical PROPERTIES FIXTURES_REQUIRED "neighbor_grid;neighbor_grid_tcp"
                     LABELS neighbor)
list(APPEND tcp_tests neighbor_grid_tcp_all_identical)
apfsim_needs(openmpi ${tcp_tests})

# ---------------------------------------------------------------------------------------
# Adaptive ARKode and IMEX: global norms (error tests, GMRES) sum in an order that
# depends on the partition, so neighbor and allgather agree to rounding, not bitwise
# ---------------------------------------------------------------------------------------
neighbor_runs(arkode_adaptive ${nb_cfg}/swarm.cfg RUNS neighbor:3 allgather:3
              SETS simulation.integrator="arkode" arkode.method="ARKODE_DORMAND_PRINCE_7_4_5" arkode.adaptive=true
                   arkode.rtol=1e-10 arkode.atol=1e-10 simulation.output_every=50)
add_test(NAME neighbor_arkode_adaptive_agree
         COMMAND ${APFSIM_VENV_PYTHON} ${compare} ${neighbor_dirs} --tol 1e-8)
set_tests_properties(neighbor_arkode_adaptive_agree PROPERTIES FIXTURES_REQUIRED neighbor_arkode_adaptive
                     LABELS neighbor)
# stiff springs on a 4 x 6 grid (k_s = 1e4 at h = 0.01, where explicit RK4 is unstable;
# unpreconditioned GMRES needs a small system)
neighbor_runs(imex ${nb_cfg}/grid24.cfg RUNS neighbor:3 allgather:3
              SETS simulation.integrator="arkode" arkode.method="ARKODE_ARK436L2SA_ERK_6_3_4" arkode.imex=true
                   formation.stiffness=1e4 arkode.rtol=1e-8 arkode.atol=1e-10)
add_test(NAME neighbor_imex_agree COMMAND ${APFSIM_VENV_PYTHON} ${compare} ${neighbor_dirs} --tol 1e-7)
set_tests_properties(neighbor_imex_agree PROPERTIES FIXTURES_REQUIRED neighbor_imex LABELS neighbor)

# ---------------------------------------------------------------------------------------
# Output at size
# ---------------------------------------------------------------------------------------
# output_format "none": run.cfg and the summary, no data files
set(none_dir ${nb_out}/output_none)
add_test(NAME neighbor_output_none_run
         COMMAND ${APFSIM_VENV_PYTHON} ${APFSIM_TESTS_DIR}/run_check.py --expect "output           none \\(simulation\\.output_format\\)" -- sh -c "rm -rf \"$0\" && shift && exec \"$@\"" ${none_dir} sh
                 ${APFSIM_MPIRUN} 2 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:apfsim> ${MPIEXEC_POSTFLAGS} ${nb_cfg}/grid.cfg
                 --set simulation.output_format="none" -o ${none_dir}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(neighbor_output_none_run PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 300
                     FIXTURES_REQUIRED neighbor_configs FIXTURES_SETUP neighbor_output_none LABELS neighbor)
add_test(NAME neighbor_output_none COMMAND ${APFSIM_VENV_PYTHON} ${check_outputs} none ${none_dir})
set_tests_properties(neighbor_output_none PROPERTIES FIXTURES_REQUIRED neighbor_output_none LABELS neighbor)

# more robots on one rank than open files allowed (ulimit -n 64, 200 robots): every file
# complete, and the same as a 2-rank run's
set(ulimit_dir ${nb_out}/ulimit)
add_test(NAME neighbor_ulimit_run
         COMMAND sh -c "ulimit -n 64 && exec \"$0\" \"$@\"" $<TARGET_FILE:apfsim> -q ${nb_cfg}/grid200.cfg --overwrite -o ${ulimit_dir}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(neighbor_ulimit_run PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 300
                     FIXTURES_REQUIRED neighbor_configs FIXTURES_SETUP neighbor_ulimit LABELS neighbor)
neighbor_runs(ulimit_reference ${nb_cfg}/grid200.cfg RUNS neighbor:2)
set_tests_properties(neighbor_ulimit_reference_neighbor_np2 PROPERTIES FIXTURES_SETUP neighbor_ulimit)
add_test(NAME neighbor_ulimit_rows COMMAND ${APFSIM_VENV_PYTHON} ${check_outputs} rows ${ulimit_dir} 200 51)
add_test(NAME neighbor_ulimit_identical COMMAND ${APFSIM_VENV_PYTHON} ${same_files} ${ulimit_dir} ${neighbor_dirs})
set_tests_properties(neighbor_ulimit_rows neighbor_ulimit_identical PROPERTIES FIXTURES_REQUIRED neighbor_ulimit
                     LABELS neighbor)

# ---------------------------------------------------------------------------------------
# Failures: with the neighbor exchange each rank checks its own robots, and all stop at
# the same step with the message of today (tests/CMakeLists.txt's run_collision)
# ---------------------------------------------------------------------------------------
apfsim_failure_test(neighbor_collision 2 "robot B hit obstacle 1 \\(center \\(0, 0\\), radius 1\\) at t = [0-9.]+"
                    STATUS 1 KEPT ${nb_out}/collision/RobotB.dat MIN_ROWS 10
                    ARGS tests/runs/collision.cfg --set simulation.exchange="neighbor" -o ${nb_out}/collision)
set_tests_properties(neighbor_collision PROPERTIES LABELS neighbor)
apfsim_failure_test(neighbor_unstable 3 "robot r[0-9]+: non-finite state .* the integration is unstable at h = 0\\.05"
                    STATUS 1 ARGS ${nb_cfg}/grid.cfg --set simulation.exchange="neighbor" --set formation.stiffness=1e4
                    --set simulation.t_end=2 --set simulation.steps=40 -o ${nb_out}/unstable)
set_tests_properties(neighbor_unstable PROPERTIES FIXTURES_REQUIRED neighbor_configs LABELS neighbor)

# the benchmark driver runs (a few steps of a 100 x 100 grid, both exchanges)
foreach(exchange neighbor allgather)
  add_test(NAME neighbor_bench_grid_${exchange}
           COMMAND ${APFSIM_VENV_PYTHON} ${APFSIM_TESTS_DIR}/run_check.py --expect "10000 robots on 2 ranks" --expect "exchange         ${exchange}"
                   -- ${APFSIM_MPIRUN} 2 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:bench_grid> ${MPIEXEC_POSTFLAGS} 100 100 3
                   simulation.exchange="${exchange}" simulation.output_dir="${nb_out}/bench_${exchange}"
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(neighbor_bench_grid_${exchange} PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 300
                       LABELS neighbor)
endforeach()
# the ghost plans of every rank for several rank counts, without running (bench_grid --plan)
add_test(NAME neighbor_bench_grid_plan
         COMMAND ${APFSIM_VENV_PYTHON} ${APFSIM_TESTS_DIR}/run_check.py --expect "\\| 2 \\| 600 \\| 30 / 30\\.0 / 30 \\| 1 \\| 3840 / 3840 \\| 76800 \\|"
                 -- $<TARGET_FILE:bench_grid> 30 40 --plan 2,3,4)
set_tests_properties(neighbor_bench_grid_plan PROPERTIES ENVIRONMENT "${APFSIM_MPI_ENV}" TIMEOUT 300 LABELS neighbor)

# under the sanitizers: the neighbor exchange once per integrator and coupling (on the
# grid: the quadratic potential, the gradient law), the many-robots-few-files run, both
# failures, the benchmark driver and the plans (allgather: the other folders' runs)
apfsim_sanitize(neighbor_grid_neighbor_np3 neighbor_grid_step_neighbor_np3
                neighbor_arkode_fixed_neighbor_np3 neighbor_arkode_adaptive_neighbor_np3 neighbor_imex_neighbor_np3
                neighbor_ulimit_run neighbor_collision neighbor_unstable neighbor_bench_grid_neighbor
                neighbor_bench_grid_plan)
