# evb_bt: the behaviour-tree engine (knows nothing about robots).
add_library(evb_bt INTERFACE)
target_include_directories(evb_bt INTERFACE ${CMAKE_SOURCE_DIR})
