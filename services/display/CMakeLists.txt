# Display backend: instructions / joystick / status -> log, JSON snapshot, JSON-lines record.
add_library(coteach_display STATIC display_model.cpp display_node.cpp)
target_include_directories(coteach_display PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coteach_display PUBLIC coteach_app coteach_dds coteach_io
  nlohmann_json::nlohmann_json)

add_executable(coteach-display main.cpp)
target_link_libraries(coteach-display PRIVATE coteach_display)
