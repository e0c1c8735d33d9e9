// The backhoe robot, its plant and its rules.
#include <memory>
#include <utility>

#include "coteach/sim/backhoe.hpp"
#include "joint_spec.hpp"

namespace coteach::sim {
namespace {

using detail::make_joint;


}  // namespace

RobotModel backhoe() {
  RobotModel r;
  r.name = "backhoe-compact";
  r.sample_rate = 30.0;
  const Eigen::Vector3d lift_axis(0.0, -1.0, 0.0);  // + raises the link ahead of the joint
  r.joints.push_back(make_joint("swing", Eigen::Vector3d::UnitZ(), {-0.03, 0.0, 0.12}, -2.8, 2.8,
                                0.9, "swing left", "swing right"));
  r.joints.push_back(
      make_joint("boom", lift_axis, {0.06, 0.012, 0.05}, -0.9, 1.2, 0.55, "boom up", "boom down"));
  r.joints.push_back(
      make_joint("arm", lift_axis, {0.30, 0.0, 0.05}, -2.6, -0.45, 0.75, "arm out", "arm in"));
  // About +y: a positive angle turns the tip down and back toward the machine, i.e. curls.
  r.joints.push_back(make_joint("bucket", Eigen::Vector3d::UnitY(), {0.17, 0.0, 0.0}, -1.0, 2.5,
                                1.3, "bucket curl", "bucket dump"));
  r.tool = Eigen::Vector3d(0.08, 0.0, 0.0);

  // Stick x: + = right, y: + = push forward; the same layout an operator of the reference robot
  // knows, so right stick right still dumps, which on this bucket is the negative direction.
  ControlPattern iso;
  iso.name = "iso";  // left stick swing / arm, right stick bucket / boom
  iso.axes = {{"left", "x", 0, -1.0},
              {"left", "y", 2, 1.0},
              {"right", "y", 1, -1.0},
              {"right", "x", 3, -1.0}};
  ControlPattern sae;
  sae.name = "sae";  // left stick swing / boom, right stick bucket / arm
  sae.axes = {{"left", "x", 0, -1.0},
              {"left", "y", 1, -1.0},
              {"right", "y", 2, 1.0},
              {"right", "x", 3, -1.0}};
  r.control_patterns = {iso, sae};
  return r;
}

DragParams backhoe_drag_params() { return DragParams{}; }

PlantParams backhoe_plant_params() {
  PlantParams p;
  p.hydraulic_lag = 0.1;  // [s] a smaller pump, a slightly slower response than the reference
  return p;
}

std::unique_ptr<ExcavatorPlant> make_backhoe_plant(const RobotModel& robot,
                                                   const std::string& pattern) {
  auto judge = std::make_unique<DragJudge>(robot, backhoe_drag_params());
  return std::make_unique<ExcavatorPlant>(robot, pattern, backhoe_plant_params(),
                                          std::move(judge));
}

}  // namespace coteach::sim
