# Fuzz harnesses of the loaders and parsers that read what users and clients send: tree XML, the
# script language, scenario files and REST request bodies. Each file defines LLVMFuzzerTestOneInput.
# - scripts/fuzz builds them with clang, libFuzzer, ASan and UBSan (-DEVB_FUZZ=ON, build-fuzz/)
#   and runs each for a while, on the seed corpora below.
# - In the ordinary build they link replay_main.cpp instead, and the `fuzz-smoke-*` tests (labels
#   fuzz and unit) replay the seed corpora and every crash file found so far (crashes/<target>/).
# The scenario and request targets compile their few sources directly: the libraries those live in
# would bring the whole simulator into a fuzz build.
function(evb_add_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;SEEDS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE EVB_SOURCE_ROOT="${EVB_SOURCE_ROOT}")
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  if(EVB_FUZZ)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  else()
    evb_warnings(${name})
    target_sources(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    add_test(NAME fuzz-smoke-${name}
             COMMAND ${name} ${ARG_SEEDS} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
                     ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${name})
    set_tests_properties(fuzz-smoke-${name} PROPERTIES LABELS "fuzz;unit" TIMEOUT 120
                         PASS_REGULAR_EXPRESSION "none crashed")
  endif()
endfunction()

evb_add_fuzz_target(fuzz_bt_xml
  SOURCES fuzz_bt_xml.cpp
  LIBS evb_bt
  SEEDS ${CMAKE_SOURCE_DIR}/assets/trees ${CMAKE_SOURCE_DIR}/tests/bt/hostile
        ${CMAKE_SOURCE_DIR}/tests/bt/conformance)
evb_add_fuzz_target(fuzz_bt_script
  SOURCES fuzz_bt_script.cpp
  LIBS evb_bt)
evb_add_fuzz_target(fuzz_scenario
  SOURCES fuzz_scenario.cpp
          ${CMAKE_SOURCE_DIR}/sim/scenario.cpp ${CMAKE_SOURCE_DIR}/sim/part_catalog.cpp
          ${CMAKE_SOURCE_DIR}/sim/robot_model.cpp ${CMAKE_SOURCE_DIR}/sim/detail/json_reader.cpp
          ${CMAKE_SOURCE_DIR}/sim/lighting.cpp
  LIBS evb_sim_types ${urdfdom_LIBRARIES} nlohmann_json::nlohmann_json
  SEEDS ${CMAKE_SOURCE_DIR}/assets/scenarios)
target_include_directories(fuzz_scenario SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
evb_add_fuzz_target(fuzz_api_request
  SOURCES fuzz_api_request.cpp ${CMAKE_SOURCE_DIR}/server/api/api_request.cpp
          ${CMAKE_SOURCE_DIR}/server/mission/operator_mode.cpp
  LIBS evb_sim_types nlohmann_json::nlohmann_json)
