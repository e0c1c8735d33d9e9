#pragma once
// Simulated worlds by name: a robot, the expert that demonstrates on it, the distribution of
// task placements and the plant (dynamics + task judge) a simulated operator drives. Callers
// that pick the world by name (the CLI, tests that check generalisation) go through here;
// docs/worlds.md describes the worlds.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "coteach/core/robot.hpp"
#include "coteach/sim/plant.hpp"
#include "coteach/sim/scripted_expert.hpp"

namespace coteach::sim {

struct World {
  std::string name;
  RobotModel robot;
  /// Expert demonstrations with ground truth on `robot`.
  std::function<SimulatedDataset(const SimOptions&)> simulate;
  /// A task placement and start pose from the demos' distribution, deterministic in the seed.
  std::function<TruckTask(std::uint64_t)> draw_task;
  /// A plant for `robot` with this control pattern and the world's task judge; the plant refers
  /// to this World's robot. Throws std::invalid_argument for an unknown pattern.
  std::function<std::unique_ptr<ExcavatorPlant>(const std::string& pattern)> make_plant;
  std::string description;
};

/// The world of that name: "excavator" (default_excavator(), the scripted expert, TruckMonitor
/// with default PlantParams, the study's placements) or "backhoe" (backhoe.hpp). The worlds are
/// built once and live until the program ends. Throws std::invalid_argument naming the unknown
/// world and the known ones.
const World& world(std::string_view name);

/// The "excavator" world's expert, placements and rules for another excavator-like robot
/// (excavator_geometry must accept it; the expert throws otherwise). Heap-allocated because the
/// closures refer to the World's own robot.
std::unique_ptr<World> truck_loading_world(const RobotModel& robot);

/// Names of the known worlds, in a fixed order.
const std::vector<std::string>& world_names();

}  // namespace coteach::sim
