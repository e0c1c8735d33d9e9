#include "coteach/sim/world.hpp"

#include <stdexcept>
#include <utility>

#include "coteach/sim/backhoe.hpp"
#include "coteach/sim/excavator_sim.hpp"

namespace coteach::sim {
namespace {

// The closures refer to their World's robot (plants keep a reference to it), so each World is
// built in place and the vector never reallocates; moving the vector keeps its elements.
void fill_excavator(World& w, RobotModel robot_model) {
  w.name = "excavator";
  w.robot = std::move(robot_model);
  const RobotModel* robot = &w.robot;
  w.simulate = [robot](const SimOptions& o) { return simulate_truck_loading(*robot, o); };
  w.draw_task = [robot](std::uint64_t seed) { return draw_truck_task(*robot, seed); };
  w.make_plant = [robot](const std::string& pattern) {
    return std::make_unique<ExcavatorPlant>(*robot, pattern, PlantParams{});
  };
  w.description =
      "1/14-scale excavator at 25 Hz, bucket + = dump; scripted phase-plan expert; TruckMonitor "
      "rules (curling in the dig zone fills, opening from the most curled angle releases); "
      "truck on the left";
}

void fill_backhoe(World& w) {
  w.name = "backhoe";
  w.robot = backhoe();
  const RobotModel* robot = &w.robot;
  w.simulate = [](const SimOptions& o) { return simulate_backhoe(o); };
  w.draw_task = [](std::uint64_t seed) { return draw_backhoe_task(seed); };
  w.make_plant = [robot](const std::string& pattern) {
    return make_backhoe_plant(*robot, pattern);
  };
  w.description =
      "compact excavator at 30 Hz, bucket + = curl; closed-loop stick expert; DragJudge rules "
      "(a radial drag fills, an absolute curl retains, the world pitch releases); truck on the "
      "right";
}

const std::vector<World>& worlds() {
  static const std::vector<World> all = [] {
    std::vector<World> v(2);
    fill_excavator(v[0], default_excavator());
    fill_backhoe(v[1]);
    return v;
  }();
  return all;
}

}  // namespace

std::unique_ptr<World> truck_loading_world(const RobotModel& robot) {
  auto w = std::make_unique<World>();
  fill_excavator(*w, robot);
  return w;
}

const World& world(std::string_view name) {
  for (const World& w : worlds()) {
    if (w.name == name) return w;
  }
  std::string known;
  for (const std::string& n : world_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown world '" + std::string(name) + "' (known: " + known + ")");
}

const std::vector<std::string>& world_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const World& w : worlds()) v.push_back(w.name);
    return v;
  }();
  return names;
}

}  // namespace coteach::sim
