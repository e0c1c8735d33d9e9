#pragma once
// Command-line values checked where they are parsed (docs/cli.md, "Bad input"): numbers finite and
// in range, counts bounded so that a typo cannot run for hours, strings and paths non-empty, input
// files regular files. A failed check is a CLI::ValidationError naming the option (exit 2).
#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>

#include "coteach/io/input_file.hpp"

namespace coteach::cli {

inline std::string quoted_value(const std::string& s) { return "'" + io::excerpt(s) + "'"; }

/// An integer in [lo, hi] (no sign wrap-around: "-1" is not 2^64 - 1).
inline CLI::Validator count_in(std::int64_t lo, std::int64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        std::int64_t v = 0;
        const char* b = s.data() + (!s.empty() && s.front() == '+');
        const auto r = std::from_chars(b, s.data() + s.size(), v);
        if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
          return "expected an integer, found " + quoted_value(s);
        }
        if (v < lo || v > hi) {
          return "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], found " +
                 std::to_string(v);
        }
        return {};
      },
      "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

/// Any unsigned 64-bit integer (seeds), without wrap-around of negative numbers.
inline CLI::Validator unsigned_integer() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::uint64_t v = 0;
        const char* b = s.data() + (!s.empty() && s.front() == '+');
        const auto r = std::from_chars(b, s.data() + s.size(), v);
        if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
          return "expected an integer in [0, 18446744073709551615], found " + quoted_value(s);
        }
        return {};
      },
      "UINT64");
}

/// A finite number in the interval (open ends when lo_open / hi_open); unit for messages.
inline CLI::Validator number_in(double lo, double hi, bool lo_open, bool hi_open,
                                const std::string& unit = "") {
  auto text = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  const std::string range = std::string(lo_open ? "(" : "[") + text(lo) + ", " +
                            (std::isinf(hi) ? std::string("inf") : text(hi)) +
                            (hi_open ? ")" : "]") + (unit.empty() ? "" : " " + unit);
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        double v = 0;
        const char* b = s.data() + (!s.empty() && s.front() == '+');
        const auto r = std::from_chars(b, s.data() + s.size(), v);
        if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
          return "expected a number, found " + quoted_value(s);
        }
        if (!std::isfinite(v)) return "must be a finite number, found " + quoted_value(s);
        const bool ok = (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
        if (!ok) return "must be in " + range + ", found " + quoted_value(s);
        return {};
      },
      "NUMBER in " + range);
}

/// A finite number (ranges checked later, with the parameters they belong to).
inline CLI::Validator finite_number() {
  return number_in(-HUGE_VAL, HUGE_VAL, true, true);
}

inline CLI::Validator non_empty() {
  return CLI::Validator(
      [](std::string& s) -> std::string { return s.empty() ? "must not be empty" : ""; },
      "NON-EMPTY");
}

/// An existing regular file (a directory, FIFO or device is refused without opening it).
inline CLI::Validator regular_file() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        if (s.empty()) return "must not be empty";
        const std::string why = io::not_a_regular_file(s);
        return why.empty() ? "" : quoted_value(s) + " " + why;
      },
      "FILE");
}

}  // namespace coteach::cli
