# The command line's own parts: the layout generator and `evbsort scenario`. The option checks and
# the command's output are unit tests; the sweep over sixty seeds runs the robot's planners on
# every layout (about a minute), so it is its own binary with label e2e.
if(TARGET evbsort)
  evb_add_test_suite(evb_cli_tests unit TIMEOUT 120
    SOURCES scenario_generator_test.cpp
    LIBS evb_scenario_gen nlohmann_json::nlohmann_json)
  target_compile_definitions(evb_cli_tests PRIVATE EVB_EVBSORT="$<TARGET_FILE:evbsort>")
  add_dependencies(evb_cli_tests evbsort)
  evb_add_test_suite(evb_generated_layouts_tests e2e TIMEOUT 300
    SOURCES generated_layouts_test.cpp
    LIBS evb_scenario_gen nlohmann_json::nlohmann_json)
endif()
