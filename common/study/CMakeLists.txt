# Simulated teaching study: closed-loop novice sessions, metrics, statistics, report and plots.
find_package(Boost REQUIRED)
add_library(coteach_study STATIC
  src/stats.cpp
  src/metrics.cpp
  src/study.cpp
  src/report.cpp
  src/study_yaml.cpp
  src/live_operator.cpp
  src/rehearsal.cpp
  src/novice_operator.cpp
)
target_include_directories(coteach_study PUBLIC include)
target_link_libraries(coteach_study PUBLIC coteach_sim coteach_core coteach_io Boost::headers
  PRIVATE yaml-cpp)
