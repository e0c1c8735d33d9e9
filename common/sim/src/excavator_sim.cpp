#include "coteach/sim/excavator_sim.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "joint_spec.hpp"

namespace coteach::sim {
namespace {

using detail::make_joint;

constexpr double kAxisTolerance = 1e-9;


// Shifts an angle by a multiple of 2 pi into [lo, hi], preferring the unshifted value; the
// analytic solution comes out in (-pi, pi] but limits such as [-2.7, -0.3] may lie across it.
std::optional<double> wrap_into(double q, double lo, double hi) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  for (double shift : {0.0, kTwoPi, -kTwoPi}) {
    const double v = q + shift;
    if (v >= lo && v <= hi) return v;
  }
  return std::nullopt;
}

}  // namespace

RobotModel default_excavator() {
  RobotModel r;
  r.name = "excavator-1-14";
  r.sample_rate = 25.0;
  const Eigen::Vector3d pitch_axis(0.0, -1.0, 0.0);
  r.joints.push_back(make_joint("swing", Eigen::Vector3d::UnitZ(), {0.0, 0.0, 0.10}, -3.0, 3.0, 0.8,
                                "swing left", "swing right"));
  r.joints.push_back(
      make_joint("boom", pitch_axis, {0.03, 0.0, 0.05}, -0.6, 1.1, 0.6, "boom up", "boom down"));
  r.joints.push_back(
      make_joint("arm", pitch_axis, {0.40, 0.0, 0.0}, -2.7, -0.3, 0.8, "arm out", "arm in"));
  r.joints.push_back(make_joint("bucket", pitch_axis, {0.20, 0.0, 0.0}, -2.2, 1.6, 1.2,
                                "bucket dump", "bucket curl"));
  r.tool = Eigen::Vector3d(0.10, 0.0, 0.0);

  // Stick x: + = right, y: + = push forward. Swinging left is positive, so pushing a stick to
  // the right swings right (sign -1); pushing the boom stick forward lowers the boom.
  ControlPattern iso;
  iso.name = "iso";  // ISO 10968: left stick swing / arm, right stick bucket / boom
  iso.axes = {{"left", "x", 0, -1.0},
              {"left", "y", 2, 1.0},
              {"right", "y", 1, -1.0},
              {"right", "x", 3, 1.0}};
  ControlPattern sae;
  sae.name = "sae";  // SAE: left stick swing / boom, right stick bucket / arm
  sae.axes = {{"left", "x", 0, -1.0},
              {"left", "y", 1, -1.0},
              {"right", "y", 2, 1.0},
              {"right", "x", 3, 1.0}};
  r.control_patterns = {iso, sae};
  return r;
}

std::optional<ExcavatorGeometry> excavator_geometry(const RobotModel& robot) {
  if (robot.dof() != 4) return std::nullopt;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d pitch_axis(0.0, -1.0, 0.0);
  if ((robot.joints[0].axis.normalized() - up).norm() > kAxisTolerance) return std::nullopt;
  for (std::size_t j = 1; j < 4; ++j) {
    if ((robot.joints[j].axis.normalized() - pitch_axis).norm() > kAxisTolerance) {
      return std::nullopt;
    }
  }
  ExcavatorGeometry g;
  g.swing_origin = robot.joints[0].origin;
  const Eigen::Vector3d& pivot = robot.joints[1].origin;
  g.pivot_radial = pivot.x();
  g.pivot_height = g.swing_origin.z() + pivot.z();
  g.lateral_offset = pivot.y();
  // Rotations about the common y axis leave y offsets untouched, so they add up to one constant
  // lateral offset of the whole planar chain.
  const Eigen::Vector3d links[3] = {robot.joints[2].origin, robot.joints[3].origin, robot.tool};
  for (int k = 0; k < 3; ++k) {
    g.length[k] = std::hypot(links[k].x(), links[k].z());
    g.offset[k] = std::atan2(links[k].z(), links[k].x());
    g.lateral_offset += links[k].y();
  }
  if (!(g.length[0] > 0.0) || !(g.length[1] > 0.0)) return std::nullopt;
  return g;
}

std::optional<Eigen::VectorXd> excavator_ik(const RobotModel& robot, const Eigen::Vector3d& tip,
                                            double pitch) {
  const auto g = excavator_geometry(robot);
  if (!g) {
    throw std::invalid_argument("excavator_ik: robot '" + robot.name +
                                "' is not a swing/boom/arm/bucket excavator");
  }
  return excavator_ik(*g, robot, tip, pitch);
}

std::optional<Eigen::VectorXd> excavator_ik(const ExcavatorGeometry& g, const RobotModel& robot,
                                            const Eigen::Vector3d& tip, double pitch) {
  if (robot.dof() != 4) throw std::invalid_argument("excavator_ik: robot needs 4 joints");
  if (!std::isfinite(tip.x()) || !std::isfinite(tip.y()) || !std::isfinite(tip.z()) ||
      !std::isfinite(pitch)) {
    return std::nullopt;
  }
  // Swing: the planar chain lies at lateral_offset from the swing axis, so the tip's horizontal
  // distance h splits into a radial part r (in the chain's plane) and that offset.
  const double dx = tip.x() - g.swing_origin.x();
  const double dy = tip.y() - g.swing_origin.y();
  const double h2 = dx * dx + dy * dy;
  const double d = g.lateral_offset;
  if (h2 <= d * d) return std::nullopt;
  const double r = std::sqrt(h2 - d * d);
  const double swing = std::atan2(dy, dx) - std::atan2(d, r);

  // Bucket joint (wrist) position relative to the boom pivot in the vertical plane.
  const double tool_angle = pitch + g.offset[2];
  const double u = r - g.pivot_radial - g.length[2] * std::cos(tool_angle);
  const double w = tip.z() - g.pivot_height - g.length[2] * std::sin(tool_angle);
  const double l1 = g.length[0];
  const double l2 = g.length[1];
  double c = (u * u + w * w - l1 * l1 - l2 * l2) / (2.0 * l1 * l2);
  constexpr double kReachSlack = 1e-12;
  if (c > 1.0 + kReachSlack || c < -1.0 - kReachSlack) return std::nullopt;
  c = std::clamp(c, -1.0, 1.0);
  // gamma = angle of the arm link relative to the boom link; negative = arm folded under the
  // boom, the only branch a real excavator's arm cylinder can reach.
  const double gamma = -std::acos(c);
  const double boom_link =
      std::atan2(w, u) - std::atan2(l2 * std::sin(gamma), l1 + l2 * std::cos(gamma));
  const double boom = boom_link - g.offset[0];
  const double arm = gamma + g.offset[0] - g.offset[1];
  const double bucket = pitch - boom - arm;

  const double raw[4] = {swing, boom, arm, bucket};
  Eigen::VectorXd q(4);
  for (Eigen::Index j = 0; j < 4; ++j) {
    const JointSpec& js = robot.joints[static_cast<std::size_t>(j)];
    const auto v = wrap_into(raw[j], js.min_position, js.max_position);
    if (!v) return std::nullopt;
    q[j] = *v;
  }
  return q;
}

Pose from_object_frame(const ObjectState& state, const Eigen::Vector3d& object_position) {
  const double bearing = std::atan2(object_position.y(), object_position.x());
  const double c = std::cos(bearing);
  const double s = std::sin(bearing);
  return Pose(object_position.x() + c * state.x() - s * state.y(),
              object_position.y() + s * state.x() + c * state.y(), object_position.z() + state.z(),
              state[3]);
}

}  // namespace coteach::sim
