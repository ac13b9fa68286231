# SIGKILL durability of the results store (label e2e): `evbsort run` and `evbsort serve` killed at
# several points of a trial leave a store that is intact and lists what it recorded.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
if(TARGET evbsort)
  foreach(mode cli serve)
    add_test(NAME durability_sigkill_${mode}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/kill_test.py
                     $<TARGET_FILE:evbsort> ${mode}
             WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    set_tests_properties(durability_sigkill_${mode} PROPERTIES LABELS e2e TIMEOUT 400
      PASS_REGULAR_EXPRESSION "every kill point left a consistent store")
  endforeach()
endif()
