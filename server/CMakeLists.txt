# The evbsort executable: the command line, the run manager and the REST/SSE server.
add_executable(evbsort
  main.cpp
  cmd_bench.cpp
)
evb_warnings(evbsort)
target_include_directories(evbsort PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(evbsort PRIVATE EVB_SOURCE_ROOT="${EVB_SOURCE_ROOT}")
target_link_libraries(evbsort PRIVATE evb_bench evb_skills CLI11::CLI11 spdlog::spdlog
                      nlohmann_json::nlohmann_json)
# The binary is expected at build/evbsort (DESIGN.md §4).
set_target_properties(evbsort PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
