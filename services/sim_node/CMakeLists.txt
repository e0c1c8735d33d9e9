# Simulated live robot (replays simulated or recorded demonstrations at the sample rate).
add_library(coteach_sim_node STATIC sim_node.cpp sim_config.cpp sim_wire.cpp)
target_include_directories(coteach_sim_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coteach_sim_node PUBLIC coteach_app coteach_wire coteach_dds coteach_sim coteach_study coteach_io
  coteach_core)

add_executable(coteach-sim main.cpp)
target_link_libraries(coteach-sim PRIVATE coteach_sim_node)
