# evb_perception: sources are added as the module grows.
add_library(evb_perception INTERFACE)
target_include_directories(evb_perception INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_perception INTERFACE evb_sim)
