# The offline `coteach` command: simulate, segment, train, instruct, evaluate, inspect, calibrate,
# report.

# `coteach report`'s pure part (what is drawn, and the scripts and page text): a library of its
# own so that its unit test (tests/browser/test_report_data.cpp) links it without the command.
# The operator words come from the display's view (display_view.hpp), not a copy of them.
add_library(coteach_report STATIC report_data.cpp report_render.cpp)
target_include_directories(coteach_report PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coteach_report PUBLIC coteach_core coteach_display)

add_executable(coteach main.cpp commands.cpp study_command.cpp rehearse_command.cpp
  security_command.cpp subprocess.cpp report_command.cpp)
target_link_libraries(coteach PRIVATE coteach_sim coteach_io coteach_core CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(coteach PRIVATE COTEACH_DEFAULT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
target_link_libraries(coteach PRIVATE coteach_study coteach_topic_table coteach_report)
