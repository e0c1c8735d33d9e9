# Excavator simulator and scripted expert (pure C++, no I/O beyond the writer).
add_library(coteach_sim STATIC
  src/random.cpp
  src/excavator_sim.cpp
  src/phase_solver.cpp
  src/trajectory.cpp
  src/scripted_expert.cpp
  src/generic_expert.cpp
  src/dataset_writer.cpp
  src/plant.cpp
  src/novice.cpp
  src/numeric_ik.cpp
  src/drag_judge.cpp
  src/backhoe_robot.cpp
  src/backhoe_expert.cpp
  src/world.cpp
  src/operators.cpp
)
target_include_directories(coteach_sim PUBLIC include)
target_link_libraries(coteach_sim PUBLIC coteach_core coteach_io)
