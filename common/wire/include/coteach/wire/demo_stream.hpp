#pragma once
// Demonstrations on the lossless demo streams (BEGIN, SAMPLEs, END): the messages of a recorded
// demonstration, and their reassembly with a check that nothing was lost. Pure C++ on the message
// types (no DDS entities); one thread.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/msg/RobotState.h"

namespace coteach::wire {

struct AssembledDemo {
  std::string dataset;    ///< empty on a robot's recording stream
  std::string robot_id;
  std::string demo_id;
  bool complete = false;  ///< END seen and its sample_count equals the samples received
  std::string problem;    ///< why it is not complete
  Demonstration demo;     ///< name = demo_id; objects from the BEGIN marker
};

/// Most task objects a recording may name (a real task has a handful).
inline constexpr std::size_t kMaxTaskObjects = 256;

class DemoAssembler {
 public:
  explicit DemoAssembler(const RobotModel& robot) : robot_(robot) {}

  /// Returns a finished demo on END (complete or not), or on a BEGIN that interrupts an
  /// unfinished one (that one incomplete). Demos in flight are told apart by dataset and robot id.
  std::vector<AssembledDemo> feed(const msg::DemoEvent& event);

 private:
  struct Open {
    std::string demo_id;
    std::vector<msg::RobotState> samples;  // none once there is a problem
    std::uint64_t received = 0;            // SAMPLE events, kept or not
    std::string problem;
    std::vector<TaskObject> objects;
  };
  using Key = std::pair<std::string, std::string>;  // dataset, robot id
  AssembledDemo finish(const Key& key, Open& open, bool ended, std::uint64_t announced);

  const RobotModel& robot_;
  std::map<Key, Open> open_;
};

/// Sample i of demo as a wire message (stamp = time_offset + demo time) [s, rad, rad/s, m].
msg::RobotState state_message(const std::string& robot_id, const Demonstration& demo,
                              std::size_t i, double time_offset, std::uint64_t sequence);
/// A robot state sample as a wire message [s, rad, rad/s, m].
msg::RobotState state_message(const std::string& robot_id, double stamp, std::uint64_t sequence,
                              const Eigen::VectorXd& position, const Eigen::VectorXd& velocity,
                              const Pose& pose);

/// The BEGIN, SAMPLE ... SAMPLE, END events of demo, in order.
std::vector<msg::DemoEvent> demo_events(const std::string& dataset, const std::string& robot_id,
                                        const std::string& demo_id, const Demonstration& demo);

/// Longest stem safe_file_stem returns [bytes].
inline constexpr std::size_t kMaxFileStem = 128;

/// A file-name-safe version of a demo id (letters, digits, '-', '_', '.'; others become '_'),
/// cut to kMaxFileStem bytes.
std::string safe_file_stem(const std::string& demo_id);

}  // namespace coteach::wire
