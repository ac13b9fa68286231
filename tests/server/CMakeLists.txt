# The server: results store, the REST/SSE API over real HTTP on loopback; the browser test
# (Chromium + playwright-core) is in tests/browser.
evb_add_test_suite(evb_store_tests unit
  SOURCES results_store_test.cpp store_merge_test.cpp
  LIBS evb_store nlohmann_json::nlohmann_json)
evb_add_test_suite(evb_server_api_tests unit
  SOURCES http_api_test.cpp http_report_test.cpp
  LIBS evb_server nlohmann_json::nlohmann_json ${OpenCV_LIBS})
evb_add_test_suite(evb_server_run_tests e2e TIMEOUT 300
  SOURCES http_run_test.cpp
  LIBS evb_server nlohmann_json::nlohmann_json ${OpenCV_LIBS})
# 100 event streams and 20 API clients against one server; alone, so that the health latency it
# measures is the server's, not the neighbouring tests'.
evb_add_test_suite(evb_server_load_tests e2e TIMEOUT 120 SERIAL
  SOURCES load_test.cpp
  LIBS evb_server nlohmann_json::nlohmann_json)
# `evbsort runs export`: the Groot2 logs of a stored run, read back by readers of the tests' own.
if(TARGET evbsort)
  evb_add_test_suite(evb_bt_log_export_tests unit
    SOURCES bt_log_export_test.cpp
    LIBS evb_store tinyxml2::tinyxml2 nlohmann_json::nlohmann_json)
  target_compile_definitions(evb_bt_log_export_tests PRIVATE EVB_EVBSORT="$<TARGET_FILE:evbsort>")
  add_dependencies(evb_bt_log_export_tests evbsort)
endif()
# What the page's 3D view and plots are fed: state fields, the 3D scene, the served libraries.
evb_add_test_suite(evb_server_scene_tests unit
  SOURCES scene_view_test.cpp
  LIBS evb_server nlohmann_json::nlohmann_json)
evb_add_test_suite(evb_server_arm_state_tests e2e TIMEOUT 300
  SOURCES run_arm_state_test.cpp run_debug_test.cpp
  LIBS evb_server nlohmann_json::nlohmann_json PkgConfig::ZMQ)
target_include_directories(evb_server_arm_state_tests SYSTEM PRIVATE ${CPPZMQ_INCLUDE_DIR})
