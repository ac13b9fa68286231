# GoogleTest suites mirroring the modules; each folder registers its tests with a ctest label.
# Helper used by every suite: one executable per folder, tests discovered by gtest_discover_tests.
function(evb_add_test_suite name label)
  cmake_parse_arguments(ARG "SERIAL" "TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  evb_warnings(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE EVB_SOURCE_ROOT="${EVB_SOURCE_ROOT}")
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  # SERIAL: the suite's tests run alone (they measure latency or need the cores).
  if(ARG_SERIAL)
    set(serial RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    PROPERTIES LABELS ${label} TIMEOUT ${ARG_TIMEOUT} ${serial}
    DISCOVERY_TIMEOUT 60)
endfunction()

foreach(suite bt sim perception planning skills mission server cli e2e durability fuzz cluster browser)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/CMakeLists.txt)
    add_subdirectory(${suite})
  endif()
endforeach()

# Our files (OpenAPI document, URDF, occupancy map) through readers that are not ours.
add_subdirectory(tools)

# The one-way include graph of the modules (docs/architecture.md), and a check that the checker
# itself catches a violating include on a small temporary tree.
add_test(NAME check_deps COMMAND ${CMAKE_SOURCE_DIR}/scripts/check-deps
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(check_deps PROPERTIES LABELS unit)
add_test(NAME check_deps_catches_violation
         COMMAND ${CMAKE_SOURCE_DIR}/tests/scripts/check_deps_test.sh
                 ${CMAKE_SOURCE_DIR}/scripts/check-deps
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(check_deps_catches_violation PROPERTIES LABELS unit)
