# libFuzzer targets (clang; AddressSanitizer + UndefinedBehaviorSanitizer), built when GF_FUZZ=ON, e.g.
#   CC=clang cmake -S . -B build-asan -G Ninja -DGF_SANITIZE=ON -DGF_FUZZ=ON && cmake --build build-asan
# Each target compiles the code under test itself with -fsanitize=fuzzer so that libFuzzer sees its coverage.
# Seed corpora: fuzz_fmu_state writes real FMU states (GF_FUZZ_SEED_DIR), the LCM seeds come from a recorded run,
# the others are small operation programs (tests/hardening_fuzz_seeds.py, docs/hardening.md).
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GF_FUZZ needs clang (libFuzzer): configure with CC=clang")
endif()

set(GF_FUZZ_FLAGS -g -O2 -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
    -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignore.txt)
set(GF_FUZZ_FMU_SOURCES ${CMAKE_SOURCE_DIR}/fmu/src/gf_fmu_instance.c ${CMAKE_SOURCE_DIR}/fmu/src/gf_fmu_variables.c)
set(GF_FUZZ_INCLUDES ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/fmu/src ${CMAKE_BINARY_DIR}/fmu/generated
    ${GF_FMI_INCLUDE_DIR} ${GF_SNN_INCLUDE_DIR} ${CMAKE_SOURCE_DIR}/controller_c/src)

