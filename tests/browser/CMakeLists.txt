# Operator display tier (docs/display.md): the view logic without a browser (unit) and browser
# tests: the real coteach-display serving its page to a headless Debian Chromium driven by
# playwright-core, fed over loopback DDS by coteach-display-feeder (browser). DDS domains 140-159,
# one per case (tests/dds/test_dds_util.hpp lists every range).
find_package(GTest REQUIRED)
include(GoogleTest)

set(display_test_env "ROS_DISCOVERY_SERVER=unset:;FASTRTPS_DEFAULT_PROFILES_FILE=unset:")
set(display_test_dir ${CMAKE_CURRENT_BINARY_DIR}/run)
file(MAKE_DIRECTORY ${display_test_dir})

add_executable(test_display_view test_display_view.cpp)
target_link_libraries(test_display_view PRIVATE coteach_display coteach_io GTest::gtest_main)
target_compile_definitions(test_display_view PRIVATE COTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_display_view DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

# Test tool: publishes scripted instructions and joystick samples (commands on stdin).
add_executable(coteach-display-feeder display_feeder.cpp)
target_link_libraries(coteach-display-feeder PRIVATE coteach_app coteach_dds
  nlohmann_json::nlohmann_json)

# Browser tests: one per mode, plus stale banner, reconnect, update rate, browser joystick.
# Missing node, chromium or playwright-core (deploy/test.sh installs them) fails the tests with
# a message; nothing is skipped silently.
find_program(COTEACH_NODE node)
set(browser_cases bars circles none stale reconnect rate input layout connection guidance http
  grayscale restart flood)
set(browser_domain 140)
foreach(case IN LISTS browser_cases)
  if(COTEACH_NODE)
    add_test(NAME browser.${case}
      COMMAND ${COTEACH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/display.test.js
              --case ${case} --domain ${browser_domain}
              --display $<TARGET_FILE:coteach-display>
              --feeder $<TARGET_FILE:coteach-display-feeder>
              --robot ${PROJECT_SOURCE_DIR}/config/robots/excavator.yaml
              --out ${CMAKE_CURRENT_BINARY_DIR}/out/${case}
              --coteach $<TARGET_FILE:coteach>
              --policy-server $<TARGET_FILE:coteach-policy-server>
              --sim $<TARGET_FILE:coteach-sim>
              --docs-images ${PROJECT_SOURCE_DIR}/docs/images)
  else()
    add_test(NAME browser.${case} COMMAND sh -c
      "echo 'browser tests need node (Debian nodejs; deploy/test.sh installs it)' >&2; exit 1")
  endif()
  # One browser at a time (each is a Chromium plus two processes on 2 cores).
  set_tests_properties(browser.${case} PROPERTIES LABELS browser TIMEOUT 60
    WORKING_DIRECTORY ${display_test_dir} ENVIRONMENT_MODIFICATION "${display_test_env}"
    RESOURCE_LOCK coteach_browser)
  math(EXPR browser_domain "${browser_domain} + 1")
endforeach()
# The update rate is measured in the page: nothing else of the suite runs meanwhile.
set_tests_properties(browser.rate PROPERTIES PROCESSORS 2)

# `coteach report` (docs/report.md): its data preparation and page text without programs or a
# browser (unit), and the written page in Chromium: it loads with no console error and makes no
# request outside 127.0.0.1 (browser.report; served from a loopback HTTP server in the test).
add_executable(test_report_data test_report_data.cpp)
target_link_libraries(test_report_data PRIVATE coteach_report coteach_sim coteach_io
  GTest::gtest_main)
target_compile_definitions(test_report_data PRIVATE COTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(test_report_data DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
if(COTEACH_NODE)
  add_test(NAME browser.report
    COMMAND ${COTEACH_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/report.test.js
            --coteach $<TARGET_FILE:coteach>
            --out ${CMAKE_CURRENT_BINARY_DIR}/out/report)
else()
  add_test(NAME browser.report COMMAND sh -c
    "echo 'browser tests need node (Debian nodejs; deploy/test.sh installs it)' >&2; exit 1")
endif()
set_tests_properties(browser.report PROPERTIES LABELS browser TIMEOUT 90
  WORKING_DIRECTORY ${display_test_dir} ENVIRONMENT_MODIFICATION "${display_test_env}"
  RESOURCE_LOCK coteach_browser)
