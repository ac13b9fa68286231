# The evbsort executable: the command line, the run manager and the REST/SSE server.

# evb_mission: mission runs and their results (the lead's block; tests link it).
add_library(evb_mission STATIC
  mission_report.cpp
)
evb_warnings(evb_mission)
target_include_directories(evb_mission PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_mission PUBLIC evb_skills PRIVATE nlohmann_json::nlohmann_json
                      spdlog::spdlog)

add_executable(evbsort
  main.cpp
  cmd_bench.cpp
)
evb_warnings(evbsort)
target_include_directories(evbsort PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(evbsort PRIVATE EVB_SOURCE_ROOT="${EVB_SOURCE_ROOT}")
target_link_libraries(evbsort PRIVATE evb_mission evb_bench evb_skills CLI11::CLI11
                      spdlog::spdlog nlohmann_json::nlohmann_json)
# The binary is expected at build/evbsort (DESIGN.md §4).
set_target_properties(evbsort PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
