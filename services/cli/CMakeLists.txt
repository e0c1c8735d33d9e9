# The offline `coteach` command: simulate, segment, train, instruct, evaluate, inspect, calibrate.
add_executable(coteach main.cpp commands.cpp study_command.cpp rehearse_command.cpp
  security_command.cpp subprocess.cpp)
target_link_libraries(coteach PRIVATE coteach_sim coteach_io coteach_core CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(coteach PRIVATE COTEACH_DEFAULT_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
target_link_libraries(coteach PRIVATE coteach_study coteach_topic_table)
