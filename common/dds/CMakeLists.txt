# The topic table (names, types, QoS recipes, roles) and the security documents written from
# it: pure C++, also used by the CLI.
add_library(coteach_topic_table STATIC src/topic_table.cpp src/security_documents.cpp)
target_include_directories(coteach_topic_table PUBLIC include)

# DDS plumbing shared by every service: the one participant factory (transports, discovery),
# QoS recipes, topic names, typed writer/reader helpers.
add_library(coteach_dds STATIC
  src/network.cpp
  src/participant.cpp
  src/qos.cpp
)
target_include_directories(coteach_dds PUBLIC include)
target_link_libraries(coteach_dds PUBLIC coteach_topic_table coteach_msgs fastrtps fastcdr)
