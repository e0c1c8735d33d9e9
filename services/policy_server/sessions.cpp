#include "sessions.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "coteach/app/config.hpp"
#include "coteach/io/demo_csv.hpp"
#include "coteach/io/input_file.hpp"

namespace coteach::policy_server {
namespace {

/// A robot id for a message: cut, so a 1 MiB id does not make a 1 MiB log line or status.
std::string id_text(const std::string& robot_id) { return io::excerpt(robot_id, 64); }

// false for NaN: a finite 1e300 rad/s would overflow the classifier's squares just as a NaN would.
bool in_range(double v) { return std::abs(v) <= io::kMaxCsvValue; }

bool same_objects(const std::vector<TaskObject>& a, const std::vector<TaskObject>& b) {
  // Exact comparison, as of the received values (a NaN centre is never the same again).
  return std::equal(a.begin(), a.end(), b.begin(), b.end(),
                    [](const TaskObject& x, const TaskObject& y) {
                      return x.name == y.name && x.position == y.position;
                    });
}

}  // namespace

std::string state_problem(const LiveSample& state, std::size_t dof) {
  if (state.velocity.size() != dof) {
    return std::to_string(state.velocity.size()) + " velocities, the robot has " +
           std::to_string(dof) + " joints";
  }
  if (state.position.size() != dof) {
    return std::to_string(state.position.size()) + " positions, the robot has " +
           std::to_string(dof) + " joints";
  }
  for (std::size_t j = 0; j < dof; ++j) {
    if (!in_range(state.velocity[j])) {
      return "velocity " + std::to_string(j) + " not finite or beyond 1e6 rad/s";
    }
    if (!in_range(state.position[j])) {
      return "position " + std::to_string(j) + " not finite or beyond 1e6 rad";
    }
  }
  if (!std::all_of(state.pose.begin(), state.pose.end(), in_range)) {
    return "end-effector pose not finite or beyond 1e6";
  }
  if (!(std::abs(state.stamp) <= io::kMaxCsvTime)) return "stamp not finite or beyond 1e10 s";
  return {};
}

Sessions::Sessions(const PolicySwitch& policies, const RobotModel& robot, SessionOptions options)
    : policies_(policies), robot_(robot), options_(std::move(options)) {}

bool Sessions::serves(const std::string& robot_id) const {
  return app::selects(options_.robot_ids, robot_id);
}

void Sessions::error(std::string message) { errors_.push_back(std::move(message)); }

std::vector<std::string> Sessions::take_errors() {
  std::vector<std::string> out;
  out.swap(errors_);
  return out;
}

bool Sessions::configure(const std::string& robot_id, std::uint64_t revision,
                         std::vector<TaskObject> objects) {
  if (!serves(robot_id)) return false;
  Session& s = sessions_[robot_id];
  if (s.has_task && s.task_revision == revision && same_objects(s.task_objects, objects)) {
    return false;
  }
  spdlog::info("robot '{}': task configuration revision {} ({} objects)", id_text(robot_id),
               revision, objects.size());
  s.has_task = true;
  s.task_revision = revision;
  s.task_objects = std::move(objects);
  s.instructor.reset();  // a new task configuration starts a new episode
  s.task_error.clear();
  ++counters_["task_configs"];
  return true;
}

void Sessions::prepare(const std::string& robot_id, Session& s) {
  const PolicyVersion* active = policies_.active();
  if (active == nullptr || !s.has_task) return;
  // Built for this policy generation and task configuration already (or known not to fit them:
  // the error is reported once, not once per sample).
  if (s.generation == policies_.generation() && (s.instructor || !s.task_error.empty())) return;
  std::string missing;
  const auto objects = objects_in_policy_order(*active->policy, s.task_objects, &missing);
  s.task_error.clear();
  if (!objects) {
    s.task_error = "task configuration has no object '" + missing + "' that policy version " +
                   std::to_string(active->version) + " needs";
  } else {
    for (const TaskObject& o : *objects) {
      // The same bound as the task objects of recorded demonstrations (docs/formats.md).
      if (!std::all_of(o.position.begin(), o.position.end(), in_range)) {
        s.task_error =
            "task object '" + o.name + "' has a centre that is not finite or beyond 1e6 m";
        break;
      }
    }
  }
  s.instructor.reset();
  s.generation = policies_.generation();
  if (!s.task_error.empty()) {
    ++counters_["tasks_unusable"];
    error("robot '" + id_text(robot_id) + "': " + s.task_error);
    return;
  }
  s.policy = active->policy;
  // Built between two samples: the previous Instructor has answered its last one.
  s.instructor = std::make_unique<Instructor>(*s.policy, robot_, options_.pattern);
  s.instructor->reset(*objects);
  spdlog::info("robot '{}': serving policy version {} ({})", id_text(robot_id), active->version,
               active->content_hash.substr(0, 12));
}

std::optional<Answer> Sessions::answer(const LiveSample& state) {
  if (!serves(state.robot_id)) return std::nullopt;
  ++counters_["states_received"];
  Session& s = sessions_[state.robot_id];
  if (s.stale) spdlog::info("robot '{}': live state is back", id_text(state.robot_id));
  s.stale = false;
  s.last_sequence = state.sequence;
  s.last_stamp = state.stamp;
  prepare(state.robot_id, s);
  Answer a;
  a.policy = policies_.active();
  a.source_stamp = state.stamp;
  a.source_sequence = state.sequence;
  if (a.policy == nullptr) {
    a.status = AnswerStatus::kNoPolicy;
  } else if (!s.instructor) {
    a.status = AnswerStatus::kNoTask;
  } else if (const std::string bad = state_problem(state, robot_.dof()); !bad.empty()) {
    // Rejected before it reaches the Instructor, whose state it would corrupt; still answered,
    // so the operator's display knows this sample was not usable.
    ++counters_["states_malformed"];
    error("robot '" + id_text(state.robot_id) + "': state " + std::to_string(state.sequence) +
          " rejected: " + bad);
    a.status = AnswerStatus::kBadState;
  } else {
    a.instruction = &s.instructor->step(state.stamp, state.position.data(), state.velocity.data());
    a.object_names = &s.instructor->policy().object_names;
    a.status = AnswerStatus::kOk;
  }
  return a;
}

std::optional<Answer> Sessions::silence(const std::string& robot_id) {
  if (robot_id.empty() || !serves(robot_id)) return std::nullopt;
  Session& s = sessions_[robot_id];
  ++counters_["deadline_missed"];
  if (s.stale) return std::nullopt;  // one stale-state answer per silence, not one per period
  s.stale = true;
  spdlog::warn("robot '{}': no live state for {} ms", id_text(robot_id),
               options_.state_deadline_ms);
  Answer a;
  a.status = AnswerStatus::kStale;
  a.policy = policies_.active();
  a.source_stamp = s.last_stamp;
  a.source_sequence = s.last_sequence;
  return a;
}

}  // namespace coteach::policy_server
