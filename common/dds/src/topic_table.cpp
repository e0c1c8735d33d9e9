#include "coteach/dds/topic_table.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace coteach::dds {
namespace {

// Instance limits both ends of a latest-value topic agree on (KEEP_LAST 1 per
// instance).
constexpr int kMaxDatasets = 256;        // datasets, segmentation models: one per dataset
constexpr int kMaxDemoInstances = 8192;  // segments: one per (dataset, demo)
constexpr int kLatestDefault = 64;       // task configurations, policy models, status

using R = Role;

std::vector<Role> every_role() {
  return {R::kSim,          R::kIngest,  R::kSegmenter, R::kTrainer,
          R::kPolicyServer, R::kDisplay, R::kOperator};
}

using P = Protection;
using Q = Recipe;
using T = TopicId;

// The robot's recordings and the datasets made of them (TopicId order).
std::vector<TopicSpec> recording_and_dataset_topics() {
  return {
      {T::kLiveState,
       "rt/coteach/state/live",
       "RobotState",
       "robot_id",
       Q::kLiveState,
       1,
       1,
       P::kAccessControl,
       {R::kSim},
       {R::kPolicyServer},
       "robot sample rate, 25 Hz (x `speed` in the simulator)"},
      {T::kDemoState,
       "rt/coteach/state/demo",
       "DemoEvent",
       "robot_id; dataset empty",
       Q::kLossless,
       0,
       0,
       P::kAccessControl,
       {R::kSim},
       {R::kIngest},
       "as live state, while recording (`publish_demos: true`)"},
      {T::kDataset,
       "rt/coteach/dataset",
       "DatasetAnnouncement",
       "dataset",
       Q::kLatest,
       kMaxDatasets,
       kMaxDatasets,
       P::kAccessControl,
       {R::kIngest},
       {R::kSegmenter, R::kTrainer},
       "per dataset revision (start, new recording, manifest changed on disk)"},
      {T::kDatasetDemo,
       "rt/coteach/dataset/demo",
       "DemoEvent",
       "robot_id; dataset and dataset_revision set",
       Q::kLossless,
       0,
       0,
       P::kAccessControl,
       {R::kIngest},
       {R::kSegmenter},
       "after each announcement and on request; as fast as the reader takes "
       "them, or "
       "`publish_rate` [samples/s]"},
      {T::kDatasetRequest,
       "rt/coteach/dataset/request",
       "DatasetRequest",
       "",
       Q::kEvent,
       16,
       64,
       P::kAccessControl,
       {R::kSegmenter},
       {R::kIngest},
       "when demos of the current revision are missing for `request_period_ms` "
       "(1 s)"},
  };
}

// The task configuration and the training pipeline's results.
std::vector<TopicSpec> task_and_training_topics() {
  return {
      {T::kTaskConfig,
       "rt/coteach/task_config",
       "TaskConfig",
       "robot_id",
       Q::kLatest,
       kLatestDefault,
       kLatestDefault,
       P::kAccessControl,
       {R::kSim},
       {R::kPolicyServer},
       "on change (per demo / episode)"},
      {T::kSegmentationModel,
       "rt/coteach/segmentation/model",
       "SegmentationModel",
       "dataset",
       Q::kLatest,
       kMaxDatasets,
       kMaxDatasets,
       P::kAccessControl,
       {R::kSegmenter},
       {R::kTrainer},
       "per dataset revision, after its segments"},
      {T::kSegments,
       "rt/coteach/segmentation/segments",
       "DemoSegments",
       "dataset, demo_id",
       Q::kLatest,
       kMaxDemoInstances,
       kMaxDemoInstances,
       P::kAccessControl,
       {R::kSegmenter},
       {R::kTrainer},
       "per dataset revision (one instance per demo: late joiners get every "
       "demo)"},
  };
}

// Policies, instructions, sticks and status: what reaches the operator.
std::vector<TopicSpec> serving_topics() {
  return {
      {T::kPolicyModel,
       "rt/coteach/policy/model",
       "PolicyModel",
       "robot_name",
       Q::kLatest,
       kLatestDefault,
       kLatestDefault,
       P::kEncrypt,
       {R::kTrainer},
       {R::kPolicyServer},
       "per published version (after the publish gate)"},
      {T::kPolicyCommand,
       "rt/coteach/policy/command",
       "PolicyCommand",
       "",
       Q::kEvent,
       16,
       16,
       P::kEncrypt,
       {R::kOperator},
       {R::kPolicyServer},
       "on demand (pin, unpin, rollback)"},
      {T::kInstruction,
       "rt/coteach/instruction",
       "Instruction",
       "robot_id",
       Q::kEvent,
       32,
       64,
       P::kEncrypt,
       {R::kPolicyServer},
       {R::kDisplay, R::kSim},
       "one per live sample, plus one per stale episode"},
      {T::kJoystick,
       "rt/coteach/joystick",
       "JoystickInput",
       "robot_id",
       Q::kEvent,
       16,
       16,
       P::kAccessControl,
       {R::kSim, R::kDisplay},
       {R::kDisplay, R::kSim},
       "operator input rate (the simulator: its state rate)"},
      {T::kStatus,
       "rt/coteach/status",
       "ServiceStatus",
       "name",
       Q::kLatest,
       kLatestDefault,
       kLatestDefault,
       P::kAccessControl,
       every_role(),
       {R::kDisplay, R::kOperator},
       "`status_period_ms` (1 s) and on a change of policy version or error"},
  };
}

std::vector<TopicSpec> make_table() {
  std::vector<TopicSpec> table = recording_and_dataset_topics();
  for (auto group : {task_and_training_topics(), serving_topics()}) {
    table.insert(table.end(), group.begin(), group.end());
  }
  return table;
}

bool contains(const std::vector<Role> &roles, Role role) {
  return std::find(roles.begin(), roles.end(), role) != roles.end();
}

std::string role_list(const std::vector<Role> &roles) {
  if (roles == every_role()) return "every service";
  std::string out;
  for (Role r : roles) out += (out.empty() ? "" : ", ") + std::string(role_name(r));
  return out;
}

}  // namespace

