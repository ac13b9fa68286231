# Random valid workstation layouts (scenario_generator.h): a library of its own, so that the CLI
# tests (tests/cli) use the generator the command runs.
add_library(evb_scenario_gen STATIC scenario_generator.cpp)
evb_warnings(evb_scenario_gen)
target_include_directories(evb_scenario_gen PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_scenario_gen PUBLIC evb_planning evb_sim nlohmann_json::nlohmann_json)

# The evbsort executable: the command line over the run manager, the server and the store.
# It links nothing from tests/ (the benchmarks are build/evbsort-bench, in tests/bench/).
add_executable(evbsort
  main.cpp
  bt_log_export.cpp
  cmd_map.cpp
  cmd_report.cpp
  svg_plots.cpp
  cmd_run.cpp
  cmd_tree.cpp
  cmd_runs.cpp
  cmd_serve.cpp
  cmd_campaign.cpp
  cmd_scenario.cpp
  campaign.cpp
  campaign_plan.cpp
  trial_pool.cpp
)
evb_warnings(evbsort)
target_include_directories(evbsort PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(evbsort PRIVATE EVB_SOURCE_ROOT="${EVB_SOURCE_ROOT}")
target_link_libraries(evbsort PRIVATE evb_store evb_server evb_mission evb_skills evb_scenario_gen
                      tinyxml2::tinyxml2 CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json)
# The binary is expected at build/evbsort.
set_target_properties(evbsort PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
