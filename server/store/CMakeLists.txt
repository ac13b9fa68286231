# evb_store: the SQLite results store (runs, trials, parts and the tree's events), and the
# BehaviorTree.CPP log formats its recorded runs export to.
add_library(evb_store STATIC
  groot_log.cpp
  results_store.cpp
  store_merge.cpp
  trial_statistics.cpp
)
evb_warnings(evb_store)
target_include_directories(evb_store PUBLIC ${CMAKE_SOURCE_DIR})
# nlohmann is public: trial_statistics.h gives the report's statistics as JSON.
target_link_libraries(evb_store PUBLIC SQLite::SQLite3 nlohmann_json::nlohmann_json)
