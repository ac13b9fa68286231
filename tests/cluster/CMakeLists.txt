# Trial campaigns: the plan checks, the local engine and its resume (e2e), and the Slurm engine on
# a one-node cluster this test starts and stops (label cluster; skipped, exit 77, where Slurm is
# not installed, failed instead under CI). Both need the cores: they run alone.
if(TARGET evbsort)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME campaign_local_runs_chunks_and_resumes
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/campaign_local_test.py
                   $<TARGET_FILE:evbsort>
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(campaign_local_runs_chunks_and_resumes PROPERTIES
    LABELS e2e TIMEOUT 400 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "bad plans refused by field and line")
  add_test(NAME campaign_slurm_matches_local_and_resumes_a_killed_task
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/campaign_slurm_test.py
                   $<TARGET_FILE:evbsort>
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(campaign_slurm_matches_local_and_resumes_a_killed_task PROPERTIES
    LABELS cluster TIMEOUT 400 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
endif()
