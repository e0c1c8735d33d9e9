#pragma once
// Drag-and-curl truck-loading rules, a second TaskJudge beside TruckMonitor (plant.hpp) with
// other dig and dump rules. Pure C++, deterministic, no I/O.
//
// The machine centre is joint 0's origin (the swing axis); "radial" means the horizontal
// distance of the tool point from it.
//  - digging: the dig zone is a cylinder around the pile centre (horizontal distance of the
//    tool <= zone_radius, tool height above the pile <= zone_height). The bucket fills by being
//    dragged toward the machine: while the tool is in the zone and at most drag_height above the
//    pile, every decrease of the tool's radial distance adds to the drag; once the drag adds up
//    to drag_length [m] the bucket is full. A full bucket keeps its load only if the bucket
//    joint is curled past retain_curl [rad] (curl_sign x bucket angle >= retain_curl, an
//    absolute joint angle) while the tool is still in the zone (event kPickup). A full bucket
//    that leaves the zone uncurled spills (event kSpill); a partial drag is lost on leaving.
//  - releasing: a loaded bucket releases its load once the tool's world pitch (from forward
//    kinematics, + = tip up) rises to release_pitch [rad] or above (the opening faces down),
//    up to +pi/2; beyond that the tip points back over the machine, which is more curled, not
//    open. Over the truck bed (tool inside the bed rectangle in the truck's radial frame and not
//    below the bed) that is a dump (event kDump, dump height = tool z - bed z [m]), anywhere
//    else a spill (event kSpill). Unlike TruckMonitor, how far the bucket opened since the
//    pickup does not matter, only where it points. There is no collision model.
#include <cstddef>

#include "coteach/core/robot.hpp"
#include "coteach/sim/plant.hpp"

namespace coteach::sim {

struct DragParams {
  double zone_radius = 0.13;      ///< [m] horizontal reach of the dig zone around the pile centre
  double zone_height = 0.08;      ///< [m] top of the dig zone above the pile (TruckTask::pile z)
  double drag_height = 0.025;     ///< [m] highest tool point above the pile at which a drag fills
  double drag_length = 0.06;      ///< [m] radial drag toward the machine that fills the bucket
  double retain_curl = 0.95;      ///< [rad] absolute bucket curl that keeps a full bucket's load
  double curl_sign = 1.0;         ///< bucket joint direction that curls (+1: positive = curl)
  double release_pitch = -1.25;   ///< [rad] world tool pitch at which a loaded bucket releases
  double bed_half_length = 0.08;  ///< [m] truck bed half extent along the truck's radial axis
  double bed_half_width = 0.06;   ///< [m] half extent across it
};

class DragJudge : public TaskJudge {
 public:
  /// robot: at least 2 joints, the last one the bucket; must outlive the judge.
  DragJudge(const RobotModel& robot, const DragParams& params);

  void reset(const TruckTask& task) override;
  /// Joint positions only are used; qdot may be null.
  PlantEvent update(const double* q, const double* qdot, double dt) override;

  const Pose& pose() const override { return pose_; }
  std::unique_ptr<TaskJudge> clone() const override { return std::make_unique<DragJudge>(*this); }
  bool loaded() const override { return loaded_; }
  double last_dump_height() const override { return dump_height_; }
  bool in_dig_zone() const override;
  bool over_bed() const override;

  bool full() const { return full_; }  ///< dragged full, not yet curled to retain the load
  double drag() const { return drag_; }  ///< [m] radial drag accumulated in the zone
  const DragParams& params() const { return params_; }

 private:
  double radial() const;  // [m] tool distance from the swing axis

  const RobotModel& robot_;
  DragParams params_;
  TruckTask task_;
  Pose pose_ = Pose::Zero();
  double last_radial_ = 0.0;
  bool have_last_ = false;
  double drag_ = 0.0;
  bool full_ = false;
  bool loaded_ = false;
  double dump_height_ = 0.0;
  std::size_t bucket_ = 3;
};

}  // namespace coteach::sim
