# DDS tests: loopback only, one unique domain per test (test_dds_util.hpp), environment that Fast
# DDS would read cleared, run in a directory without DEFAULT_FASTRTPS_PROFILES.xml.
find_package(GTest REQUIRED)
include(GoogleTest)

set(dds_test_dir ${CMAKE_CURRENT_BINARY_DIR}/run)
file(MAKE_DIRECTORY ${dds_test_dir})
set(dds_test_env "ROS_DISCOVERY_SERVER=unset:;FASTRTPS_DEFAULT_PROFILES_FILE=unset:")

add_executable(test_dds_pubsub test_dds_pubsub.cpp)
target_link_libraries(test_dds_pubsub PRIVATE coteach_dds GTest::gtest_main)
gtest_discover_tests(test_dds_pubsub WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds TIMEOUT 60 ENVIRONMENT_MODIFICATION "${dds_test_env}"
  RESOURCE_LOCK dds_pubsub_domains)

# DDS Security on loopback, with a site made by the real `coteach security` command.
add_executable(test_dds_security test_dds_security.cpp)
target_link_libraries(test_dds_security PRIVATE coteach_dds GTest::gtest_main)
target_compile_definitions(test_dds_security PRIVATE COTEACH_CLI_EXE="$<TARGET_FILE:coteach>")
add_dependencies(test_dds_security coteach)
gtest_discover_tests(test_dds_security WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds TIMEOUT 90 ENVIRONMENT_MODIFICATION "${dds_test_env}")

add_executable(test_service_loop test_service_loop.cpp)
target_link_libraries(test_service_loop PRIVATE coteach_app GTest::gtest_main)
gtest_discover_tests(test_service_loop WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds TIMEOUT 60 ENVIRONMENT_MODIFICATION "${dds_test_env}")

add_executable(test_app_config test_app_config.cpp)
target_link_libraries(test_app_config PRIVATE coteach_app GTest::gtest_main)
gtest_discover_tests(test_app_config WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds TIMEOUT 30 ENVIRONMENT_MODIFICATION "${dds_test_env}")

# The policy server's per-robot answers and its validator thread: no DDS traffic.
add_executable(test_policy_sessions test_policy_sessions.cpp)
target_link_libraries(test_policy_sessions PRIVATE coteach_policy_server coteach_sim
  GTest::gtest_main)
gtest_discover_tests(test_policy_sessions WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 120 ENVIRONMENT_MODIFICATION "${dds_test_env}")

# Ingest's dataset decisions (store, revisions, publication queue) on a temporary directory.
add_executable(test_ingest_keeper test_ingest_keeper.cpp)
target_link_libraries(test_ingest_keeper PRIVATE coteach_ingest coteach_sim GTest::gtest_main)
gtest_discover_tests(test_ingest_keeper WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 60 ENVIRONMENT_MODIFICATION "${dds_test_env}")

# The trainer's publish gate: rehearsals in a simulated world, no DDS traffic.
add_executable(test_publish_gate test_publish_gate.cpp)
target_link_libraries(test_publish_gate PRIVATE coteach_trainer coteach_sim GTest::gtest_main)
gtest_discover_tests(test_publish_gate WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 300 ENVIRONMENT_MODIFICATION "${dds_test_env}")

# Bench: the real service binaries as processes.
add_executable(test_bench_services test_bench_services.cpp)
target_link_libraries(test_bench_services PRIVATE coteach_policy_server coteach_sim_node coteach_sim
  nlohmann_json::nlohmann_json GTest::gtest_main)
coteach_uses_service_binaries(test_bench_services)
gtest_discover_tests(test_bench_services WORKING_DIRECTORY ${dds_test_dir}
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds TIMEOUT 180 ENVIRONMENT_MODIFICATION "${dds_test_env}"
  RESOURCE_LOCK dds_bench_instructions)

# Bench: the training pipeline (ingest, segmenter, trainer) against offline training, kill -9.
add_executable(test_bench_pipeline test_bench_pipeline.cpp)
target_link_libraries(test_bench_pipeline PRIVATE coteach_app coteach_wire coteach_sim GTest::gtest_main)
coteach_uses_service_binaries(test_bench_pipeline)
gtest_discover_tests(test_bench_pipeline WORKING_DIRECTORY ${dds_test_dir}
  DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds TIMEOUT 240 ENVIRONMENT_MODIFICATION "${dds_test_env}")

