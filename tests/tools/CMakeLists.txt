# Our files read by readers that are not ours (label `unit`): the OpenAPI document by
# @apidevtools/swagger-parser (npm, tests/browser/node_modules), the URDF by Debian's check_urdf,
# the occupancy map by PyYAML and Pillow. scripts/setup installs all of them.
find_program(EVB_NODE node REQUIRED)

# validate_openapi.mjs resolves swagger-parser from tests/browser itself (ESM imports ignore
# NODE_PATH); NODE_PATH is set as well for the require() fallback.
add_test(NAME openapi_document_is_valid
  COMMAND ${EVB_NODE} ${CMAKE_SOURCE_DIR}/tests/tools/validate_openapi.mjs
          ${CMAKE_SOURCE_DIR}/server/api/openapi.json
          --routes ${CMAKE_SOURCE_DIR}/server/api/api_routes.cpp
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(openapi_document_is_valid PROPERTIES LABELS unit TIMEOUT 60
  ENVIRONMENT "NODE_PATH=${CMAKE_SOURCE_DIR}/tests/browser/node_modules")

add_test(NAME urdf_passes_check_urdf
  COMMAND ${CMAKE_SOURCE_DIR}/tests/tools/check_urdf_test.sh
          ${CMAKE_SOURCE_DIR}/assets/robot/kmr_iiwa.urdf
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(urdf_passes_check_urdf PROPERTIES LABELS unit TIMEOUT 60)

if(TARGET evbsort)
  add_test(NAME map_yaml_reads_in_other_readers
    COMMAND ${CMAKE_SOURCE_DIR}/tests/tools/map_yaml_test.sh $<TARGET_FILE:evbsort> case_a
    WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(map_yaml_reads_in_other_readers PROPERTIES LABELS unit TIMEOUT 120)
endif()
