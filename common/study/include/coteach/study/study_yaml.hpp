#pragma once
// The study configuration file (config/study.yaml, documented in docs/study.md). Every key is
// optional (missing keys keep the built-in defaults, which equal config/study.yaml); unknown keys
// and bad values are rejected with coteach::io::InputError naming file, line and field.
#include <filesystem>
#include <string>

#include "coteach/study/study.hpp"

namespace coteach::study {

/// Parses text on top of `defaults`; participants and seed are not part of the file.
StudyConfig parse_study_config(const std::string& text, const std::string& source_name,
                               const StudyConfig& defaults = StudyConfig{});
StudyConfig load_study_config(const std::filesystem::path& path,
                              const StudyConfig& defaults = StudyConfig{});

}  // namespace coteach::study
