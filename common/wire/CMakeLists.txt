# Message conversion: core and io types to and from the IDL message types (docs/topics.md), the
# demo streams' framing and reassembly, and the one builder of each message that more than one
# process sends. No DDS entities, no process harness.
add_library(coteach_wire STATIC
  src/training.cpp
  src/demo_stream.cpp
  src/serving.cpp
)
target_include_directories(coteach_wire PUBLIC include)
target_link_libraries(coteach_wire PUBLIC coteach_msgs coteach_io coteach_core)
