# evb_server: the run manager and the REST/SSE API on cpp-httplib.
add_library(evb_server STATIC
  run_manager.cpp
  trial_recorder.cpp
  api_json.cpp
  api_request.cpp
  api_routes.cpp
  api_images.cpp
  api_scene.cpp
  http_server.cpp
)
evb_warnings(evb_server)
target_include_directories(evb_server PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(evb_server PUBLIC evb_store evb_mission nlohmann_json::nlohmann_json
                      spdlog::spdlog PkgConfig::HTTPLIB ${OpenCV_LIBS} Threads::Threads)
