# evb_planning: sources are added as the module grows.
add_library(evb_planning INTERFACE)
target_include_directories(evb_planning INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_planning INTERFACE evb_sim)
