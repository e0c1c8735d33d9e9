# Trainer: dataset manifest -> policy versions in the policy store and on rt/coteach/policy/model.
add_library(coteach_trainer STATIC trainer_node.cpp trainer_config.cpp segment_collector.cpp
  publish_gate.cpp)
target_include_directories(coteach_trainer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# publish_gate.cpp rehearses each version in a simulated world (coteach_study, coteach_sim).
target_link_libraries(coteach_trainer PUBLIC coteach_app coteach_wire coteach_dds coteach_study coteach_sim
  coteach_io coteach_core)

add_executable(coteach-trainer main.cpp)
target_link_libraries(coteach-trainer PRIVATE coteach_trainer)
