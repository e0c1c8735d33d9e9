#include "display_node.hpp"

#include <spdlog/spdlog.h>

#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/atomic_file.hpp"
#include "coteach/io/input_file.hpp"
#include "coteach/io/robot_yaml.hpp"

namespace coteach::display {
namespace {

double seconds(dds::Clock::duration d) { return std::chrono::duration<double>(d).count(); }

}  // namespace

DisplayNode::DisplayNode(DisplayConfig config) : config_(std::move(config)) {
  layout_ = make_layout(io::load_robot(config_.robot), config_.pattern);
  view_options_ = view_options(config_);
  selected_ = config_.robot_id;
  browser_robot_ = selected_;
  if (!config_.record_file.empty()) {
    record_.open(config_.record_file, std::ios::app);
    if (!record_) {
      throw std::runtime_error("cannot open record_file " + config_.record_file.string());
    }
  }
  participant_ = std::make_unique<dds::Participant>(config_.common.network, config_.common.name,
                                                  dds::Role::kDisplay);
  auto& p = *participant_;
  instruction_in_ = std::make_unique<dds::Reader<msg::InstructionPubSubType>>(
      p, dds::topics::kInstruction, 1024);
  joystick_in_ = std::make_unique<dds::Reader<msg::JoystickInputPubSubType>>(
      p, dds::topics::kJoystick, 64);
  status_in_ = std::make_unique<dds::Reader<msg::ServiceStatusPubSubType>>(
      p, dds::topics::kStatus, 256);
  if (config_.accept_browser_joystick) {
    joystick_out_ = std::make_unique<dds::Writer<msg::JoystickInputPubSubType>>(
        p, dds::topics::kJoystick);
  }
  app::ServiceLoopOptions loop;
  loop.status_period = std::chrono::milliseconds(config_.status_period_ms);
  loop.degraded_on_error = false;
  loop_ = std::make_unique<app::ServiceLoop>(p, config_.common.name, loop);
  instruction_in_->set_notify(loop_->notifier());
  joystick_in_->set_notify(loop_->notifier());
  status_in_->set_notify(loop_->notifier());
  if (config_.http_enabled) {
    const nlohmann::ordered_json layout = page_layout_json(layout_, config_);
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
  loop_.reset();
  participant_.reset();
}

void DisplayNode::write_snapshot() {
  if (config_.snapshot_file.empty()) return;
  try {
    io::write_file_atomic(config_.snapshot_file, json_text(model_.to_json(), 2) + "\n");
    ++loop_->counter("snapshots");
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
  loop_->wake();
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
    ++loop_->counter("browser_joystick");
  } else {
    spdlog::warn("browser joystick sample not accepted by DDS");
  }
}

void DisplayNode::take_samples() {
  auto select = [this](const std::string& robot_id) {
    if (!selected_.empty() || robot_id.empty()) return;
    selected_ = robot_id;
    spdlog::info("showing robot '{}'", io::excerpt(selected_, 64));
    std::lock_guard lock(browser_mutex_);
    browser_robot_ = selected_;
  };
  while (auto s = status_in_->try_take()) {
    const auto now = dds::Clock::now();
    auto& t = topics_[dds::topics::kStatus.name()];
    ++t.samples;
    t.last = now;
    for (const auto& line : model_.update(*s)) spdlog::info("{}", line);
    if (model_.services().contains(s->name())) status_rx_[s->name()] = now;
  }
  while (auto j = joystick_in_->try_take()) {
    const auto now = dds::Clock::now();
    auto& t = topics_[dds::topics::kJoystick.name()];
    ++t.samples;
    t.last = now;
    select(j->robot_id());
    model_.update(*j);
    // Arrival times only for robots the model keeps (it bounds how many).
    if (model_.robots().contains(j->robot_id())) joystick_rx_[j->robot_id()] = now;
  }
  while (auto m = instruction_in_->try_take()) {
    const auto now = dds::Clock::now();
    auto& t = topics_[dds::topics::kInstruction.name()];
    ++t.samples;
    t.last = now;
    select(m->robot_id());
    ++loop_->counter("instructions");
    for (const auto& line : model_.update(*m)) spdlog::info("{}", line);
    if (model_.robots().contains(m->robot_id())) instruction_rx_[m->robot_id()] = now;
    // Recorded as kept: bounded (display_model.hpp), so a flood of huge samples cannot fill
    // the disk 1 MiB at a time.
    if (record_.is_open()) record_ << json_text(instruction_json(bounded(*m))) << "\n";
  }
  loop_->counter("samples_ignored") = model_.ignored();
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
  Frame f = compute_frame(layout_, in, view_options_);
  unheeded_.update(f, seconds(now.time_since_epoch()), view_options_);
  nlohmann::ordered_json j = frame_json(f);
  std::vector<ServiceSeen> seen;
  nlohmann::ordered_json services = nlohmann::ordered_json::array();
  for (const auto& [name, s] : model_.services()) {
    seen.push_back({name, to_string(s.state()), seconds(now - status_rx_[name])});
    services.push_back({{"name", name},
                        {"state", seen.back().state},
                        {"policy_version", s.policy_version()},
                        {"age", seen.back().age},
                        {"gone", service_gone(seen.back(), f, view_options_)}});
  }
  const ConnectionView connection = connection_view(f, seen, view_options_);
  j["connection"] = connection_json(connection);
  j["services"] = services;
  j["writers"] = {{"instruction", instruction_in_->matched()},
                  {"joystick", joystick_in_->matched()}};
  ++loop_->counter("frames");

  nlohmann::ordered_json h;
  h["status"] = f.stale() ? "stale" : "ok";
  h["connection"] = to_string(connection.state);
  h["robot_id"] = selected_;
  h["mode"] = config_.mode;
  h["update_rate_hz"] = config_.update_rate_hz;
  h["stale_after"] = view_options_.stale_after;
  nlohmann::ordered_json topics = nlohmann::ordered_json::object();
  const std::pair<const char*, int> named[] = {
      {dds::topics::kInstruction.name(), instruction_in_->matched()},
      {dds::topics::kJoystick.name(), joystick_in_->matched()},
      {dds::topics::kStatus.name(), status_in_->matched()}};
  for (const auto& [topic, writers] : named) {
    const TopicStats& t = topics_[topic];
    topics[topic] = {{"age", t.last ? nlohmann::ordered_json(seconds(now - *t.last))
                                    : nlohmann::ordered_json(nullptr)},
                     {"samples", t.samples},
                     {"matched_writers", writers}};
  }
  h["topics"] = topics;
  h["frames"] = loop_->counter("frames");
  hub_.publish(json_text(j), std::move(h));
}

void DisplayNode::run() {
  if (http_) {
    http_->start();
    spdlog::info("operator page on http://{}:{}/ (mode {})", config_.http.bind, http_->port(),
                 config_.mode);
  }
  // Frames on an absolute steady-clock schedule: a late tick does not shift the next ones.
  const auto period = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(1.0 / config_.update_rate_hz));
  next_frame_ = dds::Clock::now();
  next_snapshot_ = dds::Clock::now();
  loop_->run([this] { return stop_requested(); },
             std::chrono::ceil<std::chrono::milliseconds>(period),
             [this, period](dds::Clock::time_point now) { step(now, period); });
  // Open event streams end first (each holds an HTTP worker), then the server.
  hub_.close();
  if (http_) http_->stop();
  write_snapshot();
}

void DisplayNode::step(dds::Clock::time_point now, dds::Clock::duration period) {
  take_samples();
  publish_browser_joystick();
  if (now >= next_frame_) {
    if (http_) publish_frame(now);
    next_frame_ += period;
    if (next_frame_ <= now) next_frame_ = now + period;  // fell behind: skip, do not burst
  }
  loop_->wake_within(std::chrono::ceil<std::chrono::milliseconds>(next_frame_ - now));
  if (now >= next_snapshot_) {
    write_snapshot();
    if (record_.is_open()) record_.flush();
    next_snapshot_ = now + std::chrono::milliseconds(config_.snapshot_period_ms);
  }
}

}  // namespace coteach::display
