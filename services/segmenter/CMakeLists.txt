# Segmenter: dataset manifest -> segmentation model + per-demo segments on DDS.
add_library(coteach_segmenter STATIC segmenter_node.cpp segmenter_config.cpp dataset_collector.cpp)
target_include_directories(coteach_segmenter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(coteach_segmenter PUBLIC coteach_app coteach_wire coteach_dds coteach_io coteach_core)

add_executable(coteach-segmenter main.cpp)
target_link_libraries(coteach-segmenter PRIVATE coteach_segmenter)