# The simulator's joystick topic: the real coteach-sim as a child process (domains 208-209, in
# the display tier's range of test_dds_util.hpp).
add_executable(test_sim_joystick test_sim_joystick.cpp)
target_link_libraries(test_sim_joystick PRIVATE coteach_sim_node coteach_io GTest::gtest_main)
target_compile_definitions(test_sim_joystick PRIVATE COTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  COTEACH_SIM_EXE="$<TARGET_FILE:coteach-sim>")
add_dependencies(test_sim_joystick coteach-sim)
gtest_discover_tests(test_sim_joystick WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds TIMEOUT 60 ENVIRONMENT_MODIFICATION "${dds_test_env}")

add_executable(test_service_configs test_service_configs.cpp)
target_link_libraries(test_service_configs PRIVATE coteach_policy_server coteach_sim_node
  coteach_trainer coteach_display coteach_ingest coteach_segmenter GTest::gtest_main)
target_compile_definitions(test_service_configs PRIVATE COTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  COTEACH_CLI_EXE="$<TARGET_FILE:coteach>")
add_dependencies(test_service_configs coteach)
gtest_discover_tests(test_service_configs WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS dds TIMEOUT 30 ENVIRONMENT_MODIFICATION "${dds_test_env}")

# The segmenter's and trainer's collectors: pure bookkeeping, no DDS traffic.
add_executable(test_dataset_collector test_dataset_collector.cpp)
target_link_libraries(test_dataset_collector PRIVATE coteach_segmenter coteach_sim GTest::gtest_main)
gtest_discover_tests(test_dataset_collector WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 30 ENVIRONMENT_MODIFICATION "${dds_test_env}")
add_executable(test_segment_collector test_segment_collector.cpp)
target_link_libraries(test_segment_collector PRIVATE coteach_trainer coteach_sim GTest::gtest_main)
gtest_discover_tests(test_segment_collector WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
  PROPERTIES LABELS unit TIMEOUT 30 ENVIRONMENT_MODIFICATION "${dds_test_env}")

# Pure parts of the services, one file per source unit: no DDS traffic.
foreach(pair IN ITEMS "test_display_model:coteach_display" "test_instruction_wire:coteach_policy_server"
                      "test_policy_store:coteach_app" "test_ingest_journal:coteach_ingest")
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 name)
  list(GET pair 1 lib)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${lib} coteach_sim GTest::gtest_main)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${dds_test_dir} DISCOVERY_TIMEOUT 30
    PROPERTIES LABELS dds TIMEOUT 30 ENVIRONMENT_MODIFICATION "${dds_test_env}")
endforeach()

# Leak detector: the loopback round trip and a real policy-server + simulator bench, run in a
# private network namespace; not one packet may leave through its non-loopback interface.
# Shares domains (and thus /dev/shm port files) with the tests it reruns: RESOURCE_LOCK.
add_test(NAME dds.network_leak.pubsub
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_network_leak.sh $<TARGET_FILE:test_dds_pubsub>
          DdsPubSub.LoopbackRoundTripReliable:DdsPubSub.LatestValueReachesLateJoiner)
add_test(NAME dds.network_leak.bench
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_network_leak.sh
          $<TARGET_FILE:test_bench_services> BenchTest.InstructionsEqualOfflineInstructor)
# The demo: every service as a process, end to end, inside the same leak detector.
add_test(NAME dds.network_leak.demo
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_network_leak.sh --command
          bash ${CMAKE_CURRENT_SOURCE_DIR}/test_demo.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(dds.network_leak.demo PROPERTIES
  LABELS dds TIMEOUT 300 SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${dds_test_dir}
  ENVIRONMENT_MODIFICATION "${dds_test_env}")
set_tests_properties(dds.network_leak.pubsub dds.network_leak.bench PROPERTIES
  LABELS dds TIMEOUT 120 SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${dds_test_dir}
  ENVIRONMENT_MODIFICATION "${dds_test_env}")
set_tests_properties(dds.network_leak.pubsub PROPERTIES RESOURCE_LOCK dds_pubsub_domains)
set_tests_properties(dds.network_leak.bench PROPERTIES RESOURCE_LOCK dds_bench_instructions)
