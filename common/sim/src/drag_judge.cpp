#include "coteach/sim/drag_judge.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "coteach/core/dpmirl.hpp"

namespace coteach::sim {

DragJudge::DragJudge(const RobotModel& robot, const DragParams& params)
    : robot_(robot), params_(params), bucket_(robot.dof() - 1) {
  if (robot.dof() < 2) throw std::invalid_argument("the drag task needs a robot with a bucket");
  if (!(params.drag_length > 0.0) || !(params.zone_radius > 0.0)) {
    throw std::invalid_argument("DragParams: drag_length and zone_radius must be > 0");
  }
}

void DragJudge::reset(const TruckTask& task) {
  task_ = task;
  drag_ = 0.0;
  full_ = false;
  loaded_ = false;
  dump_height_ = 0.0;
  have_last_ = false;
  if (task.start.size() == static_cast<Eigen::Index>(robot_.dof())) {
    pose_ = robot_.forward_kinematics(task.start);
    last_radial_ = radial();
    have_last_ = true;
  }
}

double DragJudge::radial() const {
  const Eigen::Vector3d& centre = robot_.joints.front().origin;
  return std::hypot(pose_.x() - centre.x(), pose_.y() - centre.y());
}

bool DragJudge::in_dig_zone() const {
  const double dx = pose_.x() - task_.pile.x(), dy = pose_.y() - task_.pile.y();
  return std::hypot(dx, dy) <= params_.zone_radius &&
         pose_.z() - task_.pile.z() <= params_.zone_height;
}

bool DragJudge::over_bed() const {
  const ObjectState s = to_object_frame(pose_, task_.truck);
  return std::abs(s[0]) <= params_.bed_half_length && std::abs(s[1]) <= params_.bed_half_width;
}

PlantEvent DragJudge::update(const double* q, const double* /*qdot*/, double /*dt*/) {
  pose_ = robot_.forward_kinematics(q);
  const double r = radial();
  const double step_in = have_last_ ? last_radial_ - r : 0.0;  // [m] > 0: toward the machine
  last_radial_ = r;
  have_last_ = true;
  if (!loaded_) {
    if (!in_dig_zone()) {
      drag_ = 0.0;
      if (!full_) return PlantEvent::kNone;
      full_ = false;  // dragged full but not curled: the load stays on the pile
      dump_height_ = pose_.z() - task_.truck.z();
      return PlantEvent::kSpill;
    }
    if (!full_ && step_in > 0.0 && pose_.z() - task_.pile.z() <= params_.drag_height) {
      drag_ += step_in;
      if (drag_ >= params_.drag_length) full_ = true;
    }
    if (full_ && params_.curl_sign * q[bucket_] >= params_.retain_curl) {
      full_ = false;
      drag_ = 0.0;
      loaded_ = true;
      return PlantEvent::kPickup;
    }
    return PlantEvent::kNone;
  }
  const double pitch = pose_[3];
  if (pitch < params_.release_pitch || pitch > 0.5 * std::numbers::pi) return PlantEvent::kNone;
  loaded_ = false;
  dump_height_ = pose_.z() - task_.truck.z();
  return over_bed() && dump_height_ >= 0.0 ? PlantEvent::kDump : PlantEvent::kSpill;
}

}  // namespace coteach::sim
