# apfsim's examples, built against an installed apfsim (find_package: CMAKE_PREFIX_PATH
# names its prefix), as a project outside apfsim would.
cmake_minimum_required(VERSION 3.20)
project(apfsim_examples LANGUAGES C)
find_package(apfsim 0.1 REQUIRED)
add_executable(case2 case2.c)
target_link_libraries(case2 PRIVATE apfsim::apfsim)
# the same program on the static library
add_executable(case2_static case2.c)
target_link_libraries(case2_static PRIVATE apfsim::apfsim_static)
