cmake_minimum_required(VERSION 3.20)
project(apfsim VERSION 0.1.0 DESCRIPTION "Distributed formation motion planning in potential fields"
        LANGUAGES C)

set(CMAKE_C_STANDARD 17)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(APFSIM_WERROR "Treat compiler warnings as errors" OFF)
option(APFSIM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(APFSIM_BUILD_TESTS "Build the tests" ON)
option(APFSIM_FUZZ "Build only the libFuzzer targets (clang; the fuzz preset)" OFF)

# (the library version string tells the MPI vendor, below)
set(MPI_DETERMINE_LIBRARY_VERSION TRUE)
find_package(MPI REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBCONFIG REQUIRED IMPORTED_TARGET libconfig)
# LAPACKE (Debian liblapacke-dev): the stability advisor's spectra and the rigidity SVD
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)
pkg_check_modules(QHULL REQUIRED IMPORTED_TARGET qhull_r)
if(APFSIM_FUZZ)
  # The configuration code alone, with coverage, ASan and UBSan: no SUNDIALS (its package
  # wants an OpenMP this clang lacks) and nothing that runs. tests/fuzz/ holds the targets.
  add_library(apfsim_fuzz_core STATIC src/swarm/cells.c src/config/config_check.c src/config/config_read.c src/config/config_write.c
              src/base/diagnostics.c src/base/file_write.c src/swarm/graph.c src/swarm/layout.c src/base/params.c src/model/potential.c src/model/potential_space.c src/config/settings.c)
  target_include_directories(apfsim_fuzz_core PUBLIC src)
  # generated swarms of at most 2000 robots: a 10^6-robot grid (configs/swarm_grid_1000.cfg, a
  # seed) takes over libFuzzer's 10 s per input under coverage and ASan; the loader's
  # limit checks still run, at this bound
  target_compile_definitions(apfsim_fuzz_core PUBLIC APF_ROBOTS_MAX=2000L)
  target_compile_options(apfsim_fuzz_core PUBLIC -Wall -Wextra -Wpedantic $<$<BOOL:${APFSIM_WERROR}>:-Werror>
                         -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                         -fno-omit-frame-pointer)
  target_compile_options(apfsim_fuzz_core PRIVATE -Wconversion) # src/'s own, as apfsim_core's
  target_link_libraries(apfsim_fuzz_core PUBLIC PkgConfig::LIBCONFIG PkgConfig::QHULL m)
  enable_testing()
  add_subdirectory(tests/fuzz)
  return()
endif()
# SUNDIALS without MPI: ARKode runs on its serial vector, whose reductions the adapter
# makes over the ranks through exchange.c (integrator_arkode.c), so any MPI serves.
find_package(SUNDIALS 6.4 CONFIG REQUIRED COMPONENTS arkode nvecserial sunlinsolspgmr)

# Which MPI this is (the tests skip what needs Open MPI's launcher elsewhere): OpenMPI,
# MPICH (also Intel MPI, MVAPICH, Cray MPICH) or other.
if(MPI_C_LIBRARY_VERSION_STRING MATCHES "Open MPI")
  set(APFSIM_MPI_VENDOR OpenMPI)
elseif(MPI_C_LIBRARY_VERSION_STRING MATCHES "MPICH|Intel\\(R\\) MPI|MVAPICH")
  set(APFSIM_MPI_VENDOR MPICH)
else()
  set(APFSIM_MPI_VENDOR other)
endif()
# apfsim_foreign_mpi(LIBRARY OUT): OUT = the MPI libraries (sonames) LIBRARY needs that are
# not the MPI found above: a library built against another MPI, e.g. Debian's Open MPI
# builds in an MPICH build. Empty when readelf is missing.
set(apfsim_mpi_sonames)
foreach(library IN LISTS MPI_C_LIBRARIES)
  execute_process(COMMAND ${CMAKE_READELF} -d ${library} OUTPUT_VARIABLE dynamic ERROR_QUIET)
  string(REGEX MATCHALL "Library soname: \\[[^]]+\\]" sonames "${dynamic}")
  string(REGEX REPLACE "Library soname: \\[([^]]+)\\]" "\\1" sonames "${sonames}")
  list(APPEND apfsim_mpi_sonames ${sonames})
endforeach()
function(apfsim_foreign_mpi library out)
  set(foreign)
  if(CMAKE_READELF AND library)
    execute_process(COMMAND ${CMAKE_READELF} -d ${library} OUTPUT_VARIABLE dynamic ERROR_QUIET)
    string(REGEX MATCHALL "Shared library: \\[libmpi[^]]*\\]" needed "${dynamic}")
    string(REGEX REPLACE "Shared library: \\[([^]]+)\\]" "\\1" needed "${needed}")
    foreach(soname IN LISTS needed)
      if(NOT soname IN_LIST apfsim_mpi_sonames)
        list(APPEND foreign ${soname})
      endif()
    endforeach()
  endif()
  set(${out} "${foreign}" PARENT_SCOPE)
