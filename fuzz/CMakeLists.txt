# libFuzzer targets (QUADNAV_FUZZ=ON, clang, with QUADNAV_SANITIZE=ON): run by scripts/fuzz.
# Every module is built with -fsanitize=fuzzer-no-link (coverage for the fuzzer) by
# quadnav_target_flags; a target adds -fsanitize=fuzzer, which links libFuzzer and its main().
# Seed corpora: corpus/<target>/; dictionaries: <target>.dict.

function(quadnav_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  quadnav_target_flags(${name})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

quadnav_add_fuzzer(fuzz_telemetry_decoder DEPS quadnav::telemetry)
quadnav_add_fuzzer(fuzz_sensors_csv DEPS quadnav::replay quadnav::io)
quadnav_add_fuzzer(fuzz_scenario_yaml DEPS quadnav::sim quadnav::io)
quadnav_add_fuzzer(fuzz_calibration_yaml DEPS quadnav::calibration quadnav::io)
quadnav_add_fuzzer(fuzz_ulog DEPS quadnav::ulog quadnav::records quadnav::io)

add_custom_target(quadnav_fuzzers DEPENDS
  fuzz_telemetry_decoder fuzz_sensors_csv fuzz_scenario_yaml fuzz_calibration_yaml fuzz_ulog)
