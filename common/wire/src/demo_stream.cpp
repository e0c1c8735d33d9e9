#include "coteach/wire/demo_stream.hpp"

#include "coteach/wire/training.hpp"
#include "coteach/io/input_file.hpp"

namespace coteach::wire {

std::string safe_file_stem(const std::string& id) {
  // Cut well below the file systems' 255-byte names, leaving room for "-N.csv".
  std::string out = id.empty() ? "demo" : id.substr(0, kMaxFileStem);
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_' || c == '.';
    if (!ok) c = '_';
  }
  if (out.front() == '.') out.front() = '_';  // no hidden files
  return out;
}

AssembledDemo DemoAssembler::finish(const Key& key, Open& open, bool ended,
                                    std::uint64_t announced) {
  AssembledDemo out;
  out.dataset = key.first;
  out.robot_id = key.second;
  out.demo_id = open.demo_id;
  out.problem = open.problem;
  if (!ended && out.problem.empty()) out.problem = "interrupted by the next BEGIN before its END";
  if (ended && announced != open.received && out.problem.empty()) {
    out.problem = "END announced " + std::to_string(announced) + " samples, received " +
                  std::to_string(open.received);
  }
  if (open.samples.size() < 2 && out.problem.empty()) out.problem = "fewer than 2 samples";
  const auto n = static_cast<Eigen::Index>(robot_.dof());
  const auto t = static_cast<Eigen::Index>(open.samples.size());
  Demonstration& d = out.demo;
  d.name = open.demo_id;
  d.objects = open.objects;
  if (d.objects.empty() && out.problem.empty()) out.problem = "BEGIN named no task objects";
  d.position.resize(t, n);
  d.velocity.resize(t, n);
  d.pose.resize(t, 4);
  for (Eigen::Index i = 0; i < t; ++i) {
    const msg::RobotState& s = open.samples[static_cast<std::size_t>(i)];
    if (out.problem.empty() && (s.position().size() != robot_.dof() ||
                                s.velocity().size() != robot_.dof())) {
      out.problem = "sample " + std::to_string(i) + " does not have " +
                    std::to_string(robot_.dof()) + " joints";
    }
    if (out.problem.empty() && i > 0 && !(s.stamp() > d.time.back())) {
      out.problem = "time stamps not strictly increasing at sample " + std::to_string(i);
    }
    d.time.push_back(s.stamp());
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto k = static_cast<std::size_t>(j);
      d.position(i, j) = k < s.position().size() ? s.position()[k] : 0.0;
      d.velocity(i, j) = k < s.velocity().size() ? s.velocity()[k] : 0.0;
    }
    d.pose.row(i) << s.pose().x(), s.pose().y(), s.pose().z(), s.pose().pitch();
  }
  out.complete = out.problem.empty();
  return out;
}

std::vector<AssembledDemo> DemoAssembler::feed(const msg::DemoEvent& e) {
  std::vector<AssembledDemo> out;
  const Key key{e.dataset(), e.robot_id()};
  auto it = open_.find(key);
  switch (e.kind()) {
    case msg::DEMO_BEGIN:
      if (it != open_.end()) {
        out.push_back(finish(key, it->second, false, 0));
        open_.erase(it);
      }
      {
        Open o;
        o.demo_id = e.demo_id();
        if (e.objects().size() > kMaxTaskObjects) {
          // Checked here: the manifest's checks of 10^5 objects would take minutes.
          o.problem = "BEGIN names " + std::to_string(e.objects().size()) +
                      " task objects, at most " + std::to_string(kMaxTaskObjects);
        } else {
          o.objects = objects_from_message(e.objects());
        }
        open_[key] = std::move(o);
      }
      break;
    case msg::DEMO_SAMPLE:
      if (it == open_.end()) break;  // no BEGIN seen (joined mid-demo): nothing to attach to
      if (it->second.demo_id != e.demo_id() && it->second.problem.empty()) {
        it->second.problem = "sample of demo '" + io::excerpt(e.demo_id()) + "' inside '" +
                             io::excerpt(it->second.demo_id) + "'";
      }
      if (it->second.problem.empty() && (e.state().position().size() != robot_.dof() ||
                                         e.state().velocity().size() != robot_.dof())) {
        it->second.problem = "sample " + std::to_string(it->second.received) + " has " +
                             std::to_string(e.state().position().size()) + " positions and " +
                             std::to_string(e.state().velocity().size()) +
                             " velocities, the robot has " + std::to_string(robot_.dof()) +
                             " joints";
      }
      ++it->second.received;
      // A recording that is rejected already keeps no samples: a sender streaming 10^5-element
      // sequences without an END must not grow this process.
      if (it->second.problem.empty()) {
        it->second.samples.push_back(e.state());
      } else {
        it->second.samples.clear();
        it->second.samples.shrink_to_fit();
      }
      break;
    case msg::DEMO_END:
      if (it == open_.end()) break;
      out.push_back(finish(key, it->second, true, e.sample_count()));
      open_.erase(it);
      break;
  }
  return out;
}

msg::RobotState state_message(const std::string& robot_id, const Demonstration& demo,
                              std::size_t i, double time_offset, std::uint64_t sequence) {
  const auto r = static_cast<Eigen::Index>(i);
  return state_message(robot_id, time_offset + demo.time[i], sequence,
                       demo.position.row(r).transpose(), demo.velocity.row(r).transpose(),
                       demo.pose.row(r).transpose());
}

msg::RobotState state_message(const std::string& robot_id, double stamp, std::uint64_t sequence,
                              const Eigen::VectorXd& position, const Eigen::VectorXd& velocity,
                              const Pose& pose) {
  msg::RobotState s;
  s.robot_id(robot_id);
  s.stamp(stamp);
  s.sequence_number(sequence);
  s.position(std::vector<double>(position.data(), position.data() + position.size()));
  s.velocity(std::vector<double>(velocity.data(), velocity.data() + velocity.size()));
  s.pose().x(pose[0]);
  s.pose().y(pose[1]);
  s.pose().z(pose[2]);
  s.pose().pitch(pose[3]);
  return s;
}

std::vector<msg::DemoEvent> demo_events(const std::string& dataset, const std::string& robot_id,
                                        const std::string& demo_id, const Demonstration& demo) {
  std::vector<msg::DemoEvent> out;
  out.reserve(demo.size() + 2);
  msg::DemoEvent e;
  e.robot_id(robot_id);
  e.dataset(dataset);
  e.demo_id(demo_id);
  e.kind(msg::DEMO_BEGIN);
  e.sample_count(0);
  e.objects(objects_message(demo.objects));
  out.push_back(e);
  e.objects({});
  e.kind(msg::DEMO_SAMPLE);
  for (std::size_t i = 0; i < demo.size(); ++i) {
    e.state(state_message(robot_id, demo, i, 0.0, i));
    out.push_back(e);
  }
  e.kind(msg::DEMO_END);
  e.sample_count(demo.size());
  e.state(msg::RobotState{});
  out.push_back(std::move(e));
  return out;
}

}  // namespace coteach::wire
