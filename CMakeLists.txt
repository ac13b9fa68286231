# evbsort: one library per module, the evbsort executable, the benchmarks and the tests.
cmake_minimum_required(VERSION 3.25)
project(evbsort VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # Simulation, ray tracing and planning are unusable without optimisation; keep asserts and symbols.
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG")

option(EVB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(EVB_BUILD_TESTS "Build the GoogleTest suites" ON)

option(EVB_FUZZ "Build the fuzz harnesses for libFuzzer (clang only; scripts/fuzz sets it)" OFF)

if(EVB_SANITIZE)
  # -O1, as the sanitizers' authors advise: it keeps their reports exact, and the sanitizer build
  # compiles about a quarter faster than at -O2 (it is CI's longest step).
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g1 -DNDEBUG")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(EVB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "EVB_FUZZ needs clang (libFuzzer): CXX=clang++-14 cmake -DEVB_FUZZ=ON ...")
  endif()
  # Coverage for libFuzzer and both sanitizers on everything built; the harnesses add the
  # fuzzer's main at link time (tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Flags for our own targets only (third-party headers are included as SYSTEM).
function(evb_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Simbody REQUIRED)
find_package(ompl REQUIRED)
find_package(fcl REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(embree 3 REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(nlohmann_json 3 REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
# Groot2 live monitoring: ZeroMQ, and cppzmq's header-only binding of it.
pkg_check_modules(ZMQ REQUIRED IMPORTED_TARGET libzmq)
find_path(CPPZMQ_INCLUDE_DIR zmq.hpp PATHS ${ZMQ_INCLUDE_DIRS} REQUIRED)
find_package(benchmark REQUIRED)
if(EVB_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
# ViSP is found inside perception/ only: its config rewrites CMAKE_CXX_FLAGS (-fopenmp) and
# CMAKE_CXX_STANDARD, which must not leak into the other modules.

# Where the runtime finds assets/ and web/ unless --root / EVBSORT_ROOT says otherwise.
set(EVB_SOURCE_ROOT "${CMAKE_SOURCE_DIR}")

add_subdirectory(bt)
add_subdirectory(sim)
add_subdirectory(perception)
add_subdirectory(planning)
add_subdirectory(bt/skills)
add_subdirectory(server)
# The benchmarks (build/evbsort-bench) measure the modules and the mission's robot (mission::KmrRobot).
add_subdirectory(tests/bench)

if(EVB_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(tests)
endif()