endfunction()
# Parallel HDF5 (Debian: libhdf5-openmpi-dev) for simulation.output_format = "hdf5"
set(HDF5_PREFER_PARALLEL ON)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(ZLIB REQUIRED) # crc32 of checkpoints
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "apfsim needs a parallel (MPI) HDF5; on Debian: apt-get install libhdf5-openmpi-dev")
endif()
# HDF5 must be built against this MPI (the mpich preset names MPICH's h5pcc)
list(GET HDF5_C_LIBRARIES 0 apfsim_hdf5_library)
apfsim_foreign_mpi("${apfsim_hdf5_library}" foreign)
if(foreign)
  message(FATAL_ERROR "${apfsim_hdf5_library} is built against ${foreign}, not this MPI (${apfsim_mpi_sonames}): "
          "name the HDF5 of this MPI with -DHDF5_C_COMPILER_EXECUTABLE=... (e.g. /usr/bin/h5pcc.mpich)")
endif()
message(STATUS "MPI: ${APFSIM_MPI_VENDOR} (${apfsim_mpi_sonames}, launcher ${MPIEXEC_EXECUTABLE}), HDF5 ${apfsim_hdf5_library}")

add_library(apfsim_warnings INTERFACE)
target_compile_options(apfsim_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${APFSIM_WERROR}>:-Werror>)
if(APFSIM_SANITIZE)
  target_compile_options(apfsim_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=undefined)
  target_link_options(apfsim_warnings INTERFACE -fsanitize=address,undefined)
endif()

add_library(apfsim_core STATIC
  src/api/api.c
  src/program/program.c
  src/analysis/budget.c
  src/analysis/rigidity.c
  src/analysis/stability.c
  src/analysis/stability_dense.c
  src/analysis/stability_lanczos.c
  src/analysis/stability_linear.c
  src/analysis/stability_polynomial.c
  src/analysis/stability_step.c
  src/base/diagnostics.c
  src/base/number_text.c
  src/base/params.c
  src/config/cli.c
  src/config/config_check.c
  src/config/config_read.c
  src/config/config_write.c
  src/config/settings.c
  src/integrate/controller.c
  src/integrate/integrator.c
  src/integrate/integrator_arkode.c
  src/integrate/integrator_rk4.c
  src/integrate/safety_filter.c
  src/integrate/integrators.c
  src/io/checkpoint.c
  src/io/failure.c
  src/base/file_write.c
  src/io/output.c
  src/io/output_hdf5.c
  src/io/robot_tables.c
  src/io/summary.c
  src/integrate/dynamics.c
  src/integrate/dynamics_model.c
  src/integrate/dynamics_space.c
  src/model/energy.c
  src/model/energy_space.c
  src/model/formation.c
  src/model/formation_space.c
  src/model/potential.c
  src/model/potential_space.c
  src/model/safety.c
  src/model/contact.c
  src/model/robot_model.c
  src/swarm/contact_list.c
  src/parallel/contact_halo.c
  src/run/duty_contact.c
  src/run/duty_safety.c
  src/parallel/exchange.c
  src/parallel/spread.c
  src/parallel/spread_block.c
  src/parallel/spread_candidates.c
  src/parallel/spread_edges.c
  src/parallel/spread_file.c
  src/parallel/spread_record.c
  src/parallel/spread_sort.c
  src/parallel/spread_view.c
  src/run/sim.c
  src/run/duties.c
  src/run/duty_budget.c
  src/run/duty_checkpoint.c
  src/run/duty_checks.c
  src/run/duty_output.c
  src/run/duty_progress.c
  src/run/duty_stop.c
  src/run/duty_summary.c
  src/run/hooks.c
  src/run/loop.c
  src/run/run_inputs.c
  src/run/stop.c
  src/base/text_buffer.c
  src/base/timers.c
  src/swarm/cells.c
  src/swarm/graph.c
  src/swarm/layout.c
  src/swarm/partition.c
  src/sweep/sweep_file.c
  src/sweep/sweep_members.c
  src/sweep/sweep_run.c
  src/sweep/sweep_table.c)
