#include "security_command.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <random>
#include <stdexcept>

#include "coteach/dds/security_documents.hpp"
#include "coteach/dds/topic_table.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/error.hpp"
#include "subprocess.hpp"
#include "validators.hpp"

namespace coteach::cli {
namespace fs = std::filesystem;

namespace {

constexpr const char* kDiscoveryRole = "discovery_server";  // an identity with no topics
constexpr int kWarnDays = 30;  // `check` warns this long before a certificate expires

void openssl(const std::vector<std::string>& args, const fs::path& dir) {
  std::vector<std::string> argv = {"openssl"};
  argv.insert(argv.end(), args.begin(), args.end());
  run_program_checked(argv, dir, "openssl");
}

// "YYYY-MM-DDTHH:MM:SS" (UTC), `days` from now.
std::string utc_time(int days) {
  const std::time_t t = std::time(nullptr) + static_cast<std::time_t>(days) * 86400;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string read_small_file(const fs::path& path) {
  std::ifstream in(path);
  if (!in) {
    throw io::InputError(path.string(), 0, "", "cannot be read (made by `coteach security init`)");
  }
  std::string line;
  std::getline(in, line);
  return line;
}

// A scratch directory beside the final one: renamed into place only when complete.
fs::path scratch_dir(const fs::path& final_dir) {
  const fs::path tmp = final_dir.parent_path() /
                       ("." + final_dir.filename().string() + ".tmp-" + std::to_string(getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  fs::permissions(tmp, fs::perms::owner_all, fs::perm_options::replace);
  return tmp;
}

void make_key(const fs::path& dir, const std::string& file) {
  openssl({"genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out", file},
          dir);
  fs::permissions(dir / file, fs::perms::owner_read | fs::perms::owner_write,
                  fs::perm_options::replace);
}

// A self-signed P-256 CA. keyUsage includes digitalSignature: the permissions CA signs the
// governance and permissions documents with it (docs/deployment.md).
void make_ca(const fs::path& dir, const std::string& stem, const std::string& organization,
             const std::string& common_name, int days) {
  make_key(dir, stem + ".key");
  openssl({"req", "-x509", "-new", "-sha256", "-key", stem + ".key", "-out", stem + ".pem",
           "-days", std::to_string(days), "-subj", "/O=" + organization + "/CN=" + common_name,
           "-addext", "basicConstraints=critical,CA:TRUE", "-addext",
           "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"},
          dir);
}

void sign_document(const fs::path& dir, const std::string& xml, const std::string& p7s,
                   const fs::path& ca_dir) {
  openssl({"smime", "-sign", "-text", "-in", xml, "-out", p7s, "-signer",
           (ca_dir / "permissions_ca.pem").string(), "-inkey",
           (ca_dir / "permissions_ca.key").string()},
          dir);
}

std::string random_serial() {
  std::random_device rd;
  std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) | rd();
  v &= 0x7fffffffffffffffULL;  // positive
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(v));
  return buf;
}

bool plain_name(const std::string& name) {
  if (name.empty() || name.front() == '.' || name.size() > 64) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.')) {
      return false;
    }
  }
  return true;
}

// The role an identity gets: --role, or the identity's name when it is a role's.
std::optional<dds::Role> identity_role(const std::string& name, const std::string& role) {
  const std::string r = role.empty() ? name : role;
  if (r == kDiscoveryRole) return std::nullopt;
  try {
    return dds::role_from_name(r);
  } catch (const std::invalid_argument& e) {
    throw io::InputError("--role", 0, "", std::string(e.what()) + " or " + kDiscoveryRole +
                                              (role.empty() ? "; give --role" : ""));
  }
}

}  // namespace

