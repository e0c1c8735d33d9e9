#pragma once
// Reassembles recorded demonstrations from the lossless demo stream (BEGIN, SAMPLEs, END) and
// checks that nothing was lost. Pure C++ on the message types; one thread.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"
#include "coteach/msg/RobotState.h"

namespace coteach::ingest {

struct AssembledDemo {
  std::string robot_id;
  std::string demo_id;
  bool complete = false;  ///< END seen and its sample_count equals the samples received
  std::string problem;    ///< why it is not complete
  Demonstration demo;     ///< name = demo_id; objects from the BEGIN marker
};

class DemoAssembler {
 public:
  explicit DemoAssembler(const RobotModel& robot) : robot_(robot) {}

  /// Returns a finished demo on END (complete or not), or on a BEGIN that interrupts an
  /// unfinished one (that one incomplete).
  std::vector<AssembledDemo> feed(const msg::DemoEvent& event);

 private:
  struct Open {
    std::string demo_id;
    std::vector<msg::RobotState> samples;
    std::string problem;
    std::vector<TaskObject> objects;
  };
  AssembledDemo finish(const std::string& robot_id, Open& open, bool ended,
                       std::uint64_t announced);

  const RobotModel& robot_;
  std::map<std::string, Open> open_;  // per robot id
};

/// A file-name-safe version of a demo id (letters, digits, '-', '_', '.'; others become '_').
std::string safe_file_stem(const std::string& demo_id);

}  // namespace coteach::ingest
