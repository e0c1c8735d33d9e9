find_package(benchmark REQUIRED)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS bench_sources)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE coteach_sim coteach_io coteach_core benchmark::benchmark)
endforeach()
if(TARGET bench_study)
  target_link_libraries(bench_study PRIVATE coteach_study)
endif()
if(TARGET bench_subgoals)  # DPMIRL and BNIRL side by side; rehearses their policies
  target_link_libraries(bench_subgoals PRIVATE coteach_study)
endif()

# bench_dds: the DDS services as processes (docs/performance.md, "DDS services"); a plain main
# in bench_dds.cpp, one file per measurement (dds_round_trip, dds_hot_swap, dds_memory), the
# report (dds_report) and their shared fixture (dds_fixture.hpp/.cpp). Named dds_*, so the glob
# above does not make executables of them.
if(TARGET bench_dds)
  target_sources(bench_dds PRIVATE dds_fixture.cpp dds_round_trip.cpp dds_hot_swap.cpp
    dds_memory.cpp dds_report.cpp)
  target_link_libraries(bench_dds PRIVATE coteach_policy_server coteach_wire coteach_sim
    nlohmann_json::nlohmann_json CLI11::CLI11)
  target_include_directories(bench_dds PRIVATE ${PROJECT_SOURCE_DIR}/tests/dds)  # ChildProcess
  coteach_uses_service_binaries(bench_dds)
  if(COTEACH_BUILD_TESTS)
    # Smoke run so the bench does not rot: fails on loss or a service that does not start,
    # never on timing. Domains 210-212 (tests/dds/test_dds_util.hpp: 210-219 performance bench).
    add_test(NAME bench.dds_quick COMMAND bench_dds --quick --check --domain-base 210)
    set_tests_properties(bench.dds_quick PROPERTIES LABELS bench TIMEOUT 120
      ENVIRONMENT_MODIFICATION "ROS_DISCOVERY_SERVER=unset:;FASTRTPS_DEFAULT_PROFILES_FILE=unset:"
      RESOURCE_LOCK dds_bench_perf)
  endif()
endif()