SecurityCommand::SecurityCommand(CLI::App& app) {
  cmd_ = app.add_subcommand("security", "site PKI and DDS Security documents (docs/deployment.md)");
  cmd_->require_subcommand(1);
  init_ = cmd_->add_subcommand("init",
                               "create the site's identity and permissions CAs and its governance");
  init_->add_option("--out", dir_, "new security directory (must not exist or be empty)")
      ->required()
      ->check(non_empty());
  init_->add_option("--organization", organization_, "O= of every certificate subject")
      ->capture_default_str();
  init_->add_option("--days", days_, "validity of the CAs [days] (default 3650)")
      ->check(count_in(1, 36500));
  issue_ = cmd_->add_subcommand(
      "issue", "issue an identity: key, certificate and signed permissions from the topic table");
  issue_->add_option("name", name_, "identity name (the service's name; a subdirectory of DIR)")
      ->required();
  issue_->add_option("--dir", dir_, "the site's security directory (coteach security init)")
      ->required()
      ->check(CLI::ExistingDirectory);
  issue_->add_option("--role", role_,
                     "sim, ingest, segmenter, trainer, policy_server, display, operator or "
                     "discovery_server (default: the name)");
  issue_->add_option("--days", days_, "validity [days] (default 365)")->check(count_in(1, 36500));
  issue_->add_flag("--renew", renew_,
                   "replace an existing identity (the old one is kept as NAME.replaced-TIME)");
  check_ = cmd_->add_subcommand(
      "check", "verify every identity against the site's CAs and its expiry (exit 1 on a problem)");
  check_->add_option("--dir", dir_, "the site's security directory")
      ->required()
      ->check(CLI::ExistingDirectory);
}

bool SecurityCommand::selected() const { return cmd_->parsed(); }

int SecurityCommand::run() {
  if (init_->parsed()) return init();
  if (issue_->parsed()) return issue();
  return check();
}

