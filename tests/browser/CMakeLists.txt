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
# The 3D view and the plots: the robot drawn where the view's camera and its pose put it, and moved
# by a base move of a `mini` run; the plots' canvases filled from the run's events and reports.
if(TARGET evbsort)
  add_test(NAME browser.scene3d_draws_and_moves_the_robot
    COMMAND ${EVB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/scene3d_test.mjs
            --evbsort $<TARGET_FILE:evbsort> --root ${CMAKE_SOURCE_DIR}
            --out ${CMAKE_BINARY_DIR}/browser-artifacts --timeout-s 240
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(browser.scene3d_draws_and_moves_the_robot PROPERTIES LABELS browser
                       TIMEOUT 600 RUN_SERIAL TRUE)
endif()
# Assist mode: the robot proposes each pose, the page shows it, the person only accepts.
if(TARGET evbsort)
  add_test(NAME browser.assist_run_goes_on_accepts
    COMMAND ${EVB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/assist_test.mjs
            --evbsort $<TARGET_FILE:evbsort> --root ${CMAKE_SOURCE_DIR}
            --out ${CMAKE_BINARY_DIR}/browser-artifacts --timeout-s 240
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(browser.assist_run_goes_on_accepts PROPERTIES LABELS browser TIMEOUT 300
                       RUN_SERIAL TRUE)
endif()
# The tree view: a breakpoint by name pauses the run, Resume goes on; a broken tree is refused
# with its line, a reloaded collection order is followed by the next part.
if(TARGET evbsort)
  add_test(NAME browser.tree_breakpoint_and_reload
    COMMAND ${EVB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/tree_debug_test.mjs
            --evbsort $<TARGET_FILE:evbsort> --root ${CMAKE_SOURCE_DIR}
            --out ${CMAKE_BINARY_DIR}/browser-artifacts --timeout-s 240
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(browser.tree_breakpoint_and_reload PROPERTIES LABELS browser TIMEOUT 300
                       RUN_SERIAL TRUE)
endif()
