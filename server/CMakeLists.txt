# The evbsort executable: the command line, the run manager and the REST/SSE server.

# evb_mission: mission runs and their results (the lead's block; tests link it).
add_library(evb_mission STATIC
  mission_report.cpp
  run.cpp
)
evb_warnings(evb_mission)
target_include_directories(evb_mission PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_mission PUBLIC evb_skills PRIVATE nlohmann_json::nlohmann_json
                      spdlog::spdlog)

# evb_store: the SQLite results store; evb_server: the run manager and the REST/SSE API (the
# server helper's block; tests link them).
add_library(evb_store STATIC
  results_store.cpp
)
evb_warnings(evb_store)
target_include_directories(evb_store PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_store PUBLIC SQLite::SQLite3 PRIVATE nlohmann_json::nlohmann_json)
add_library(evb_server STATIC
  run_manager.cpp
  api_json.cpp
  api_routes.cpp
  api_images.cpp
  api_scene.cpp
  http_server.cpp
)
evb_warnings(evb_server)
target_include_directories(evb_server PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_server PUBLIC evb_store evb_mission nlohmann_json::nlohmann_json
                      spdlog::spdlog PkgConfig::HTTPLIB ${OpenCV_LIBS} Threads::Threads)

add_executable(evbsort
  main.cpp
  cmd_bench.cpp
  cmd_map.cpp
  cmd_run.cpp
  cmd_tree.cpp
  cmd_runs.cpp
  cmd_serve.cpp
)
evb_warnings(evbsort)
target_include_directories(evbsort PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(evbsort PRIVATE EVB_SOURCE_ROOT="${EVB_SOURCE_ROOT}")
target_link_libraries(evbsort PRIVATE evb_store evb_server evb_mission evb_bench evb_skills CLI11::CLI11
                      spdlog::spdlog nlohmann_json::nlohmann_json)
# The binary is expected at build/evbsort (DESIGN.md §4).
set_target_properties(evbsort PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
