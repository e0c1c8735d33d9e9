# File formats: robot description, demonstration CSV, dataset manifest, policy file, atomic writes.
add_library(coteach_io STATIC
  src/error.cpp
  src/atomic_file.cpp
  src/hash.cpp
  src/robot_yaml.cpp
  src/demo_csv.cpp
  src/manifest.cpp
  src/policy_yaml.cpp
)
target_include_directories(coteach_io PUBLIC include)
# libyaml builds the document tree the readers use (src/yaml_doc.cpp); yaml-cpp remains for the
# shape check of service configs, which common/app reads with yaml-cpp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBYAML REQUIRED IMPORTED_TARGET yaml-0.1)
target_link_libraries(coteach_io PUBLIC coteach_core PRIVATE yaml-cpp PkgConfig::LIBYAML
  OpenSSL::Crypto)
target_sources(coteach_io PRIVATE src/params_yaml.cpp src/labels_csv.cpp src/text_file.cpp
  src/input_file.cpp src/yaml_doc.cpp)
