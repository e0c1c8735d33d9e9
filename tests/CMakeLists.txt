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
  elseif(name MATCHES "^test_topic_")
    # The topic table and its typed constants; no participant is created.
    target_link_libraries(${name} PRIVATE coteach_dds GTest::gtest_main)
  elseif(name MATCHES "^test_wire_")
    target_link_libraries(${name} PRIVATE coteach_wire coteach_sim GTest::gtest_main)
  else()
    target_link_libraries(${name} PRIVATE coteach_sim coteach_io coteach_core GTest::gtest_main)
  endif()
  if(name MATCHES "^test_io_")
    # The YAML document tree is private to coteach_io (common/io/src/yaml_doc.hpp).
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/common/io/src)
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
  set_tests_properties(cli.${name} PROPERTIES LABELS cli TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
# The site tests' peer: an intruder, or a trainer's identity handing over a policy.
add_executable(coteach-site-peer ${CMAKE_CURRENT_SOURCE_DIR}/site/site_peer.cpp)
target_link_libraries(coteach-site-peer PRIVATE coteach_app coteach_wire CLI11::CLI11
  nlohmann_json::nlohmann_json)
# Site tests (tests/site): hosts as network namespaces inside a private world namespace, every
# service in site mode; root only (skipped otherwise, exit 77). docs/deployment.md, "Site tests".
find_package(Python3 REQUIRED COMPONENTS Interpreter)
file(GLOB site_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/site/test_*.py)
foreach(script IN LISTS site_tests)
  get_filename_component(name ${script} NAME_WE)
  string(REGEX REPLACE "^test_site_" "" name ${name})
  add_test(NAME site.${name} COMMAND ${Python3_EXECUTABLE} ${script} ${PROJECT_BINARY_DIR}
           ${PROJECT_SOURCE_DIR})
  set_tests_properties(site.${name} PROPERTIES LABELS site TIMEOUT 300 SKIP_RETURN_CODE 77
    ENVIRONMENT_MODIFICATION "ROS_DISCOVERY_SERVER=unset:;FASTRTPS_DEFAULT_PROFILES_FILE=unset:")
endforeach()
# The site demo (deploy/site-demo.sh without its build step): training on server, serving in
# the cab, a guided novice on the robot, an intruder refused; its own checks decide.
add_test(NAME site.demo COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/deploy/site_demo.py
         ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(site.demo PROPERTIES LABELS site TIMEOUT 300 SKIP_RETURN_CODE 77
  ENVIRONMENT_MODIFICATION "ROS_DISCOVERY_SERVER=unset:;FASTRTPS_DEFAULT_PROFILES_FILE=unset:")
# Hostile-input corpus (tests/hostile/run_hostile.py): every kind of bad input, generated at run
# time, against the real binaries under a wall-clock and a memory bound.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME cli.hostile_input
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/hostile/run_hostile.py cli
          $<TARGET_FILE:coteach> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli.hostile_input PROPERTIES LABELS cli TIMEOUT 120
  ENVIRONMENT_MODIFICATION "COTEACH_INPUT_LIMITS=unset:")
# The services' --config: every bad configuration exits 2 before any DDS participant exists.
add_test(NAME dds.hostile_configs
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/hostile/run_hostile.py services
          ${PROJECT_BINARY_DIR}/services ${PROJECT_SOURCE_DIR})
set_tests_properties(dds.hostile_configs PROPERTIES LABELS dds TIMEOUT 120
  ENVIRONMENT_MODIFICATION "COTEACH_INPUT_LIMITS=unset:;ROS_DISCOVERY_SERVER=unset:;FASTRTPS_DEFAULT_PROFILES_FILE=unset:")

# Hostile wire input (tests/dds/test_wire_hostile.cpp): the policy server, ingest and display
# as processes on loopback, fed malformed samples; each must keep serving. Runs with the other
# DDS tests, in their run directory.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WIRE_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_executable(test_wire_hostile ${CMAKE_CURRENT_SOURCE_DIR}/dds/test_wire_hostile.cpp)
target_link_libraries(test_wire_hostile PRIVATE coteach_app coteach_wire coteach_sim nlohmann_json::nlohmann_json
  PkgConfig::WIRE_HTTPLIB GTest::gtest_main)
coteach_uses_service_binaries(test_wire_hostile)
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/tests/dds/run)
gtest_discover_tests(test_wire_hostile WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/tests/dds/run
  DISCOVERY_TIMEOUT 30 PROPERTIES LABELS dds TIMEOUT 120
  ENVIRONMENT_MODIFICATION "ROS_DISCOVERY_SERVER=unset:;FASTRTPS_DEFAULT_PROFILES_FILE=unset:")

foreach(t IN ITEMS test_study_stats test_study_metrics test_study_run test_study_live
    test_study_rehearsal test_sim_operators)
  if(TARGET ${t})
    target_link_libraries(${t} PRIVATE coteach_study)
  endif()
endforeach()

# The policy server's hot-swap rules (services/policy_server/policy_switch.*): no DDS
# participant, so unit tier; its trained policies are the policy server tests' fixture.
target_link_libraries(test_policy_switch PRIVATE coteach_policy_server)
target_include_directories(test_policy_switch PRIVATE ${PROJECT_SOURCE_DIR}/tests/dds)

# Operator display tier: view unit tests and browser tests.
add_subdirectory(browser)

# Mutation check (docs/testing.md): a small fixed subset of tests/mutation/mutants.txt, each
# built in a scratch copy of the core under the build tree (unoptimised: it compiles fastest) and
# run against the rule tests (tests/unit/test_core_rules_*.cpp); every one must be killed. The
# whole list runs on demand: tests/mutation/run.sh.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME mutation.core_subset
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/mutation/mutate.py --scope core
          --opt=-O0 --core-tests test_core_rules_* --scratch ${CMAKE_BINARY_DIR}/mutation-subset
          --min-score 100
          --only eta-log-odds-inverted,merge-length-tie-reversed,erroneous-rule-disabled,hysteresis-sign-flipped,top3-scored-as-top2)
set_tests_properties(mutation.core_subset PROPERTIES LABELS mutation TIMEOUT 900 PROCESSORS 2)
