#include "coteach/core/primitive.hpp"

#include <stdexcept>

namespace coteach {

PrimitiveCode make_primitive(const Motion* motions, std::size_t dof) {
  PrimitiveCode code = 0;
  for (std::size_t j = 0; j < dof; ++j) {
    code |= static_cast<PrimitiveCode>(motions[j]) << (2 * j);
  }
  return code;
}

PrimitiveCode stationary_primitive(std::size_t dof) {
  PrimitiveCode code = 0;
  for (std::size_t j = 0; j < dof; ++j) {
    code |= static_cast<PrimitiveCode>(Motion::kStationary) << (2 * j);
  }
  return code;
}

std::string primitive_to_string(PrimitiveCode code, std::size_t dof) {
  std::string s(dof, '2');
  for (std::size_t j = 0; j < dof; ++j) {
    s[j] = static_cast<char>('0' + static_cast<int>(primitive_motion(code, j)));
  }
  return s;
}

PrimitiveCode primitive_from_string(std::string_view text, std::size_t dof) {
  if (text.size() != dof) {
    throw std::invalid_argument("primitive '" + std::string(text) + "' has " +
                                std::to_string(text.size()) + " digits, expected " +
                                std::to_string(dof) + " (one per joint)");
  }
  PrimitiveCode code = 0;
  for (std::size_t j = 0; j < dof; ++j) {
    const char c = text[j];
    if (c < '1' || c > '3') {
      throw std::invalid_argument("primitive '" + std::string(text) +
                                  "' has digit '" + std::string(1, c) +
                                  "'; each digit must be 1, 2 or 3");
    }
    code |= static_cast<PrimitiveCode>(c - '0') << (2 * j);
  }
  return code;
}

std::size_t primitive_agreement(PrimitiveCode a, PrimitiveCode b, std::size_t dof) {
  std::size_t n = 0;
  for (std::size_t j = 0; j < dof; ++j) {
    n += primitive_motion(a, j) == primitive_motion(b, j) ? 1 : 0;
  }
  return n;
}

}  // namespace coteach
