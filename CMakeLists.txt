cmake_minimum_required(VERSION 3.25)
project(coteach VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra -Werror)
# GCC 12 reports false positives inside std::string (-Wrestrict, GCC bug 105329) and Eigen's
# aligned_free (-Wuse-after-free) once inlined; they must not fail the build.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict -Wno-use-after-free)
endif()

option(COTEACH_BUILD_TESTS "Build the test suite" ON)
option(COTEACH_BUILD_BENCH "Build the benchmarks" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED)

configure_file(common/version.hpp.in ${CMAKE_BINARY_DIR}/generated/coteach/version.hpp @ONLY)

add_subdirectory(common/core)
add_subdirectory(common/io)
add_subdirectory(common/sim)
add_subdirectory(common/study)
add_subdirectory(services/cli)

if(COTEACH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(COTEACH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
