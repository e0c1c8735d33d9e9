# Display backend: instructions / joystick / status -> operator page (HTTP + Server-Sent Events),
# log, JSON snapshot, JSON-lines record.
# HTTP: Boost.Beast on Boost.Asio (header-only, Debian libboost-dev).
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

# The page (services/display/web) becomes a C++ source at build time: no files or downloads at
# run time.
set(display_web_files index.html app.js style.css)
set(display_web_sources)
foreach(f IN LISTS display_web_files)
  list(APPEND display_web_sources ${CMAKE_CURRENT_SOURCE_DIR}/web/${f})
endforeach()
set(display_web_cpp ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
add_custom_command(
  OUTPUT ${display_web_cpp}
  COMMAND ${CMAKE_COMMAND} -DSRC_DIR=${CMAKE_CURRENT_SOURCE_DIR}/web
          "-DFILES=${display_web_files}" -DOUT=${display_web_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  DEPENDS ${display_web_sources} ${CMAKE_CURRENT_SOURCE_DIR}/embed_web.cmake
  COMMENT "Embedding the operator page"
  VERBATIM)

add_library(coteach_display STATIC display_model.cpp display_view.cpp display_connection.cpp
  display_http.cpp
  display_config.cpp display_node.cpp ${display_web_cpp})
target_include_directories(coteach_display PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coteach_display PUBLIC coteach_app coteach_dds coteach_io
  nlohmann_json::nlohmann_json PRIVATE Boost::boost Threads::Threads)

add_executable(coteach-display main.cpp)
target_link_libraries(coteach-display PRIVATE coteach_display)
