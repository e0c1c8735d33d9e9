#pragma once
// `coteach security init | issue | check`: the site's PKI and DDS Security documents
// (docs/deployment.md, "Security"). Keys and certificates come from Debian's `openssl`
// program; the governance and permissions are written from the topic table.
#include <CLI/CLI.hpp>

#include <string>

namespace coteach::cli {

class SecurityCommand {
 public:
  explicit SecurityCommand(CLI::App& app);
  bool selected() const;
  int run();

 private:
  int init() const;
  int issue() const;
  int check() const;

  CLI::App* cmd_ = nullptr;
  CLI::App* init_ = nullptr;
  CLI::App* issue_ = nullptr;
  CLI::App* check_ = nullptr;
  std::string dir_;
  std::string organization_ = "coteach site";
  int days_ = 0;
  std::string name_;
  std::string role_;
  bool renew_ = false;
};

}  // namespace coteach::cli
