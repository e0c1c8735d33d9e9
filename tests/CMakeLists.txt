find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file (tests/unit/test_<unit>.cpp), so one broken unit does not hide
# the others. Test data lives in tests/data; COTEACH_SOURCE_DIR points at the repository.
file(GLOB unit_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
foreach(src IN LISTS unit_tests)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  if(name MATCHES "^test_core_")
    target_link_libraries(${name} PRIVATE coteach_core GTest::gtest_main)  # pure algorithms only
  else()
    target_link_libraries(${name} PRIVATE coteach_sim coteach_io coteach_core GTest::gtest_main)
  endif()
  target_compile_definitions(${name} PRIVATE
    COTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" COTEACH_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
endforeach()

# Command-line tests run the real `coteach` binary on files (tests/cli/*.sh).
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_*.sh)
foreach(script IN LISTS cli_tests)
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${script} $<TARGET_FILE:coteach> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS cli TIMEOUT 300)
endforeach()
foreach(t IN ITEMS test_study_stats test_study_metrics test_study_run test_study_live
    test_study_rehearsal)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE coteach_study)
  endif()
endforeach()

# Operator display tier: view unit tests, simulator joystick bench, browser tests.
add_subdirectory(browser)
