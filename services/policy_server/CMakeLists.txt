# Policy server: the pure parts (policy_switch: hot swap; policy_validator: parsing on a thread of
# its own; sessions: per-robot answers around Instructor) and the DDS node around them.
add_library(coteach_policy_server STATIC policy_switch.cpp policy_validator.cpp sessions.cpp
  instruction_wire.cpp policy_server_node.cpp)
target_include_directories(coteach_policy_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coteach_policy_server PUBLIC coteach_app coteach_wire coteach_dds coteach_io coteach_core)

add_executable(coteach-policy-server main.cpp)
target_link_libraries(coteach-policy-server PRIVATE coteach_policy_server)
