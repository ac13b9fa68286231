# evb_bt: the behaviour-tree engine (knows nothing about robots).
add_library(evb_bt STATIC
  core.cpp
  node.cpp
  script_parser.cpp
  script_eval.cpp
  builtin_nodes.cpp
  control_nodes.cpp
  decorator_nodes.cpp
  leaf_nodes.cpp
  factory.cpp
  tree_builder.cpp
  xml.cpp
  observer.cpp
)
evb_warnings(evb_bt)
target_include_directories(evb_bt PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_bt PRIVATE tinyxml2::tinyxml2 nlohmann_json::nlohmann_json)