const std::vector<Role> &all_roles() {
  static const std::vector<Role> roles = every_role();
  return roles;
}

const char *role_name(Role role) {
  switch (role) {
    case Role::kSim:
      return "sim";
    case Role::kIngest:
      return "ingest";
    case Role::kSegmenter:
      return "segmenter";
    case Role::kTrainer:
      return "trainer";
    case Role::kPolicyServer:
      return "policy_server";
    case Role::kDisplay:
      return "display";
    case Role::kOperator:
      return "operator";
  }
  return "?";
}

Role role_from_name(const std::string &name) {
  for (Role r : all_roles()) {
    if (name == role_name(r)) return r;
  }
  std::string valid;
  for (Role r : all_roles()) valid += (valid.empty() ? "" : ", ") + std::string(role_name(r));
  throw std::invalid_argument("unknown role '" + name + "' (roles: " + valid + ")");
}

const std::vector<TopicSpec> &topic_table() {
  static const std::vector<TopicSpec> table = make_table();
  return table;
}

const TopicSpec &topic_spec(TopicId id) { return topic_table().at(static_cast<std::size_t>(id)); }

bool role_publishes(Role role, const TopicSpec &spec) { return contains(spec.publishers, role); }
bool role_subscribes(Role role, const TopicSpec &spec) { return contains(spec.subscribers, role); }

std::string recipe_description(const TopicSpec &spec) {
  std::ostringstream out;
  switch (spec.recipe) {
    case Recipe::kLiveState:
      out << "`live_state`: BEST_EFFORT, VOLATILE, KEEP_LAST 1, DEADLINE (200 "
             "ms), 256 instances";
      break;
    case Recipe::kLossless:
      out << "`lossless`: RELIABLE, KEEP_ALL, 8 instances x 25000 samples, "
             "blocking write retried";
      break;
    case Recipe::kLatest:
      out << "`latest`: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1, " << spec.writer_depth
          << " instances";
      break;
    case Recipe::kEvent:
      out << "`event`: RELIABLE, VOLATILE, KEEP_LAST " << spec.writer_depth;
      if (spec.reader_depth != spec.writer_depth) out << " (readers " << spec.reader_depth << ")";
      out << ", 256 instances";
      break;
  }
  return out.str();
}

std::string topic_table_markdown() {
  std::ostringstream out;
  out << "| Topic | Type | Publishers | Subscribers | QoS recipe | Secured "
         "site | Rate |\n"
      << "|---|---|---|---|---|---|---|\n";
  for (const TopicSpec &t : topic_table()) {
    out << "| `" << t.name << "` | `" << t.type << "`";
    if (*t.key != '\0') out << " (key " << t.key << ")";
    out << " | " << role_list(t.publishers) << " | " << role_list(t.subscribers) << " | "
        << recipe_description(t) << " | "
        << (t.protection == Protection::kEncrypt ? "encrypted, access-controlled"
                                                 : "access-controlled")
        << " | " << t.rate << " |\n";
  }
  return out.str();
}

}  // namespace coteach::dds
