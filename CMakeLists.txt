cmake_minimum_required(VERSION 3.25)
project(coteach VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Coverage build type (tests/coverage/run.sh, docs/testing.md): gcov instrumentation; -O1 keeps
# the simulation-heavy tests fast while line attribution stays usable.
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
add_subdirectory(idl)
add_subdirectory(common/dds)
add_subdirectory(common/wire)
add_subdirectory(common/app)
add_subdirectory(services/policy_server)
add_subdirectory(services/sim_node)
add_subdirectory(services/trainer)
add_subdirectory(services/display)
add_subdirectory(services/ingest)
add_subdirectory(services/segmenter)

# For tests and benches that launch the real binaries as processes: their paths as
# COTEACH_*_EXE definitions (and COTEACH_SOURCE_DIR), and a build dependency on them.
function(coteach_uses_service_binaries target)
  target_compile_definitions(${target} PRIVATE
    COTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    COTEACH_CLI_EXE="$<TARGET_FILE:coteach>"
    COTEACH_POLICY_SERVER_EXE="$<TARGET_FILE:coteach-policy-server>"
    COTEACH_SIM_EXE="$<TARGET_FILE:coteach-sim>"
    COTEACH_TRAINER_EXE="$<TARGET_FILE:coteach-trainer>"
    COTEACH_DISPLAY_EXE="$<TARGET_FILE:coteach-display>"
    COTEACH_INGEST_EXE="$<TARGET_FILE:coteach-ingest>"
    COTEACH_SEGMENTER_EXE="$<TARGET_FILE:coteach-segmenter>")
  add_dependencies(${target} coteach coteach-policy-server coteach-sim coteach-trainer
    coteach-display coteach-ingest coteach-segmenter)
endfunction()

if(COTEACH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(tests/dds)
endif()
if(COTEACH_BUILD_BENCH)
  add_subdirectory(bench)
endif()
