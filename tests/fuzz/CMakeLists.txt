# The libFuzzer target of the configuration loader: added by the top CMakeLists.txt when
# APFSIM_FUZZ=ON (clang; the `fuzz` preset), which then builds nothing else.
# Test `fuzz_config` (label fuzz) runs it for 60 s from the shipped configs and fails on any
# crash, leak, undefined behaviour or broken property it reports; a longer run by hand:
#   build/fuzz/tests/fuzz/fuzz_config -dict=tests/fuzz/config.dict -max_total_time=600 \
#     build/fuzz/tests/fuzz/corpus build/fuzz/tests/fuzz/seeds
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "APFSIM_FUZZ needs clang (libFuzzer), not ${CMAKE_C_COMPILER_ID}")
endif()

add_executable(fuzz_config fuzz_config.c)
target_link_libraries(fuzz_config PRIVATE apfsim_fuzz_core)
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer,address,undefined)

# the seeds: every shipped configuration, good and bad
file(GLOB_RECURSE seed_configs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/configs/*.cfg
     ${PROJECT_SOURCE_DIR}/tests/configs/*.cfg ${PROJECT_SOURCE_DIR}/tests/bad/*.cfg)
if(NOT seed_configs)
  message(FATAL_ERROR "fuzz: no seed configurations found")
endif()
set(seed_dir ${CMAKE_CURRENT_BINARY_DIR}/seeds)
file(REMOVE_RECURSE ${seed_dir})
file(MAKE_DIRECTORY ${seed_dir} ${CMAKE_CURRENT_BINARY_DIR}/corpus ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
foreach(seed IN LISTS seed_configs)
  file(RELATIVE_PATH name ${PROJECT_SOURCE_DIR} ${seed})
  string(REPLACE "/" "_" name "${name}")
  configure_file(${seed} ${seed_dir}/${name} COPYONLY)
endforeach()

# corpus/ (first) collects what the runs find and is kept between runs; seeds/ is read only.
# A crash, leak or UBSan report ends libFuzzer with a non-zero status and leaves the input in
# artifacts/; the regex catches a report that somehow did not stop it.
add_test(NAME fuzz_config
         COMMAND fuzz_config -max_total_time=60 -timeout=10 -max_len=16384 -print_final_stats=1
                 -dict=${CMAKE_CURRENT_SOURCE_DIR}/config.dict
                 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/
                 ${CMAKE_CURRENT_BINARY_DIR}/corpus ${seed_dir})
set_tests_properties(fuzz_config PROPERTIES LABELS fuzz TIMEOUT 300
  ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=0;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1;\
LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0"
  FAIL_REGULAR_EXPRESSION "ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error:|ERROR: libFuzzer")
