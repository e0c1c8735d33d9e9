#pragma once
// Closed-loop excavator plant for simulated operators: joystick deflections in, joint motion and
// truck-loading events out. Pure C++, deterministic, no I/O.
//
// Joint velocity [rad/s] = sign * deflection * max_velocity (the robot's control pattern),
// followed by a first-order hydraulic lag; positions integrate at the robot's sample rate and
// stop at the joint limits. A TaskJudge watches the joint motion and says what happened to the
// load; the default judge is TruckMonitor (below), DragJudge (drag_judge.hpp) has other rules.
// TruckMonitor judges from forward kinematics of the joint positions:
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
#include <memory>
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

/// The rules of a truck-loading task, fed one sample at a time with joint positions and
/// velocities; usable inside a plant or on recorded trajectories. Not thread-safe.
class TaskJudge {
 public:
  virtual ~TaskJudge() = default;
  /// New task: empty bucket, pose from task.start when it has the robot's joint count.
  virtual void reset(const TruckTask& task) = 0;
  /// One sample: joint positions q [rad] and velocities qdot [rad/s] (robot.dof() entries
  /// each), sample period dt [s].
  virtual PlantEvent update(const double* q, const double* qdot, double dt) = 0;

  /// Tool pose of the last sample (forward kinematics).
  virtual const Pose& pose() const = 0;
  /// The bucket holds a load (between kPickup and the next kDump / kSpill).
  virtual bool loaded() const = 0;
  /// [m] tool height above the bed at the last kDump / kSpill.
  virtual double last_dump_height() const = 0;
  /// Tool where digging happens (the judge's own dig zone).
  virtual bool in_dig_zone() const = 0;
  /// Tool inside the bed rectangle (any height).
  virtual bool over_bed() const = 0;
  /// The same rules in a new judge (to judge recorded trajectories beside a running plant).
  virtual std::unique_ptr<TaskJudge> clone() const = 0;
};

/// The reference task rules (see the header comment), fed with joint positions.
class TruckMonitor : public TaskJudge {
 public:
  TruckMonitor(const RobotModel& robot, const PlantParams& params);
  void reset(const TruckTask& task) override;
  /// One sample: joint positions [rad] and bucket joint velocity [rad/s], sample period dt [s].
  PlantEvent update(const double* q, double bucket_velocity, double dt);
  /// The same, taking the bucket velocity from qdot (the last joint).
  PlantEvent update(const double* q, const double* qdot, double dt) override;
  std::unique_ptr<TaskJudge> clone() const override {
    return std::make_unique<TruckMonitor>(*this);
  }

  const Pose& pose() const override { return pose_; }
  bool loaded() const override { return loaded_; }
  double fill() const { return fill_; }  ///< [rad] curl accumulated in the dig zone
  /// [m] of the last kDump / kSpill
  double last_dump_height() const override { return dump_height_; }
  bool in_dig_zone() const override;
  bool over_bed() const override;  ///< tool inside the bed rectangle (any height)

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
  /// robot must have the named control pattern; throws std::invalid_argument otherwise. The
  /// dynamics take params.hydraulic_lag; judge decides the task events (null: a TruckMonitor
  /// with params). robot must outlive the plant.
  ExcavatorPlant(const RobotModel& robot, const std::string& pattern, const PlantParams& params,
                 std::unique_ptr<TaskJudge> judge = nullptr);

  void reset(const TruckTask& task);
  /// One sample period with these stick deflections (one per axis of the pattern, in [-1, 1]).
  PlantEvent step(const double* deflection);

  double time() const { return time_; }  ///< [s] since reset
  const Eigen::VectorXd& position() const { return q_; }
  const Eigen::VectorXd& velocity() const { return v_; }
  const Pose& pose() const { return judge_->pose(); }
  const TaskJudge& judge() const { return *judge_; }
  /// The judge as a TruckMonitor; throws std::logic_error when the plant has another judge.
  const TruckMonitor& monitor() const;
  double sample_period() const { return dt_; }
  const ControlPattern& pattern() const { return *pattern_; }
  const RobotModel& robot() const { return robot_; }
  const TruckTask& task() const { return task_; }

 private:
  const RobotModel& robot_;
  const ControlPattern* pattern_;
  PlantParams params_;
  TruckTask task_;
  std::unique_ptr<TaskJudge> judge_;
  const TruckMonitor* monitor_ = nullptr;  // judge_ when it is a TruckMonitor
  double dt_ = 0.04;
  double time_ = 0.0;
  Eigen::VectorXd q_, v_;
};

}  // namespace coteach::sim
