# evb_perception: the ViSP model-based object pose tracker, the model assets and the simulated
# operator. ViSP is found here only: its config rewrites CMAKE_CXX_FLAGS (-fopenmp -fPIC) and
# CMAKE_CXX_STANDARD, so both are restored right after, before any target is defined.
set(_evb_saved_cxx_flags "${CMAKE_CXX_FLAGS}")
set(_evb_saved_cxx_standard "${CMAKE_CXX_STANDARD}")
set(_evb_saved_cxx_standard_required "${CMAKE_CXX_STANDARD_REQUIRED}")
find_package(VISP REQUIRED COMPONENTS visp_core visp_me visp_mbt visp_vision)
set(CMAKE_CXX_FLAGS "${_evb_saved_cxx_flags}")
set(CMAKE_CXX_STANDARD "${_evb_saved_cxx_standard}")
set(CMAKE_CXX_STANDARD_REQUIRED "${_evb_saved_cxx_standard_required}")

add_library(evb_perception STATIC
  object_model.cpp
  simulated_operator.cpp
  tracker.cpp
  tray_map.cpp
  self_initializer.cpp
)
evb_warnings(evb_perception)
# ViSP 3.5's headers do not compile as C++20 (template-id constructors in vpArray2D): this library
# is built as C++17; its public headers are plain C++17 too.
set_target_properties(evb_perception PROPERTIES CXX_STANDARD 17)
target_include_directories(evb_perception PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(evb_perception SYSTEM PRIVATE ${VISP_INCLUDE_DIRS})
target_link_libraries(evb_perception
  PUBLIC evb_sim Eigen3::Eigen
  PRIVATE ${VISP_LIBRARIES} ${OpenCV_LIBS} spdlog::spdlog)

# Draws assets/models/<class>.png (the init points and their order, for the operator page).
add_executable(evb_make_model_pictures tools/make_model_pictures.cpp)
evb_warnings(evb_make_model_pictures)
target_link_libraries(evb_make_model_pictures PRIVATE evb_perception ${OpenCV_LIBS})
