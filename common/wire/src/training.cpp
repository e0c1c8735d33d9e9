#include "coteach/wire/training.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>

#include "coteach/io/hash.hpp"

namespace coteach::wire {
namespace {

void append(std::string& out, double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, r.ptr);
  out += ' ';
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

std::vector<msg::TaskObject> objects_message(const std::vector<TaskObject>& objects) {
  std::vector<msg::TaskObject> out;
  for (const TaskObject& o : objects) {
    msg::TaskObject m;
    m.name(o.name);
    m.position({o.position[0], o.position[1], o.position[2]});
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<TaskObject> objects_from_message(const std::vector<msg::TaskObject>& objects) {
  std::vector<TaskObject> out;
  for (const msg::TaskObject& o : objects) {
    out.push_back({o.name(), Eigen::Vector3d(o.position()[0], o.position()[1], o.position()[2])});
  }
  return out;
}

std::string segmentation_model_hash(const SegmentationModel& model) {
  std::string s = "coteach-segmentation-1 ";
  append(s, model.params.eta);
  append(s, model.params.min_duration);
  append(s, model.params.min_motion_fraction);
  s += std::to_string(model.params.max_iterations) + ' ';
  // The fit decides the classifier's direction rule, so it is part of what the hash covers.
  s += std::string(class_fit_name(model.params.class_fit)) + ' ';
  for (const JointClassModel& j : model.joints) {
    for (std::size_t k = 0; k < 3; ++k) {
      append(s, j.classes[k].mean);
      append(s, j.classes[k].variance);
      append(s, j.classes[k].weight);
      s += j.synthetic[k] ? "s " : "o ";
    }
    s += std::to_string(j.iterations) + ';';
  }
  return io::sha256_hex(s);
}

msg::SegmentationModel model_message(const SegmentationModel& model, const RobotModel& robot,
                                     const std::string& dataset, std::uint64_t dataset_revision,
                                     std::uint64_t revision) {
  msg::SegmentationModel m;
  m.dataset(dataset);
  m.dataset_revision(dataset_revision);
  m.revision(revision);
  m.model_hash(segmentation_model_hash(model));
  m.robot_name(robot.name);
  m.eta(model.params.eta);
  m.min_duration(model.params.min_duration);
  m.min_motion_fraction(model.params.min_motion_fraction);
  m.max_iterations(model.params.max_iterations);
  m.class_fit(class_fit_name(model.params.class_fit));
  std::vector<msg::JointClasses> joints(model.dof());
  for (std::size_t j = 0; j < model.dof(); ++j) {
    joints[j].joint(j < robot.dof() ? robot.joints[j].name : std::to_string(j));
    for (std::size_t k = 0; k < 3; ++k) {
      joints[j].mean()[k] = model.joints[j].classes[k].mean;
      joints[j].variance()[k] = model.joints[j].classes[k].variance;
      joints[j].weight()[k] = model.joints[j].classes[k].weight;
      joints[j].synthetic()[k] = model.joints[j].synthetic[k];
    }
    joints[j].iterations(model.joints[j].iterations);
  }
  m.joints(std::move(joints));
  return m;
}

SegmentationModel model_from_message(const msg::SegmentationModel& m, const RobotModel& robot) {
  if (m.joints().size() != robot.dof()) {
    throw std::invalid_argument("segmentation model has " + std::to_string(m.joints().size()) +
                                " joints, robot '" + robot.name + "' " +
                                std::to_string(robot.dof()));
  }
  SegmentationModel model;
  model.params.eta = m.eta();
  model.params.min_duration = m.min_duration();
  model.params.min_motion_fraction = m.min_motion_fraction();
  model.params.max_iterations = m.max_iterations();
  if (m.class_fit() == "em") {
    model.params.class_fit = ClassFit::kEm;
  } else if (m.class_fit() == "kmeans") {
    model.params.class_fit = ClassFit::kKMeans;
  } else {
    throw std::invalid_argument("segmentation model class_fit '" + m.class_fit() +
                                "' is neither 'kmeans' nor 'em'");
  }
  for (std::size_t j = 0; j < robot.dof(); ++j) {
    const msg::JointClasses& w = m.joints()[j];
    if (w.joint() != robot.joints[j].name) {
      throw std::invalid_argument("segmentation model joint " + std::to_string(j) + " is '" +
                                  w.joint() + "', robot joint '" + robot.joints[j].name + "'");
    }
    JointClassModel c;
    for (std::size_t k = 0; k < 3; ++k) {
      c.classes[k] = {w.mean()[k], w.variance()[k], w.weight()[k]};
      c.synthetic[k] = w.synthetic()[k];
      if (!std::isfinite(w.mean()[k]) || !(w.variance()[k] > 0.0) ||
          !std::isfinite(w.variance()[k])) {
        throw std::invalid_argument("segmentation model joint '" + w.joint() +
                                    "' has a non-finite mean or a variance <= 0");
      }
    }
    c.iterations = w.iterations();
    model.joints.push_back(c);
  }
  if (segmentation_model_hash(model) != m.model_hash()) {
    throw std::invalid_argument("segmentation model hash does not match its numbers");
  }
  return model;
}

msg::DemoSegments segments_message(const SegmentedDemo& demo, std::size_t dof,
                                   const std::string& dataset, std::uint64_t dataset_revision,
                                   std::uint64_t revision, const std::string& model_hash,
                                   std::size_t demo_index) {
  msg::DemoSegments m;
  m.dataset(dataset);
  m.demo_id(demo.name);
  m.dataset_revision(dataset_revision);
  m.revision(revision);
  m.model_hash(model_hash);
  m.demo_index(static_cast<std::uint32_t>(demo_index));
  m.sample_count(demo.samples);
  m.duration(demo.duration);
  m.objects(objects_message(demo.objects));
  std::vector<msg::Segment> out;
  out.reserve(demo.segments.size());
  for (std::size_t i = 0; i < demo.segments.size(); ++i) {
    const Segment& s = demo.segments[i];
    msg::Segment w;
    w.begin(static_cast<std::uint32_t>(s.begin));
    w.end(static_cast<std::uint32_t>(s.end));
    w.start_time(s.start_time);
    w.end_time(s.end_time);
    w.primitive(primitive_to_string(s.primitive, dof));
    w.start_pose().x(s.start_pose[0]);
    w.start_pose().y(s.start_pose[1]);
    w.start_pose().z(s.start_pose[2]);
    w.start_pose().pitch(s.start_pose[3]);
    if (i < demo.velocity.size()) {
      const VelocityStats& v = demo.velocity[i];
      w.velocity_mean(std::vector<double>(v.mean.data(), v.mean.data() + v.mean.size()));
      w.velocity_m2(std::vector<double>(v.m2.data(), v.m2.data() + v.m2.size()));
    }
    w.start_position(std::vector<double>(s.start_position.data(),
                                         s.start_position.data() + s.start_position.size()));
    out.push_back(std::move(w));
  }
  m.segments(std::move(out));
  return m;
}

SegmentedDemo segmented_from_message(const msg::DemoSegments& m, std::size_t dof) {
  SegmentedDemo d;
  d.name = m.demo_id();
  d.objects = objects_from_message(m.objects());
  d.samples = m.sample_count();
  d.duration = m.duration();
  const std::string where = "segments of demo '" + m.demo_id() + "'";
  std::size_t expect_begin = 0;
  for (std::size_t i = 0; i < m.segments().size(); ++i) {
    const msg::Segment& w = m.segments()[i];
    const std::string at = where + " segment " + std::to_string(i) + ": ";
    if (w.begin() != expect_begin || !(w.end() > w.begin()) || w.end() > m.sample_count()) {
      throw std::invalid_argument(at + "sample range [" + std::to_string(w.begin()) + ", " +
                                  std::to_string(w.end()) + ") does not continue the previous");
    }
    expect_begin = w.end();
    if (w.velocity_mean().size() != dof || w.velocity_m2().size() != dof ||
        !all_finite(w.velocity_mean()) || !all_finite(w.velocity_m2())) {
      throw std::invalid_argument(at + "velocity statistics need " + std::to_string(dof) +
                                  " finite numbers each");
    }
    Segment s;
    s.demo = m.demo_index();
    s.begin = w.begin();
    s.end = w.end();
    s.start_time = w.start_time();
    s.end_time = w.end_time();
    try {
      s.primitive = primitive_from_string(w.primitive(), dof);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(at + e.what());
    }
    s.start_pose << w.start_pose().x(), w.start_pose().y(), w.start_pose().z(),
        w.start_pose().pitch();
    if (!s.start_pose.allFinite()) throw std::invalid_argument(at + "non-finite start pose");
    if (!w.start_position().empty()) {
      if (w.start_position().size() != dof || !all_finite(w.start_position())) {
        throw std::invalid_argument(at + "start position needs " + std::to_string(dof) +
                                    " finite numbers, or none");
      }
      s.start_position = Eigen::Map<const Eigen::VectorXd>(w.start_position().data(),
                                                           static_cast<Eigen::Index>(dof));
    }
    VelocityStats v;
    v.count = s.end - s.begin;
    v.mean = Eigen::Map<const Eigen::VectorXd>(w.velocity_mean().data(),
                                               static_cast<Eigen::Index>(dof));
    v.m2 = Eigen::Map<const Eigen::VectorXd>(w.velocity_m2().data(),
                                             static_cast<Eigen::Index>(dof));
    d.segments.push_back(s);
    d.velocity.push_back(std::move(v));
  }
  if (expect_begin != m.sample_count()) {
    throw std::invalid_argument(where + ": segments cover " + std::to_string(expect_begin) +
                                " of " + std::to_string(m.sample_count()) + " samples");
  }
  return d;
}

}  // namespace coteach::wire
