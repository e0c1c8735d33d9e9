#include "journal.hpp"

#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "coteach/io/error.hpp"
#include "coteach/io/text_file.hpp"

namespace coteach::ingest {
namespace {

// One line per event; bytes that are not UTF-8 (ids come from the wire) are replaced (U+FFFD)
// rather than ending the service with an exception.
std::string dump_line(const nlohmann::ordered_json& j) {
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace

const std::vector<JournalDemo> Journal::kNone;

Journal::Journal(std::filesystem::path path) : path_(std::move(path)) {
  if (!std::filesystem::exists(path_)) return;
  const std::string text = io::read_text_file(path_, io::InputKind::kJournal);
  std::istringstream in(text);
  std::string line;
  int number = 0;
  const bool torn_tail = !text.empty() && text.back() != '\n';
  std::size_t consumed = 0;
  while (std::getline(in, line)) {
    ++number;
    consumed += line.size() + 1;
    if (line.empty()) continue;
    const bool last = consumed >= text.size();
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception&) {
      if (last && torn_tail) {
        spdlog::warn("{}:{}: torn last line dropped (the process stopped while writing it)",
                     path_.string(), number);
        break;
      }
      throw io::InputError(path_.string(), number, "", "not a JSON object");
    }
    auto field = [&](const char* name) -> const nlohmann::json& {
      if (!j.is_object() || !j.contains(name)) {
        throw io::InputError(path_.string(), number, name, "missing");
      }
      return j[name];
    };
    try {
      const std::string event = field("event").get<std::string>();
      const std::string dataset = field("dataset").get<std::string>();
      const std::uint64_t revision = field("revision").get<std::uint64_t>();
      if (event == "announce") {
        Entry e;
        e.revision = revision;
        for (const auto& d : field("demos")) {
          e.demos.push_back({d.at("id").get<std::string>(), d.at("file").get<std::string>(),
                             d.at("samples").get<std::uint64_t>(),
                             d.at("sha256").get<std::string>()});
        }
        auto it = std::find_if(datasets_.begin(), datasets_.end(),
                               [&](const auto& p) { return p.first == dataset; });
        if (it == datasets_.end()) {
          datasets_.emplace_back(dataset, std::move(e));
        } else {
          it->second = std::move(e);
        }
      } else if (event == "publish") {
        ++published_;
      } else {
        throw io::InputError(path_.string(), number, "event",
                             "'" + event + "' is not announce or publish");
      }
    } catch (const nlohmann::json::exception& e) {
      throw io::InputError(path_.string(), number, "", std::string("bad entry: ") + e.what());
    }
  }
  if (torn_tail) {
    // Cut the torn line off, so the next entry starts on a line of its own.
    std::filesystem::resize_file(path_, text.rfind('\n') == std::string::npos
                                            ? 0
                                            : text.rfind('\n') + 1);
  }
}

std::uint64_t Journal::revision(const std::string& dataset) const {
  for (const auto& [name, e] : datasets_) {
    if (name == dataset) return e.revision;
  }
  return 0;
}

const std::vector<JournalDemo>& Journal::announced(const std::string& dataset) const {
  for (const auto& [name, e] : datasets_) {
    if (name == dataset) return e.demos;
  }
  return kNone;
}

void Journal::append(const std::string& line) {
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw std::runtime_error("cannot open journal " + path_.string() + ": " +
                             std::strerror(errno));
  }
  const std::string text = line + "\n";
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      throw std::runtime_error("cannot write journal " + path_.string() + ": " +
                               std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  ::fsync(fd);
  ::close(fd);
}

void Journal::record_announcement(const std::string& dataset, std::uint64_t revision,
                                  const std::vector<JournalDemo>& demos, double stamp) {
  nlohmann::ordered_json j;
  j["event"] = "announce";
  j["dataset"] = dataset;
  j["revision"] = revision;
  j["stamp"] = stamp;
  j["demos"] = nlohmann::ordered_json::array();
  for (const auto& d : demos) {
    j["demos"].push_back({{"id", d.id}, {"file", d.file}, {"samples", d.samples},
                          {"sha256", d.sha256}});
  }
  append(dump_line(j));
  auto it = std::find_if(datasets_.begin(), datasets_.end(),
                         [&](const auto& p) { return p.first == dataset; });
  if (it == datasets_.end()) {
    datasets_.emplace_back(dataset, Entry{revision, demos});
  } else {
    it->second = Entry{revision, demos};
  }
}

void Journal::record_publication(const std::string& dataset, std::uint64_t revision,
                                 const std::string& demo_id, std::uint64_t samples,
                                 const std::string& reason, double stamp) {
  nlohmann::ordered_json j;
  j["event"] = "publish";
  j["dataset"] = dataset;
  j["revision"] = revision;
  j["stamp"] = stamp;
  j["demo"] = demo_id;
  j["samples"] = samples;
  j["reason"] = reason;
  append(dump_line(j));
  ++published_;
}

}  // namespace coteach::ingest
