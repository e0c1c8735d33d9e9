#pragma once
// The one topic table of the project: for every DDS topic its name, IDL type,
// QoS recipe and depths, protection on a secured site, and which services
// publish and subscribe to it. The typed topic constants (topics.hpp) build
// every service's readers and writers from it, the security command writes the
// governance and each service's permissions from it, and `coteach topics
// --markdown` prints docs/topics.md's table from it, so a topic's type, QoS and
// access rules live in one place. Pure C++: no Fast DDS, so the CLI and unit
// tests use it as is.
#include <string>
#include <vector>

namespace coteach::dds {

/// What a participant is, for the topic table and the permissions a site issues
/// to it.
enum class Role {
  kSim,           ///< coteach-sim, or a robot bridge: the robot's computer
  kIngest,        ///< coteach-ingest
  kSegmenter,     ///< coteach-segmenter
  kTrainer,       ///< coteach-trainer
  kPolicyServer,  ///< coteach-policy-server
  kDisplay,       ///< coteach-display
  kOperator,      ///< an operator's or monitoring tool: policy commands, service
                  ///< status
};

/// Every role, in the order above.
const std::vector<Role> &all_roles();
/// "sim", "ingest", "segmenter", "trainer", "policy_server", "display",
/// "operator".
const char *role_name(Role role);
/// Throws std::invalid_argument listing the valid names.
Role role_from_name(const std::string &name);

/// The QoS recipes of qos.hpp (docs/topics.md, "Why these QoS").
enum class Recipe {
  kLiveState,  ///< BEST_EFFORT, VOLATILE, KEEP_LAST 1, DEADLINE, 256 instances
  kLossless,   ///< RELIABLE, KEEP_ALL, 8 instances x 25000 samples, blocking
               ///< write
  kLatest,     ///< RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per instance, `instances`
               ///< of them
  kEvent,      ///< RELIABLE, VOLATILE, KEEP_LAST depth, 256 instances
};

/// What a secured site's governance asks of a topic. Every topic is
/// access-controlled (only the roles below may read or write it); encrypted
/// topics are also AES-GCM encrypted, payload and metadata, and hidden from
/// unauthorised discovery.
enum class Protection {
  kAccessControl,
  kEncrypt,
};

enum class TopicId {
  kLiveState,
  kDemoState,
  kDataset,
  kDatasetDemo,
  kDatasetRequest,
  kTaskConfig,
  kSegmentationModel,
  kSegments,
  kPolicyModel,
  kPolicyCommand,
  kInstruction,
  kJoystick,
  kStatus,
};

struct TopicSpec {
  TopicId id;
  const char *name;  ///< DDS topic name (ROS 2 mapping: "rt/" + the ROS topic name)
  const char *type;  ///< IDL type in module coteach::msg, e.g. "RobotState"
  const char *key;   ///< key fields in words, or "" for an unkeyed topic
  Recipe recipe;
  /// kEvent: the writer's KEEP_LAST depth; kLatest: max instances (both sides);
  /// else unused.
  int writer_depth;
  /// kEvent: the readers' KEEP_LAST depth; kLatest: equals writer_depth; else
  /// unused.
  int reader_depth;
  Protection protection;
  std::vector<Role> publishers;
  std::vector<Role> subscribers;
  const char *rate;  ///< when it is published, in words (for docs/topics.md)
};

/// Every topic, in TopicId order.
const std::vector<TopicSpec> &topic_table();
const TopicSpec &topic_spec(TopicId id);

bool role_publishes(Role role, const TopicSpec &spec);
bool role_subscribes(Role role, const TopicSpec &spec);

/// "live_state: BEST_EFFORT, VOLATILE, KEEP_LAST 1, ..." for the docs.
std::string recipe_description(const TopicSpec &spec);

/// The Markdown table of docs/topics.md, "Topics in use" (`coteach topics
/// --markdown`).
std::string topic_table_markdown();

}  // namespace coteach::dds
