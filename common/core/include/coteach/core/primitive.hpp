#pragma once
// Action primitives: per-joint motion classes packed into one integer.
#include <cstdint>
#include <string>
#include <string_view>

namespace coteach {

/// Per-joint motion class, numbered as in the paper.
enum class Motion : std::uint8_t {
  kPositive = 1,    ///< positive velocity (counter-clockwise about the joint axis)
  kStationary = 2,  ///< stationary or noisy perturbation
  kNegative = 3,    ///< negative velocity (clockwise)
};

/// An action primitive: 2 bits per joint, joint j in bits [2j, 2j+1], value = Motion (1..3).
/// Written as a string of digits in robot joint order, e.g. "1223".
using PrimitiveCode = std::uint64_t;

PrimitiveCode make_primitive(const Motion* motions, std::size_t dof);
inline Motion primitive_motion(PrimitiveCode code, std::size_t joint) {
  return static_cast<Motion>((code >> (2 * joint)) & 0x3u);
}
/// All joints stationary ("22…2").
PrimitiveCode stationary_primitive(std::size_t dof);
std::string primitive_to_string(PrimitiveCode code, std::size_t dof);
/// Parses "1223"; throws std::invalid_argument naming the problem if a digit is not 1..3 or the
/// length differs from dof.
PrimitiveCode primitive_from_string(std::string_view text, std::size_t dof);
/// Number of joints whose classes agree.
std::size_t primitive_agreement(PrimitiveCode a, PrimitiveCode b, std::size_t dof);

}  // namespace coteach
