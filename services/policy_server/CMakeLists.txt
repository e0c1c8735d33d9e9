# Policy server: the hot-swap logic (policy_switch, pure) and the DDS node around Instructor.
add_library(coteach_policy_server STATIC policy_switch.cpp policy_server_node.cpp)
target_include_directories(coteach_policy_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coteach_policy_server PUBLIC coteach_app coteach_dds coteach_io coteach_core)

add_executable(coteach-policy-server main.cpp)
target_link_libraries(coteach-policy-server PRIVATE coteach_policy_server)
