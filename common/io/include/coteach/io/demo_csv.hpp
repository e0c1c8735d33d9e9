#pragma once
// Demonstration recordings as CSV (docs/formats.md, "Demonstration CSV").
#include <filesystem>
#include <istream>
#include <string>

#include "coteach/core/demonstration.hpp"
#include "coteach/core/robot.hpp"

namespace coteach::io {

/// Bounds on recorded values, so that every sum and square the model takes stays finite and a
/// value that would break it is named at its row (docs/formats.md): |time| [s], every other
/// column (positions [rad], velocities [rad/s], pose [m, rad]) and the velocities computed from
/// positions, and the shortest time step [s].
inline constexpr double kMaxCsvTime = 1e10;
inline constexpr double kMaxCsvValue = 1e6;
inline constexpr double kMinCsvTimeStep = 1e-6;

/// Reads a demonstration; name = file stem, objects empty (the manifest supplies them).
/// Missing velocity columns are computed by central differences, missing pose columns by forward
/// kinematics. Throws InputError naming file, line and column.
Demonstration load_demo_csv(const std::filesystem::path& path, const RobotModel& robot);

/// Same, from a stream; source_name is used in error messages and its stem as the name.
Demonstration parse_demo_csv(std::istream& in, const std::string& source_name,
                             const RobotModel& robot);

/// Writes time, <joint>.pos, <joint>.vel and ee.x/y/z/pitch columns with 9 significant digits,
/// atomically. Throws std::invalid_argument when the matrices do not match the robot or time.
void write_demo_csv(const std::filesystem::path& path, const Demonstration& demo,
                    const RobotModel& robot);

}  // namespace coteach::io
