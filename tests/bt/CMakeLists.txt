evb_add_test_suite(evb_bt_tests unit
  SOURCES controls_test.cpp decorators_test.cpp leaves_test.cpp script_test.cpp ports_test.cpp
          xml_test.cpp observer_test.cpp run_test.cpp compat_test.cpp conformance_test.cpp
  LIBS evb_bt nlohmann_json::nlohmann_json)
# Separate binary: it replaces the global operator new to count allocations.
evb_add_test_suite(evb_bt_alloc_tests unit
  SOURCES no_alloc_test.cpp
  LIBS evb_bt)
# The shipped CollectClass subtree with the real skill nodes on a scripted robot.
evb_add_test_suite(evb_skills_tree_tests unit
  SOURCES collect_class_tree_test.cpp
  LIBS evb_skills)
# Hostile-input probe through the command line (tests/bt/hostile): each must end quickly with a
# clear error instead of crashing, hanging or storing a nonsense number.
if(TARGET evbsort)
  set(_hostile ${CMAKE_CURRENT_SOURCE_DIR}/hostile)
  foreach(cmd validate run)
    add_test(NAME bt_cli_${cmd}_deep_parentheses
             COMMAND evbsort tree ${cmd} ${_hostile}/deep_parentheses.xml)
    set_tests_properties(bt_cli_${cmd}_deep_parentheses PROPERTIES
      PASS_REGULAR_EXPRESSION "deep_parentheses.xml:5: .*column 261: the script nests more than 256 levels")
    add_test(NAME bt_cli_${cmd}_deep_unary_minus
             COMMAND evbsort tree ${cmd} ${_hostile}/deep_unary_minus.xml)
    set_tests_properties(bt_cli_${cmd}_deep_unary_minus PROPERTIES
      PASS_REGULAR_EXPRESSION "deep_unary_minus.xml:5: .*the script nests more than 256 levels")
    add_test(NAME bt_cli_${cmd}_include_dev_zero
             COMMAND evbsort tree ${cmd} ${_hostile}/include_dev_zero.xml)
    set_tests_properties(bt_cli_${cmd}_include_dev_zero PROPERTIES
      PASS_REGULAR_EXPRESSION "include_dev_zero.xml:4: <include> of '/dev/zero': not a regular file")
  endforeach()
  add_test(NAME bt_cli_run_repeat_forever
           COMMAND evbsort tree run ${_hostile}/repeat_forever.xml)
  set_tests_properties(bt_cli_run_repeat_forever PROPERTIES
    PASS_REGULAR_EXPRESSION "stopped after 10000000 node ticks \\(the --max-node-ticks limit\\)")
  add_test(NAME bt_cli_run_divide_int_by_zero
           COMMAND evbsort tree run ${_hostile}/divide_int_by_zero.xml)
  set_tests_properties(bt_cli_run_divide_int_by_zero PROPERTIES
    PASS_REGULAR_EXPRESSION "can not assign inf to the integer entry 'a'")
  # JSON has no infinity: `tree run --json` writes a non-finite double as text that reads back.
  add_test(NAME bt_cli_run_json_writes_inf_as_text
           COMMAND evbsort tree run --json ${CMAKE_CURRENT_SOURCE_DIR}/conformance/script_division_by_zero.xml)
  set_tests_properties(bt_cli_run_json_writes_inf_as_text PROPERTIES
    PASS_REGULAR_EXPRESSION "\"nz\": *\"-inf\".*\"z\": *\"inf\"|\"z\": *\"inf\".*\"nz\": *\"-inf\"")
  set(_hostile_tests
      bt_cli_validate_deep_parentheses bt_cli_run_deep_parentheses bt_cli_validate_deep_unary_minus
      bt_cli_run_deep_unary_minus bt_cli_validate_include_dev_zero bt_cli_run_include_dev_zero
      bt_cli_run_repeat_forever bt_cli_run_divide_int_by_zero bt_cli_run_json_writes_inf_as_text)
  set_tests_properties(${_hostile_tests} PROPERTIES LABELS unit TIMEOUT 30)
endif()
