# The core and its own unit tests (tests/unit/test_core_*.cpp) as a project of their own: what
# `tests/coverage/run.sh --core` measures when the whole unit tier is not wanted (a few minutes
# to build instead of the full tree).
cmake_minimum_required(VERSION 3.25)
project(coteach_core_coverage LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# project() leaves an empty cache entry for a custom build type: fill it unless set.
if(NOT CMAKE_CXX_FLAGS_COVERAGE)
  set(CMAKE_CXX_FLAGS_COVERAGE "-O1 -g --coverage -fprofile-update=atomic" CACHE STRING
    "C++ flags of the Coverage build type" FORCE)
endif()
foreach(kind EXE SHARED)
  if(NOT CMAKE_${kind}_LINKER_FLAGS_COVERAGE)
    set(CMAKE_${kind}_LINKER_FLAGS_COVERAGE "--coverage" CACHE STRING
      "Linker flags of the Coverage build type" FORCE)
  endif()
endforeach()
add_compile_options(-Wall -Wextra)
get_filename_component(root ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
include(GoogleTest)
enable_testing()
add_subdirectory(${root}/common/core core)
file(GLOB core_tests CONFIGURE_DEPENDS ${root}/tests/unit/test_core_*.cpp)
foreach(src IN LISTS core_tests)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE coteach_core GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE COTEACH_SOURCE_DIR="${root}"
    COTEACH_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
endforeach()
