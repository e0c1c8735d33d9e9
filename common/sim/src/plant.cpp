#include "coteach/sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "coteach/core/dpmirl.hpp"

namespace coteach::sim {

std::vector<TaskObject> TruckTask::objects() const {
  return {TaskObject{"pile", pile}, TaskObject{"truck", truck}};
}

TruckMonitor::TruckMonitor(const RobotModel& robot, const PlantParams& params)
    : robot_(robot), params_(params), bucket_(robot.dof() - 1) {
  if (robot.dof() < 2) throw std::invalid_argument("the truck task needs a robot with a bucket");
}

void TruckMonitor::reset(const TruckTask& task) {
  task_ = task;
  loaded_ = false;
  fill_ = 0.0;
  most_curled_ = 0.0;
  dump_height_ = 0.0;
  if (task.start.size() == static_cast<Eigen::Index>(robot_.dof())) {
    pose_ = robot_.forward_kinematics(task.start);
  }
}

bool TruckMonitor::in_dig_zone() const {
  const double dx = pose_.x() - task_.pile.x(), dy = pose_.y() - task_.pile.y();
  return std::hypot(dx, dy) <= params_.dig_radius &&
         pose_.z() - task_.pile.z() <= params_.dig_height;
}

bool TruckMonitor::over_bed() const {
  const ObjectState s = to_object_frame(pose_, task_.truck);
  return std::abs(s[0]) <= params_.bed_half_length && std::abs(s[1]) <= params_.bed_half_width;
}

PlantEvent TruckMonitor::update(const double* q, double bucket_velocity, double dt) {
  pose_ = robot_.forward_kinematics(q);
  const double bucket = q[bucket_];
  if (!loaded_) {
    if (in_dig_zone()) {
      if (bucket_velocity < 0.0) fill_ += -bucket_velocity * dt;
      if (fill_ >= params_.fill_curl) {
        loaded_ = true;
        fill_ = 0.0;
        most_curled_ = bucket;
        return PlantEvent::kPickup;
      }
    } else {
      fill_ = 0.0;  // a partial scoop falls out once the bucket leaves the pile
    }
    return PlantEvent::kNone;
  }
  most_curled_ = std::min(most_curled_, bucket);
  if (bucket - most_curled_ < params_.dump_open) return PlantEvent::kNone;
  loaded_ = false;
  dump_height_ = pose_.z() - task_.truck.z();
  return over_bed() && dump_height_ >= 0.0 ? PlantEvent::kDump : PlantEvent::kSpill;
}

PlantEvent TruckMonitor::update(const double* q, const double* qdot, double dt) {
  return update(q, qdot[bucket_], dt);
}

ExcavatorPlant::ExcavatorPlant(const RobotModel& robot, const std::string& pattern,
                               const PlantParams& params, std::unique_ptr<TaskJudge> judge)
    : robot_(robot),
      pattern_(robot.find_pattern(pattern)),
      params_(params),
      judge_(std::move(judge)) {
  if (!pattern_)
    throw std::invalid_argument("robot '" + robot.name + "' has no control pattern '" + pattern +
                                "'");
  if (!judge_) judge_ = std::make_unique<TruckMonitor>(robot, params);
  monitor_ = dynamic_cast<const TruckMonitor*>(judge_.get());
  dt_ = robot.sample_rate > 0 ? 1.0 / robot.sample_rate : 0.04;
}

void ExcavatorPlant::reset(const TruckTask& task) {
  if (task.start.size() != static_cast<Eigen::Index>(robot_.dof())) {
    throw std::invalid_argument("task start pose has the wrong number of joints");
  }
  task_ = task;
  time_ = 0.0;
  q_ = task.start;
  v_ = Eigen::VectorXd::Zero(q_.size());
  judge_->reset(task);
}

const TruckMonitor& ExcavatorPlant::monitor() const {
  if (!monitor_) throw std::logic_error("this plant's task judge is not a TruckMonitor");
  return *monitor_;
}

PlantEvent ExcavatorPlant::step(const double* deflection) {
  const Eigen::VectorXd command =
      pattern_->joint_velocities(robot_.joints, {deflection, pattern_->axes.size()});
  // First-order lag, exact discretisation: the valve and the oil column do not respond at once.
  const double alpha =
      params_.hydraulic_lag > 0 ? 1.0 - std::exp(-dt_ / params_.hydraulic_lag) : 1.0;
  for (Eigen::Index j = 0; j < q_.size(); ++j) {
    const JointSpec& spec = robot_.joints[static_cast<std::size_t>(j)];
    v_[j] += alpha * (command[j] - v_[j]);
    const double next = q_[j] + v_[j] * dt_;
    if (next <= spec.min_position || next >= spec.max_position) {
      const double clamped = std::clamp(next, spec.min_position, spec.max_position);
      v_[j] = (clamped - q_[j]) / dt_;  // the cylinder is at its end stop
      q_[j] = clamped;
    } else {
      q_[j] = next;
    }
  }
  time_ += dt_;
  return judge_->update(q_.data(), v_.data(), dt_);
}

}  // namespace coteach::sim
