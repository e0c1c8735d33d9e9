#pragma once
// Excavator kinematics for the simulator: the reference robot, its geometry as read from a
// RobotModel, analytic inverse kinematics, and the object (radial) frame used for waypoints.
#include <Eigen/Core>
#include <optional>

#include "coteach/core/dpmirl.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::sim {

/// The reference 4-joint excavator (a 1/14-scale model), built in code so that tests need no
/// files; the same robot as config/robots/excavator.yaml (a unit test keeps them in step):
/// 25 Hz; joints swing (+ = left), boom (+ = up), arm (+ = out),
/// bucket (+ = dump, - = curl); pitch from forward kinematics = boom + arm + bucket.
/// Control patterns "iso" (ISO 10968) and "sae".
RobotModel default_excavator();

/// The geometry analytic IK needs, read from a RobotModel. A robot qualifies when it has exactly
/// four joints, joint 0 rotates about +z (swing) and joints 1..3 about -y (boom, arm, bucket:
/// positive = up / out / dump). Link offsets may have x and z components in their parent frames
/// and constant lateral (y) offsets; the swing origin may be anywhere.
struct ExcavatorGeometry {
  Eigen::Vector3d swing_origin = Eigen::Vector3d::Zero();  ///< [m] base frame
  double lateral_offset = 0.0;  ///< [m] sum of y offsets after the swing joint (swing frame)
  /// [m] boom pivot in the swing plane: radial distance from the swing axis, height above base.
  double pivot_radial = 0.0;
  double pivot_height = 0.0;
  /// Links in the vertical plane: boom (pivot to arm joint), arm (to bucket joint), bucket (to
  /// tool point); length [m] and direction offset [rad] relative to the joint's x axis.
  double length[3] = {0.0, 0.0, 0.0};
  double offset[3] = {0.0, 0.0, 0.0};
};

/// Geometry of an excavator-like robot, or nullopt when the robot does not qualify (see above).
std::optional<ExcavatorGeometry> excavator_geometry(const RobotModel& robot);

/// Analytic IK: joint positions [rad] that put the tool point at tip [m, base frame] with the
/// given pitch [rad]. Swing from the bearing, boom and arm from the planar two-link solution on
/// the arm-folded branch (arm angle negative, as on a real excavator), bucket = pitch - boom -
/// arm. Angles are wrapped by 2 pi into the joint limits where possible. Returns nullopt when
/// the target is out of reach or the solution violates a joint limit.
/// Throws std::invalid_argument when the robot is not excavator-like.
std::optional<Eigen::VectorXd> excavator_ik(const RobotModel& robot, const Eigen::Vector3d& tip,
                                            double pitch);

/// Same with precomputed geometry; `robot` supplies the joint limits.
std::optional<Eigen::VectorXd> excavator_ik(const ExcavatorGeometry& geometry,
                                            const RobotModel& robot, const Eigen::Vector3d& tip,
                                            double pitch);

/// Inverse of to_object_frame (coteach/core/dpmirl.hpp): base-frame pose of a state given in the
/// radial frame of an object at object_position [m].
Pose from_object_frame(const ObjectState& state, const Eigen::Vector3d& object_position);

}  // namespace coteach::sim
