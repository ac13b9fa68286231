# The server: results store (always), the REST/SSE API over real HTTP on loopback (once a Run
# links), the browser test (Chromium + playwright-core) in tests/browser.
evb_add_test_suite(evb_store_tests unit
  SOURCES results_store_test.cpp
  LIBS evb_store nlohmann_json::nlohmann_json)