int SecurityCommand::init() const {
  const fs::path dir = fs::absolute(dir_).lexically_normal();
  if (fs::exists(dir) && !(fs::is_directory(dir) && fs::is_empty(dir))) {
    throw io::InputError(dir.string(), 0, "--out",
                         "exists and is not empty: refusing to replace a site's CAs (they sign "
                         "every identity)");
  }
  try {
    (void)dds::subject_name("x", organization_);
  } catch (const std::invalid_argument& e) {
    throw io::InputError("--organization", 0, "", e.what());
  }
  const int days = days_ > 0 ? days_ : 3650;
  fs::create_directories(dir.parent_path());
  const fs::path tmp = scratch_dir(dir);
  try {
    std::cerr << "coteach security: identity CA\n";
    make_ca(tmp, "identity_ca", organization_, "coteach identity CA", days);
    std::cerr << "coteach security: permissions CA\n";
    make_ca(tmp, "permissions_ca", organization_, "coteach permissions CA", days);
    io::write_file_atomic(tmp / "organization", organization_ + "\n");
    io::write_file_atomic(tmp / "governance.xml", dds::governance_xml());
    sign_document(tmp, "governance.xml", "governance.p7s", tmp);
    if (fs::exists(dir)) fs::remove(dir);  // the empty directory
    fs::rename(tmp, dir);
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
  std::cout << "site security in " << dir.string() << ": identity_ca.pem, permissions_ca.pem, "
            << "governance.p7s (valid " << days << " days; the .key files are the CAs' private "
            << "keys: keep them off the site's hosts)\n";
  return 0;
}

int SecurityCommand::issue() const {
  const fs::path dir = fs::absolute(dir_).lexically_normal();
  if (!plain_name(name_)) {
    throw io::InputError(name_, 0, "name",
                         "an identity name is letters, digits, '_', '-', '.', at most 64, not "
                         "starting with '.'");
  }
  const std::optional<dds::Role> role = identity_role(name_, role_);
  for (const char* f : {"identity_ca.pem", "identity_ca.key", "permissions_ca.pem",
                        "permissions_ca.key", "organization"}) {
    if (!fs::is_regular_file(dir / f)) {
      throw io::InputError((dir / f).string(), 0, "--dir",
                           "missing: not a site directory made by `coteach security init`");
    }
  }
  const std::string organization = read_small_file(dir / "organization");
  const fs::path final_dir = dir / name_;
  if (fs::exists(final_dir) && !renew_) {
    throw io::InputError(final_dir.string(), 0, "name",
                         "exists: give --renew to replace it (certificate rotation)");
  }
  const int days = days_ > 0 ? days_ : 365;
  const fs::path tmp = scratch_dir(final_dir);
  try {
    make_key(tmp, "key.pem");
    openssl({"req", "-new", "-sha256", "-key", "key.pem", "-out", "cert.csr", "-subj",
             "/O=" + organization + "/CN=" + name_},
            tmp);
    io::write_file_atomic(tmp / "ext.cnf",
                          "basicConstraints=critical,CA:FALSE\n"
                          "keyUsage=critical,digitalSignature,keyAgreement\n");
    openssl({"x509", "-req", "-sha256", "-in", "cert.csr", "-CA",
             (dir / "identity_ca.pem").string(), "-CAkey", (dir / "identity_ca.key").string(),
             "-set_serial", random_serial(), "-days", std::to_string(days), "-extfile", "ext.cnf",
             "-out", "cert.pem"},
            tmp);
    fs::remove(tmp / "cert.csr");
    fs::remove(tmp / "ext.cnf");
    io::write_file_atomic(tmp / "permissions.xml",
                          dds::permissions_xml(name_, dds::subject_name(name_, organization), role,
                                               utc_time(0), utc_time(days)));
    sign_document(tmp, "permissions.xml", "permissions.p7s", dir);
    if (fs::exists(final_dir)) {
      const fs::path old = dir / (name_ + ".replaced-" + utc_time(0));
      fs::rename(final_dir, old);
      std::cout << "previous identity kept as " << old.string() << "\n";
    }
    fs::rename(tmp, final_dir);
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
  std::cout << "issued " << name_ << " (role " << (role ? dds::role_name(*role) : kDiscoveryRole)
            << "): " << final_dir.string() << "/{cert.pem,key.pem,permissions.p7s}, valid until "
            << utc_time(days) << " UTC\n";
  return 0;
}

int SecurityCommand::check() const {
  const fs::path dir = fs::absolute(dir_).lexically_normal();
  int problems = 0;
  auto verify_signed = [&](const fs::path& p7s) {
    const ProgramResult r =
        run_program({"openssl", "smime", "-verify", "-text", "-in", p7s.string(), "-CAfile",
                     (dir / "permissions_ca.pem").string(), "-out", "/dev/null"},
                    dir, "openssl");
    return r.exit_code == 0;
  };
  if (!verify_signed(dir / "governance.p7s")) {
    std::cout << "governance.p7s: NOT signed by this site's permissions CA\n";
    ++problems;
  }
  std::vector<fs::path> identities;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_directory() && fs::exists(e.path() / "cert.pem") &&
        e.path().filename().string().find(".replaced-") == std::string::npos &&
        e.path().filename().string().front() != '.') {
      identities.push_back(e.path());
    }
  }
  std::sort(identities.begin(), identities.end());
  for (const fs::path& id : identities) {
    const std::string cert = (id / "cert.pem").string();
    std::string state = "ok";
    if (run_program({"openssl", "x509", "-checkend", "0", "-noout", "-in", cert}, dir,
                    "openssl").exit_code != 0) {
      state = "EXPIRED: renew with `coteach security issue " + id.filename().string() +
              " --renew --dir " + dir.string() + "`";
    } else if (run_program({"openssl", "verify", "-CAfile", (dir / "identity_ca.pem").string(),
                            cert},
                           dir, "openssl").exit_code != 0) {
      state = "certificate NOT issued by this site's identity CA";
    } else if (!verify_signed(id / "permissions.p7s")) {
      state = "permissions NOT signed by this site's permissions CA";
    } else if (run_program({"openssl", "x509", "-checkend", std::to_string(kWarnDays * 86400),
                            "-noout", "-in", cert},
                           dir, "openssl").exit_code != 0) {
      state = "expires within " + std::to_string(kWarnDays) + " days: renew soon";
    }
    const ProgramResult end =
        run_program({"openssl", "x509", "-enddate", "-noout", "-in", cert}, dir, "openssl");
    std::string until = end.output.substr(0, end.output.find('\n'));
    if (until.rfind("notAfter=", 0) == 0) until = until.substr(9);
    std::cout << id.filename().string() << ": " << state << " (until " << until << ")\n";
    if (state != "ok" && state.rfind("expires within", 0) != 0) ++problems;
  }
  std::cout << identities.size() << " identities, " << problems << " problem(s)\n";
  return problems == 0 ? 0 : 1;
}

}  // namespace coteach::cli
