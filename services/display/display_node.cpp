#include "display_node.hpp"

#include <spdlog/spdlog.h>

#include <cmath>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/sim/excavator_sim.hpp"

namespace coteach::display {
namespace {

using namespace std::chrono_literals;

double seconds(dds::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

RobotModel load_robot_or_default(const std::filesystem::path& path) {
  return path.empty() ? sim::default_excavator() : io::load_robot(path);
}

}  // namespace

DisplayConfig load_display_config(const app::LaunchOptions& options) {
  DisplayConfig c;
  app::ConfigMap m = app::load_config(options, c.common, "display");
  m.optional_path("snapshot_file", c.snapshot_file);
  m.optional("snapshot_period_ms", c.snapshot_period_ms);
  if (c.snapshot_period_ms < 10) m.fail("snapshot_period_ms", "must be >= 10");
  m.optional_path("record_file", c.record_file);
  m.optional("status_period_ms", c.status_period_ms);
  if (c.status_period_ms < 10) m.fail("status_period_ms", "must be >= 10");
  m.optional("http_enabled", c.http_enabled);
  m.optional("http_bind", c.http.bind);
  if (c.http.bind.empty()) m.fail("http_bind", "must not be empty (127.0.0.1 = this machine only)");
  m.optional("http_port", c.http.port);
  if (c.http.port < 0 || c.http.port > 65535) m.fail("http_port", "must be in [0, 65535]");
  m.optional("http_threads", c.http.threads);
  if (c.http.threads < 4 || c.http.threads > 256) m.fail("http_threads", "must be in [4, 256]");
  m.optional("mode", c.mode);
  if (c.mode != "bars" && c.mode != "circles" && c.mode != "none") {
    m.fail("mode", "must be 'bars', 'circles' or 'none'");
  }
  m.optional_path("robot", c.robot);
  m.optional("pattern", c.pattern);
  m.optional("robot_id", c.robot_id);
  m.optional("match_band", c.match_band);
  if (!(c.match_band > 0.0 && c.match_band <= 1.0)) m.fail("match_band", "must be in (0, 1]");
  m.optional("deadzone", c.deadzone);
  if (!(c.deadzone >= 0.0 && c.deadzone < 0.5)) m.fail("deadzone", "must be in [0, 0.5)");
  m.optional("stale_periods", c.stale_periods);
  if (c.stale_periods < 1) m.fail("stale_periods", "must be >= 1");
  m.optional("update_rate_hz", c.update_rate_hz);
  if (!(c.update_rate_hz >= 1.0 && c.update_rate_hz <= 100.0)) {
    m.fail("update_rate_hz", "must be in [1, 100]");
  }
  m.optional("accept_browser_joystick", c.accept_browser_joystick);
  m.optional("tool_name", c.tool_name);
  if (c.tool_name.empty()) m.fail("tool_name", "must not be empty (the default is 'tool')");
  const RobotModel robot = load_robot_or_default(c.robot);
  if (robot.find_pattern(c.pattern) == nullptr) {
    m.fail("pattern", "robot '" + robot.name + "' has no control pattern '" + c.pattern + "'");
  }
  m.finish();
  return c;
}

DisplayNode::DisplayNode(DisplayConfig config) : config_(std::move(config)) {
  layout_ = make_layout(load_robot_or_default(config_.robot), config_.pattern);
  view_options_.match_band = config_.match_band;
  view_options_.deadzone = config_.deadzone;
  view_options_.stale_after = config_.stale_periods / config_.update_rate_hz;
  view_options_.tool_name = config_.tool_name;
  selected_ = config_.robot_id;
  browser_robot_ = selected_;
  if (!config_.record_file.empty()) {
    record_.open(config_.record_file, std::ios::app);
    if (!record_) {
      throw std::runtime_error("cannot open record_file " + config_.record_file.string());
    }
  }
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name);
  auto& p = *participant_;
  instruction_in_ = std::make_unique<dds::Reader<msg::InstructionPubSubType>>(
      p, dds::topics::kInstruction, dds::qos::event_reader(64), 1024);
  joystick_in_ = std::make_unique<dds::Reader<msg::JoystickInputPubSubType>>(
      p, dds::topics::kJoystick, dds::qos::event_reader(16), 64);
  status_in_ = std::make_unique<dds::Reader<msg::ServiceStatusPubSubType>>(
      p, dds::topics::kStatus, dds::qos::latest_reader(), 256);
  if (config_.accept_browser_joystick) {
    joystick_out_ = std::make_unique<dds::Writer<msg::JoystickInputPubSubType>>(
        p, dds::topics::kJoystick, dds::qos::event_writer(16));
  }
  status_ = std::make_unique<app::StatusReporter>(p, config_.common.name);
  auto notify = [this] { wakeup_.notify(); };
  instruction_in_->set_notify(notify);
  joystick_in_->set_notify(notify);
  status_in_->set_notify(notify);
  if (config_.http_enabled) {
    nlohmann::ordered_json layout = layout_json(layout_);
    layout["mode"] = config_.mode;
    layout["update_rate_hz"] = config_.update_rate_hz;
    layout["stale_after"] = view_options_.stale_after;
    layout["match_band"] = config_.match_band;
    layout["deadzone"] = config_.deadzone;
    layout["accept_browser_joystick"] = config_.accept_browser_joystick;
    DisplayHttpServer::JoystickHandler handler;
    if (config_.accept_browser_joystick) {
      handler = [this](const std::string& body) { return accept_browser_joystick(body); };
    }
    http_ = std::make_unique<DisplayHttpServer>(config_.http, layout.dump(), hub_,
                                                std::move(handler));
  }
}

DisplayNode::~DisplayNode() {
  hub_.close();
  http_.reset();  // joins the HTTP threads before the DDS entities they never touch go
  instruction_in_.reset();
  joystick_in_.reset();
  status_in_.reset();
  joystick_out_.reset();
  status_.reset();
  participant_.reset();
}

void DisplayNode::write_snapshot() {
  if (config_.snapshot_file.empty()) return;
  try {
    io::write_file_atomic(config_.snapshot_file, model_.to_json().dump(2) + "\n");
    ++counters_["snapshots"];
  } catch (const std::exception& e) {
    spdlog::warn("snapshot: {}", e.what());
  }
}

std::string DisplayNode::accept_browser_joystick(const std::string& body) {
  msg::JoystickInput j;
  try {
    j = parse_browser_joystick(layout_, body);  // layout_ is immutable after construction
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  std::lock_guard lock(browser_mutex_);
  if (browser_robot_.empty()) return "no robot selected yet (robot_id, or wait for one)";
  j.robot_id(browser_robot_);
  browser_joystick_ = std::move(j);
  wakeup_.notify();
  return "";
}

void DisplayNode::publish_browser_joystick() {
  std::optional<msg::JoystickInput> j;
  {
    std::lock_guard lock(browser_mutex_);
    j.swap(browser_joystick_);
  }
  if (!j || !joystick_out_) return;
  j->stamp(app::wall_time());
  if (joystick_out_->write(*j) == ReturnCode_t::RETCODE_OK) {
    ++counters_["browser_joystick"];
  } else {
    spdlog::warn("browser joystick sample not accepted by DDS");
  }
}

void DisplayNode::take_samples() {
  auto select = [this](const std::string& robot_id) {
    if (!selected_.empty() || robot_id.empty()) return;
    selected_ = robot_id;
    spdlog::info("showing robot '{}'", selected_);
    std::lock_guard lock(browser_mutex_);
    browser_robot_ = selected_;
  };
  while (auto s = status_in_->try_take()) {
    auto& t = topics_[dds::topics::kStatus];
    ++t.samples;
    t.last = dds::Clock::now();
    for (const auto& line : model_.update(*s)) spdlog::info("{}", line);
  }
  while (auto j = joystick_in_->try_take()) {
    const auto now = dds::Clock::now();
    auto& t = topics_[dds::topics::kJoystick];
    ++t.samples;
    t.last = now;
    joystick_rx_[j->robot_id()] = now;
    select(j->robot_id());
    model_.update(*j);
  }
  while (auto m = instruction_in_->try_take()) {
    const auto now = dds::Clock::now();
    auto& t = topics_[dds::topics::kInstruction];
    ++t.samples;
    t.last = now;
    instruction_rx_[m->robot_id()] = now;
    select(m->robot_id());
    ++counters_["instructions"];
    for (const auto& line : model_.update(*m)) spdlog::info("{}", line);
    if (record_.is_open()) record_ << instruction_json(*m).dump() << "\n";
  }
}

void DisplayNode::publish_frame(dds::Clock::time_point now) {
  FrameInput in;
  in.robot_id = selected_;
  const auto it = model_.robots().find(selected_);
  if (it != model_.robots().end()) {
    const RobotView& v = it->second;
    if (v.have_instruction) {
      in.instruction = &v.instruction;
      in.instruction_age = seconds(now - instruction_rx_[selected_]);
    }
    if (v.have_joystick) {
      in.joystick = &v.joystick;
      in.joystick_age = seconds(now - joystick_rx_[selected_]);
    }
  }
  const Frame f = compute_frame(layout_, in, view_options_);
  nlohmann::ordered_json j = frame_json(f);
  nlohmann::ordered_json services = nlohmann::ordered_json::array();
  for (const auto& [name, s] : model_.services()) {
    services.push_back({{"name", name},
                        {"state", to_string(s.state())},
                        {"policy_version", s.policy_version()}});
  }
  j["services"] = services;
  j["writers"] = {{"instruction", instruction_in_->matched()},
                  {"joystick", joystick_in_->matched()}};
  ++counters_["frames"];

  nlohmann::ordered_json h;
  h["status"] = f.stale() ? "stale" : "ok";
  h["robot_id"] = selected_;
  h["mode"] = config_.mode;
  h["update_rate_hz"] = config_.update_rate_hz;
  h["stale_after"] = view_options_.stale_after;
  nlohmann::ordered_json topics = nlohmann::ordered_json::object();
  const std::pair<const char*, int> named[] = {
      {dds::topics::kInstruction, instruction_in_->matched()},
      {dds::topics::kJoystick, joystick_in_->matched()},
      {dds::topics::kStatus, status_in_->matched()}};
  for (const auto& [topic, writers] : named) {
    const TopicStats& t = topics_[topic];
    topics[topic] = {{"age", t.last ? nlohmann::ordered_json(seconds(now - *t.last))
                                    : nlohmann::ordered_json(nullptr)},
                     {"samples", t.samples},
                     {"matched_writers", writers}};
  }
  h["topics"] = topics;
  h["frames"] = counters_["frames"];
  hub_.publish(j.dump(), std::move(h));
}

void DisplayNode::run() {
  if (http_) {
    http_->start();
    spdlog::info("operator page on http://{}:{}/ (mode {})", config_.http.bind, http_->port(),
                 config_.mode);
  }
  status_->publish(msg::SERVICE_RUNNING, 0, counters_, "");
  // Frames on an absolute steady-clock schedule: a late tick does not shift the next ones.
  const auto period = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(1.0 / config_.update_rate_hz));
  auto next_frame = dds::Clock::now();
  auto next_snapshot = dds::Clock::now();
  auto next_status = dds::Clock::now() + std::chrono::milliseconds(config_.status_period_ms);
  while (!stop_requested()) {
    const auto before = dds::Clock::now();
    if (before < next_frame) {
      wakeup_.wait(std::chrono::ceil<std::chrono::milliseconds>(next_frame - before));
    }
    take_samples();
    publish_browser_joystick();
    const auto now = dds::Clock::now();
    if (now >= next_frame) {
      if (http_) publish_frame(now);
      next_frame += period;
      if (next_frame <= now) next_frame = now + period;  // fell behind: skip, do not burst
    }
    if (now >= next_snapshot) {
      write_snapshot();
      if (record_.is_open()) record_.flush();
      next_snapshot = now + std::chrono::milliseconds(config_.snapshot_period_ms);
    }
    if (now >= next_status) {
      status_->publish(msg::SERVICE_RUNNING, 0, counters_, "");
      next_status = now + std::chrono::milliseconds(config_.status_period_ms);
    }
  }
  // Open event streams end first (each holds an HTTP worker), then the server.
  hub_.close();
  if (http_) http_->stop();
  write_snapshot();
  status_->publish(msg::SERVICE_STOPPING, 0, counters_, "");
  status_->flush(200ms);
}

}  // namespace coteach::display
