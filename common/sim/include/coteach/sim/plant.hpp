#pragma once
// Closed-loop excavator plant for simulated operators: joystick deflections in, joint motion and
// truck-loading events out. Pure C++, deterministic, no I/O.
//
// Joint velocity [rad/s] = sign * deflection * max_velocity (the robot's control pattern),
// followed by a first-order hydraulic lag; positions integrate at the robot's sample rate and
// stop at the joint limits. The task is judged from forward kinematics of the joint positions:
//  - digging: the bucket fills while the tool is in the dig zone (horizontal distance to the
//    pile centre <= dig_radius, height above the pile <= dig_height) and the bucket curls
//    (bucket joint velocity < 0); once the curl inside the zone adds up to fill_curl [rad] the
//    bucket is loaded (event kPickup). Leaving the zone before that spills the partial fill.
//  - releasing: a loaded bucket releases its load once the bucket joint has opened by dump_open
//    [rad] from its most curled angle since the pickup. Over the truck bed (tool inside the bed
//    rectangle, in the truck's radial frame, and not below the bed) that is a dump (event kDump,
//    dump height = tool z - bed z [m]); anywhere else a spill (event kSpill). There is no collision
//    model: the tool may pass through the bed.
#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::sim {

struct PlantParams {
  double hydraulic_lag = 0.08;    ///< [s] time constant of the joint velocity response
  double dig_radius = 0.14;       ///< [m] horizontal reach of the dig zone around the pile centre
  double dig_height = 0.07;       ///< [m] highest tool point above the pile that still digs
  double fill_curl = 0.3;         ///< [rad] bucket curl inside the dig zone that fills the bucket
  double dump_open = 0.3;         ///< [rad] bucket opening from its most curled angle that releases
  double bed_half_length = 0.09;  ///< [m] truck bed half extent along the truck's radial axis
  double bed_half_width = 0.07;   ///< [m] half extent across it
};

enum class PlantEvent { kNone, kPickup, kDump, kSpill };

/// A truck-loading configuration: pile (z = ground) and truck (z = bed height) positions in the
/// base frame, and the start joint positions [rad].
struct TruckTask {
  Eigen::Vector3d pile = Eigen::Vector3d::Zero();
  Eigen::Vector3d truck = Eigen::Vector3d::Zero();
  Eigen::VectorXd start;
  std::vector<TaskObject> objects() const;  ///< {pile, truck}, the policy's object order
};

/// The task judge on its own, fed with joint positions (usable on recorded trajectories).
class TruckMonitor {
 public:
  TruckMonitor(const RobotModel& robot, const PlantParams& params);
  void reset(const TruckTask& task);
  /// One sample: joint positions [rad] and bucket joint velocity [rad/s], sample period dt [s].
  PlantEvent update(const double* q, double bucket_velocity, double dt);

  const Pose& pose() const { return pose_; }
  bool loaded() const { return loaded_; }
  double fill() const { return fill_; }  ///< [rad] curl accumulated in the dig zone
  double last_dump_height() const { return dump_height_; }  ///< [m] of the last kDump / kSpill
  bool in_dig_zone() const;
  bool over_bed() const;  ///< tool inside the bed rectangle (any height)

 private:
  const RobotModel& robot_;
  PlantParams params_;
  TruckTask task_;
  Pose pose_ = Pose::Zero();
  bool loaded_ = false;
  double fill_ = 0.0;
  double most_curled_ = 0.0;  // [rad] bucket angle since the pickup
  double dump_height_ = 0.0;
  std::size_t bucket_ = 3;  // joint whose curl fills the bucket (the last joint)
};

class ExcavatorPlant {
 public:
  /// robot must have the named control pattern; throws std::invalid_argument otherwise.
  ExcavatorPlant(const RobotModel& robot, const std::string& pattern, const PlantParams& params);

  void reset(const TruckTask& task);
  /// One sample period with these stick deflections (one per axis of the pattern, in [-1, 1]).
  PlantEvent step(const double* deflection);

  double time() const { return time_; }  ///< [s] since reset
  const Eigen::VectorXd& position() const { return q_; }
  const Eigen::VectorXd& velocity() const { return v_; }
  const Pose& pose() const { return monitor_.pose(); }
  const TruckMonitor& monitor() const { return monitor_; }
  double sample_period() const { return dt_; }
  const ControlPattern& pattern() const { return *pattern_; }
  const RobotModel& robot() const { return robot_; }
  const TruckTask& task() const { return task_; }

 private:
  const RobotModel& robot_;
  const ControlPattern* pattern_;
  PlantParams params_;
  TruckTask task_;
  TruckMonitor monitor_;
  double dt_ = 0.04;
  double time_ = 0.0;
  Eigen::VectorXd q_, v_;
};

}  // namespace coteach::sim
