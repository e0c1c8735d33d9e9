# Ingest: lossless demo stream + task configuration -> demonstration CSVs and manifest.
add_library(coteach_ingest STATIC ingest_node.cpp ingest_config.cpp dataset_keeper.cpp journal.cpp)
target_include_directories(coteach_ingest PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coteach_ingest PUBLIC coteach_app coteach_wire coteach_dds coteach_io coteach_core
  nlohmann_json::nlohmann_json)

add_executable(coteach-ingest main.cpp)
target_link_libraries(coteach-ingest PRIVATE coteach_ingest)
