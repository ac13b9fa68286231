# The operator page in Debian's Chromium driven by playwright-core (label `browser`): needs node,
# /usr/bin/chromium and `npm ci` in this folder (scripts/setup runs it). Screenshots go to
# build/browser-artifacts/.
find_program(EVB_NODE node REQUIRED)
if(TARGET evbsort)
  add_test(NAME browser.operator_clicks_a_mini_run
    COMMAND ${EVB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/operator_test.mjs
            --evbsort $<TARGET_FILE:evbsort> --root ${CMAKE_SOURCE_DIR}
            --out ${CMAKE_BINARY_DIR}/browser-artifacts --timeout-s 240
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(browser.operator_clicks_a_mini_run PROPERTIES LABELS browser TIMEOUT 300
                       RUN_SERIAL TRUE)
endif()
