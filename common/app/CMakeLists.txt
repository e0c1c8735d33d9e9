# What every service process shares: run/stop application base, signal handling, typed YAML
# configuration with unknown-key rejection, the standard command line, logging setup, the
# service loop, status heartbeats and the policy store. Message conversion is coteach_wire.
add_library(coteach_app STATIC
  src/application.cpp
  src/config.cpp
  src/status.cpp
  src/service_loop.cpp
  src/policy_store.cpp
)
target_include_directories(coteach_app PUBLIC include ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(coteach_app PUBLIC coteach_dds coteach_io coteach_core yaml-cpp spdlog::spdlog
  PRIVATE CLI11::CLI11)
