# The MPICH build's files are the Open MPI build's, byte for byte (issue 15), labelled
# "neighbor" so that the mpich test preset runs them. Defined in MPICH builds only: each test
# runs one case with this build's apfsim under MPICH's launcher and with the release preset's
# apfsim (built against Open MPI; scripts/test.sh builds release first) under Open MPI's
# mpiexec, then compares every data file (same_as_openmpi.py). Included from
# tests/CMakeLists.txt, whose APFSIM_* variables and apfsim_checked_test it uses.
apfsim_private_sessions() # an Open MPI session directory for each test (tests/CMakeLists.txt)
set(APFSIM_OPENMPI_APFSIM ${PROJECT_SOURCE_DIR}/build/release/apfsim CACHE FILEPATH
    "apfsim built against Open MPI, for the MPICH build's byte-identity tests")
find_program(APFSIM_OPENMPI_MPIEXEC NAMES mpiexec.openmpi DOC "Open MPI's launcher")
if(NOT APFSIM_OPENMPI_MPIEXEC)
  message(STATUS "tests/mpich: no mpiexec.openmpi, the MPICH = Open MPI tests are not defined")
  return()
endif()
set(same ${CMAKE_CURRENT_SOURCE_DIR}/same_as_openmpi.py)

# mpich_same(NAME RANKS ARGS...): apfsim ARGS on RANKS ranks with both MPIs, identical files
function(mpich_same name ranks)
  apfsim_checked_test(mpich_same_${name} EXPECT "same_as_openmpi: [1-9][0-9]* files identical"
                      COMMAND ${APFSIM_VENV_PYTHON} ${same}
                              --mpich "${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG}" $<TARGET_FILE:apfsim>
                              --openmpi "${APFSIM_OPENMPI_MPIEXEC} -n" ${APFSIM_OPENMPI_APFSIM}
                              --ranks ${ranks} --out ${APFSIM_TEST_OUT}/mpich/${name} -- ${ARGN})
  set_tests_properties(mpich_same_${name} PROPERTIES LABELS neighbor)
endfunction()

# case 2 (3 robots, navigation function), text output with diagnostics.dat
mpich_same(case2 2 configs/case2_navigation.cfg --set simulation.t_end=1.0 --set simulation.steps=2000)
# the neighbor tests' 12 x 17 grid, both exchanges
foreach(exchange neighbor allgather)
  mpich_same(grid_${exchange} 2 ${PROJECT_BINARY_DIR}/tests/neighbor/configs/grid.cfg
             --set simulation.exchange="${exchange}")
  set_tests_properties(mpich_same_grid_${exchange} PROPERTIES FIXTURES_REQUIRED neighbor_configs)
endforeach()
# a generated 40 x 50 grid with radius edges into trajectory.h5 (parallel HDF5 on each MPI's MPI-IO)
mpich_same(grid_hdf5 2 configs/swarm_grid_1000.cfg --set robots.rows=40 --set robots.cols=50
           --set simulation.steps=20 --set simulation.output_format="hdf5")
# ARKode on its serial vector, reduced through exchange.c (any MPI): fixed-step Dormand-Prince
# (first same as last), adaptive (error tests on the global norms), IMEX fixed and adaptive
# (Newton, GMRES's fused dot products). Each MPI_Allreduce sums in its MPI's order, which
# MPICH and Open MPI share here on 2 and 3 ranks (measured; on 2 the sum commutes anyway).
# Short: MPICH's ranks poll, and adaptive IMEX to t = 0.5 on 3 ranks took 98 s.
set(arkode --set simulation.integrator=arkode)
mpich_same(arkode_fixed 3 configs/case2_navigation.cfg ${arkode} --set arkode.method=ARKODE_DORMAND_PRINCE_7_4_5
           --set simulation.t_end=0.5 --set simulation.steps=1000)
mpich_same(arkode_adaptive 3 configs/case2_arkode.cfg --set simulation.t_end=0.5)
mpich_same(arkode_imex 3 configs/stiff_imex.cfg --set simulation.t_end=0.5)
mpich_same(arkode_imex_adaptive 2 configs/stiff_imex.cfg --set simulation.t_end=0.1 --set arkode.adaptive=true)