function(gf_fuzz_target name)
  add_executable(${name} ${ARGN})
  add_dependencies(${name} gf_fmu_generated)
  target_include_directories(${name} PRIVATE ${GF_FUZZ_INCLUDES})
  target_compile_options(${name} PRIVATE ${GF_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE m)
endfunction()

# The SNN targets build each model once per process (gf_fuzz_model_cache.c: gf_model_create/gf_model_free of the
# code under test are wrapped at link time), and check a state image buffer as one range per call instead of per
# byte moved (gf_fuzz_state_guard.c, asan_ignore.txt).
function(gf_fuzz_snn_target name)
  gf_fuzz_target(${name} ${ARGN} gf_fuzz_model_cache.c gf_fuzz_state_guard.c ${GF_SNN_SOURCES})
  target_compile_options(${name} PRIVATE -fsanitize-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/asan_ignore.txt)
  target_link_options(${name} PRIVATE -Wl,--wrap=gf_model_create,--wrap=gf_model_free
                      -Wl,--wrap=gf_state_save,--wrap=gf_state_load,--wrap=gf_state_time_us)
endfunction()

# libFuzzer's comparison tracing (trace-cmp) costs a call per comparison. The network's stepping (gf_step.c)
# compares every neuron at every 0.1 ms step, and the state image walk of gf_data.c every value of a ~0.7 MB image:
# without tracing there (edge coverage and the sanitizers stay), except the image walk in the state target, which
# mutates images.
set_source_files_properties(${CMAKE_SOURCE_DIR}/controller_c/src/gf_step.c ${CMAKE_SOURCE_DIR}/controller_c/src/gf_model.c
  PROPERTIES COMPILE_OPTIONS -fno-sanitize-coverage=trace-cmp)
set_source_files_properties(${CMAKE_SOURCE_DIR}/controller_c/src/gf_data.c PROPERTIES COMPILE_OPTIONS
  "$<$<NOT:$<STREQUAL:$<TARGET_PROPERTY:NAME>,fuzz_fmu_state>>:-fno-sanitize-coverage=trace-cmp>")

gf_fuzz_snn_target(fuzz_fmu3_input fuzz_fmu3_input.c ${CMAKE_SOURCE_DIR}/fmu/src/fmi3_functions.c
                   ${GF_FUZZ_FMU_SOURCES})
gf_fuzz_snn_target(fuzz_fmu2_input fuzz_fmu2_input.c ${CMAKE_SOURCE_DIR}/fmu/src/fmi2_functions.c
                   ${GF_FUZZ_FMU_SOURCES})
gf_fuzz_snn_target(fuzz_fmu_state fuzz_fmu_state.c ${CMAKE_SOURCE_DIR}/fmu/src/fmi3_functions.c
                   ${CMAKE_SOURCE_DIR}/fmu/src/fmi2_functions.c ${GF_FUZZ_FMU_SOURCES} gf_fuzz_data_untraced.c)
target_compile_definitions(fuzz_fmu_state PRIVATE GF_FUZZ_UNTRACED_BASELINE)
set_source_files_properties(gf_fuzz_data_untraced.c PROPERTIES COMPILE_OPTIONS -fno-sanitize-coverage=trace-cmp)
gf_fuzz_snn_target(fuzz_snn_config fuzz_snn_config.c)

# The LCM decoders: the generated C bindings compiled here with coverage; lcm_coretypes.h hands NULL to memcpy
# for empty arrays (harmless, but UBSan's nonnull-attribute check would stop there).
file(GLOB GF_FUZZ_LCM_TYPES ${CMAKE_SOURCE_DIR}/lcm_types/*.lcm)
set(GF_FUZZ_LCM_C)
foreach(type_file ${GF_FUZZ_LCM_TYPES})
  get_filename_component(type_name ${type_file} NAME_WE)
  list(APPEND GF_FUZZ_LCM_C ${CMAKE_BINARY_DIR}/lcm/c/gapfinder_${type_name}.c)
endforeach()
set_source_files_properties(${GF_FUZZ_LCM_C} PROPERTIES GENERATED TRUE)
gf_fuzz_target(fuzz_lcm_decode fuzz_lcm_decode.c ${GF_FUZZ_LCM_C})
add_dependencies(fuzz_lcm_decode lcm_bindings)
target_include_directories(fuzz_lcm_decode PRIVATE ${CMAKE_BINARY_DIR}/lcm/c)
target_link_libraries(fuzz_lcm_decode PRIVATE lcm)
target_compile_options(fuzz_lcm_decode PRIVATE -fno-sanitize=nonnull-attribute)

# The model cache keeps what the sanitizers see (run by tests/test_hardening_fuzz.py).
add_executable(gf_model_cache_check gf_model_cache_check.c gf_fuzz_model_cache.c ${GF_SNN_SOURCES})
target_include_directories(gf_model_cache_check PRIVATE ${GF_SNN_INCLUDE_DIR} ${CMAKE_SOURCE_DIR}/controller_c/src)
target_compile_options(gf_model_cache_check PRIVATE -g -fno-omit-frame-pointer -fsanitize=address,undefined)
target_link_options(gf_model_cache_check PRIVATE -fsanitize=address,undefined
                    -Wl,--wrap=gf_model_create,--wrap=gf_model_free)
target_link_libraries(gf_model_cache_check PRIVATE m)

# The state image guard keeps what AddressSanitizer sees (run by tests/test_hardening_fuzz.py): built as the
# targets build the SNN core, without libFuzzer.
add_executable(gf_state_guard_check gf_state_guard_check.c gf_fuzz_state_guard.c ${GF_SNN_SOURCES})
target_include_directories(gf_state_guard_check PRIVATE ${GF_SNN_INCLUDE_DIR} ${CMAKE_SOURCE_DIR}/controller_c/src)
target_compile_options(gf_state_guard_check PRIVATE -g -O2 -fno-omit-frame-pointer -fsanitize=address,undefined
                       -fsanitize-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/asan_ignore.txt)
target_link_options(gf_state_guard_check PRIVATE -fsanitize=address,undefined
                    -Wl,--wrap=gf_state_save,--wrap=gf_state_load,--wrap=gf_state_time_us)
target_link_libraries(gf_state_guard_check PRIVATE m)

# Regression program of a state-image finding (a crafted image, not a stored one: FMU states are ~0.7 MB).
add_executable(gf_state_regression gf_state_regression.c ${GF_SNN_SOURCES})
target_include_directories(gf_state_regression PRIVATE ${GF_SNN_INCLUDE_DIR} ${CMAKE_SOURCE_DIR}/controller_c/src)
target_compile_options(gf_state_regression PRIVATE -g -fno-omit-frame-pointer -fsanitize=address,undefined
                       -fno-sanitize-recover=all)
target_link_options(gf_state_regression PRIVATE -fsanitize=address,undefined)
target_link_libraries(gf_state_regression PRIVATE m)
add_test(NAME gf_state_regression COMMAND gf_state_regression)
