# Pure algorithms: no DDS, no YAML, no file I/O. Eigen only.
add_library(coteach_core STATIC
  src/robot.cpp
  src/primitive.cpp
  src/segmentation.cpp
  src/dpmeans.cpp
  src/dpmirl.cpp
  src/bnirl.cpp
  src/policy.cpp
  src/inference.cpp
  src/evaluation.cpp
)
target_include_directories(coteach_core PUBLIC include ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(coteach_core PUBLIC Eigen3::Eigen)