target_include_directories(apfsim_core PUBLIC src include ${PROJECT_BINARY_DIR}/include)
target_compile_definitions(apfsim_core PUBLIC APFSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(apfsim_core PUBLIC MPI::MPI_C PkgConfig::LIBCONFIG PkgConfig::QHULL HDF5::HDF5 m ${CMAKE_DL_LIBS}
                      PRIVATE SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunlinsolspgmr PkgConfig::LAPACKE
                              ZLIB::ZLIB apfsim_warnings)

# src/ is also clean under -Wconversion (with C's -Wsign-conversion): a 64-bit global robot or
# edge index narrowed to int is a warning there (issue 22); the tests are not held to it
target_compile_options(apfsim_core PRIVATE -Wconversion)

add_executable(apfsim src/main.c)
target_compile_options(apfsim PRIVATE -Wconversion)
target_link_libraries(apfsim PRIVATE apfsim_core apfsim_warnings)

# Prints phi at points read from stdin: lets the plotting tests compare their potential.
add_executable(apfsim_phi tools/apfsim_phi.c)
target_link_libraries(apfsim_phi PRIVATE apfsim_core apfsim_warnings)

# The library (include/apfsim/apfsim.h, src/api; docs/api.md): libapfsim, shared and
# static, from the core's sources and the API compiled once more, position-independent and
# with hidden symbols, so that the shared one exports the API's apf_ functions only. The
# core above stays as it was for the executable and the tests.
include(GNUInstallDirs)
configure_file(include/apfsim/apfsim.h.in ${PROJECT_BINARY_DIR}/include/apfsim/apfsim.h @ONLY)
get_target_property(apfsim_core_sources apfsim_core SOURCES)
add_library(apfsim_lib_objects OBJECT ${apfsim_core_sources})
set_target_properties(apfsim_lib_objects PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden)
target_include_directories(apfsim_lib_objects PUBLIC src include ${PROJECT_BINARY_DIR}/include)
target_compile_definitions(apfsim_lib_objects PUBLIC APFSIM_VERSION="${PROJECT_VERSION}")
target_compile_options(apfsim_lib_objects PRIVATE -Wconversion)
set(apfsim_private_libraries PkgConfig::LIBCONFIG PkgConfig::QHULL HDF5::HDF5 m ${CMAKE_DL_LIBS} SUNDIALS::arkode SUNDIALS::nvecserial
    SUNDIALS::sunlinsolspgmr PkgConfig::LAPACKE ZLIB::ZLIB)
target_link_libraries(apfsim_lib_objects PUBLIC MPI::MPI_C ${apfsim_private_libraries} PRIVATE apfsim_warnings)
foreach(kind IN ITEMS shared static)
  string(TOUPPER ${kind} type)
  add_library(apfsim_${kind} ${type} $<TARGET_OBJECTS:apfsim_lib_objects>)
  set_target_properties(apfsim_${kind} PROPERTIES OUTPUT_NAME apfsim)
  target_include_directories(apfsim_${kind} INTERFACE $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
                             $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                             $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(apfsim_${kind} PUBLIC MPI::MPI_C PRIVATE ${apfsim_private_libraries})
endforeach()
if(APFSIM_SANITIZE) # the objects are sanitized (apfsim_warnings): the shared library links the runtimes
  target_link_options(apfsim_shared PRIVATE -fsanitize=address,undefined)
endif()
set_target_properties(apfsim_shared PROPERTIES EXPORT_NAME apfsim VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR})

install(TARGETS apfsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS apfsim_shared EXPORT apfsimTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS apfsim_static ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/apfsim/apfsim.h include/apfsim/controller.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/apfsim)
# find_package(apfsim): apfsim::apfsim (the shared library), MPI found for its header, and
# apfsim::apfsim_static (libapfsim.a with the libraries it needs: their paths as found here)
foreach(target SUNDIALS::arkode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunlinsolspgmr_shared)
  get_target_property(location ${target} LOCATION)
  list(APPEND apfsim_static_dependencies ${location})
endforeach()
list(APPEND apfsim_static_dependencies ${LIBCONFIG_LINK_LIBRARIES} ${QHULL_LINK_LIBRARIES} ${LAPACKE_LINK_LIBRARIES}
     ${HDF5_C_LIBRARIES} ${ZLIB_LIBRARIES} m ${CMAKE_DL_LIBS})
include(CMakePackageConfigHelpers)
set(apfsim_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/apfsim)
install(EXPORT apfsimTargets NAMESPACE apfsim:: DESTINATION ${apfsim_cmake_dir})
configure_package_config_file(cmake/apfsimConfig.cmake.in ${PROJECT_BINARY_DIR}/apfsimConfig.cmake
                              INSTALL_DESTINATION ${apfsim_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/apfsimConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/apfsimConfig.cmake ${PROJECT_BINARY_DIR}/apfsimConfigVersion.cmake
        DESTINATION ${apfsim_cmake_dir})
# pkg-config: the MPI's own .pc for its flags (Open MPI: ompi-c, MPICH: mpich)
if(APFSIM_MPI_VENDOR STREQUAL "MPICH")
  set(apfsim_pc_mpi mpich)
else()
  set(apfsim_pc_mpi ompi-c)
endif()
configure_file(cmake/apfsim.pc.in ${PROJECT_BINARY_DIR}/apfsim.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/apfsim.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

if(APFSIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
