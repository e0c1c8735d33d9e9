// coteach-display-feeder: a test tool that plays the policy server and the operator's joystick
// for the browser tests. It publishes the current Instruction and JoystickInput on the loopback
// DDS domain at a fixed rate (like the live system) and takes commands on stdin, one per line:
//
//   instruction {json}   instruction published from now on: {"status": "ok", "policy_version": 7,
//                        "subgoal": 2, "instructed": "2312",
//                        "joints": [{"joint": "boom", "direction": 1, "magnitude": 0.36}, ...],
//                        "target": {"subgoal": 3, "object": "truck", "distance": 0.12,
//                                   "progress": 0.4, "timed": false, "time_remaining": 0},
//                        "next_primitive": "2232", "plan_event": "arrived"}
//   joystick {json}      {"pattern": "iso", "axes": [{"stick": "right", "axis": "y",
//                        "deflection": -0.5}, ...]}
//   pause [instruction|joystick]   stop publishing that topic (both without an argument)
//   resume [instruction|joystick]
//   service NAME running|stopping|silent
//                        a ServiceStatus for NAME: running = published every 0.5 s from now on
//                        (as a service does), stopping = published once (a clean stop), silent
//                        = no longer published (a killed service)
//   wait-matched         until a reader matched each writer (bounded 10 s)
//   quit
//
// Every command is answered on stdout with "ok <command>" or "error <message>". With
// --echo-joystick every JoystickInput received (for instance from the page) is printed as
// "joystick-rx {json}" (use it only when not publishing joystick samples itself).
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "coteach/app/status.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/msg/InstructionPubSubTypes.h"
#include "coteach/msg/StatusPubSubTypes.h"

namespace coteach::test {
namespace {

using namespace std::chrono_literals;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

msg::InstructionStatus parse_status(const std::string& s) {
  if (s == "ok") return msg::INSTRUCTION_OK;
  if (s == "no-policy") return msg::INSTRUCTION_NO_POLICY;
  if (s == "no-task") return msg::INSTRUCTION_NO_TASK;
  if (s == "stale-state") return msg::INSTRUCTION_STALE_STATE;
  if (s == "bad-state") return msg::INSTRUCTION_BAD_STATE;
  throw std::invalid_argument("unknown status '" + s + "'");
}

msg::Instruction parse_instruction(const std::string& robot_id, const nlohmann::json& j) {
  msg::Instruction m;
  m.robot_id(robot_id);
  m.status(parse_status(j.value("status", std::string("ok"))));
  m.policy_version(j.value("policy_version", 1ull));
  m.subgoal(j.value("subgoal", -1));
  m.in_region(true);
  m.instructed_primitive(j.value("instructed", std::string()));
  m.confidence(j.value("confidence", 0.9));
  std::vector<msg::JointCommand> joints;
  for (const auto& c : j.value("joints", nlohmann::json::array())) {
    msg::JointCommand jc;
    jc.joint(c.at("joint").get<std::string>());
    jc.direction(static_cast<std::int16_t>(c.at("direction").get<int>()));
    jc.magnitude(c.at("magnitude").get<double>());
    joints.push_back(std::move(jc));
  }
  m.joints(std::move(joints));
  msg::InstructionTarget t;
  t.subgoal(-1);
  if (j.contains("target")) {
    const auto& tj = j.at("target");
    t.subgoal(tj.value("subgoal", -1));
    t.object(tj.value("object", std::string()));
    auto pose = [&](const char* key, msg::ObjectFramePose& p) {
      const auto v = tj.value(key, nlohmann::json::object());
      p.x(v.value("x", 0.0));
      p.y(v.value("y", 0.0));
      p.z(v.value("z", 0.0));
      p.pitch(v.value("pitch", 0.0));
    };
    pose("pose", t.pose());
    pose("offset", t.offset());
    t.distance(tj.value("distance", 0.0));
    t.pitch_error(tj.value("pitch_error", 0.0));
    t.progress(tj.value("progress", 0.0));
    t.timed(tj.value("timed", false));
    t.time_remaining(tj.value("time_remaining", 0.0));
  }
  m.target(std::move(t));
  m.next_primitive(j.value("next_primitive", std::string()));
  m.plan_event(j.value("plan_event", std::string("start")));
  m.from_object(j.value("from_object", std::string()));
  return m;
}

std::vector<msg::StickCommand> parse_axes(const nlohmann::json& j) {
  std::vector<msg::StickCommand> axes;
  for (const auto& a : j.value("axes", nlohmann::json::array())) {
    msg::StickCommand c;
    c.stick(a.at("stick").get<std::string>());
    c.axis(a.at("axis").get<std::string>());
    c.deflection(a.at("deflection").get<double>());
    axes.push_back(std::move(c));
  }
  return axes;
}

void say(const std::string& line) {
  std::fputs((line + "\n").c_str(), stdout);
  std::fflush(stdout);
}

}  // namespace

int feeder_main(int argc, char** argv) {
  int domain = -1;
  double rate = 25.0;
  std::string robot_id = "sim1";
  bool echo = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--domain" && i + 1 < argc) {
      domain = std::atoi(argv[++i]);
    } else if (a == "--rate" && i + 1 < argc) {
      rate = std::atof(argv[++i]);
    } else if (a == "--robot-id" && i + 1 < argc) {
      robot_id = argv[++i];
    } else if (a == "--echo-joystick") {
      echo = true;
    } else {
      std::fprintf(stderr,
                   "usage: %s --domain N [--rate HZ] [--robot-id ID] [--echo-joystick]\n"
                   "Publishes instructions and joystick samples for the display tests; commands "
                   "on stdin (see the source).\n",
                   argv[0]);
      return a == "--help" ? 0 : 2;
    }
  }
  if (domain < 0 || !(rate > 0.0 && rate <= 200.0)) {
    std::fprintf(stderr, "%s: --domain N is required, --rate in (0, 200]\n", argv[0]);
    return 2;
  }
  ::signal(SIGINT, on_signal);
  ::signal(SIGTERM, on_signal);
  ::unsetenv("ROS_DISCOVERY_SERVER");
  ::unsetenv("FASTRTPS_DEFAULT_PROFILES_FILE");

  dds::NetworkConfig net;  // loopback only
  net.domain = domain;
  auto participant = std::make_unique<dds::Participant>(net, "display_feeder");
  auto ins_out = std::make_unique<dds::Writer<msg::InstructionPubSubType>>(
      *participant, dds::topics::kInstruction);
  auto joy_out = std::make_unique<dds::Writer<msg::JoystickInputPubSubType>>(
      *participant, dds::topics::kJoystick);
  auto status_out = std::make_unique<dds::Writer<msg::ServiceStatusPubSubType>>(
      *participant, dds::topics::kStatus);
  std::unique_ptr<dds::Reader<msg::JoystickInputPubSubType>> joy_in;
  if (echo) {
    joy_in = std::make_unique<dds::Reader<msg::JoystickInputPubSubType>>(
        *participant, dds::topics::kJoystick, 256);
  }

  std::map<std::string, msg::ServiceStatus> alive;  // published every 0.5 s
  auto next_status = dds::Clock::now();
  std::optional<msg::Instruction> instruction;
  std::optional<msg::JoystickInput> joystick;
  bool send_instruction = true, send_joystick = true;
  std::uint64_t sequence = 0;
  std::string pending;
  const auto period = std::chrono::duration_cast<dds::Clock::duration>(
      std::chrono::duration<double>(1.0 / rate));
  auto next = dds::Clock::now();
  say("ready");

  auto handle = [&](const std::string& line) -> bool {  // false = quit
    const auto space = line.find(' ');
    const std::string cmd = line.substr(0, space);
    const std::string arg = space == std::string::npos ? "" : line.substr(space + 1);
    try {
      if (cmd == "instruction") {
        instruction = parse_instruction(robot_id, nlohmann::json::parse(arg));
      } else if (cmd == "joystick") {
        const auto j = nlohmann::json::parse(arg);
        msg::JoystickInput m;
        m.robot_id(robot_id);
        m.pattern(j.value("pattern", std::string("iso")));
        m.axes(parse_axes(j));
        joystick = std::move(m);
      } else if (cmd == "pause" || cmd == "resume") {
        const bool on = cmd == "resume";
        if (arg.empty() || arg == "instruction") send_instruction = on;
        if (arg.empty() || arg == "joystick") send_joystick = on;
      } else if (cmd == "service") {
        const auto sp = arg.find(' ');
        const std::string name = arg.substr(0, sp);
        const std::string state = sp == std::string::npos ? "" : arg.substr(sp + 1);
        msg::ServiceStatus st;
        st.name(name);
        st.host("feeder");
        if (state == "running") {
          st.state(msg::SERVICE_RUNNING);
          alive[name] = st;
          status_out->write(st);
        } else if (state == "stopping") {
          st.state(msg::SERVICE_STOPPING);
          alive.erase(name);
          status_out->write(st);
        } else if (state == "silent") {
          alive.erase(name);
        } else {
          say("error service state must be running, stopping or silent");
          return true;
        }
      } else if (cmd == "wait-matched") {
        const bool ok = ins_out->wait_for_matched(1, 10s) && joy_out->wait_for_matched(1, 10s);
        if (!ok) {
          say("error no reader matched within 10 s");
          return true;
        }
      } else if (cmd == "quit") {
        say("ok quit");
        return false;
      } else if (!cmd.empty()) {
        say("error unknown command '" + cmd + "'");
        return true;
      }
      say("ok " + cmd);
    } catch (const std::exception& e) {
      say(std::string("error ") + e.what());
    }
    return true;
  };

  bool running = true;
  while (running && !g_stop) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(next - dds::Clock::now());
    pollfd fd{0, POLLIN, 0};
    const int r = ::poll(&fd, 1, static_cast<int>(std::max<long>(0, left.count())));
    if (r > 0) {
      char buf[4096];
      const ssize_t n = ::read(0, buf, sizeof buf);
      if (n <= 0) break;  // stdin closed: the test is over
      pending.append(buf, static_cast<std::size_t>(n));
      std::size_t nl;
      while (running && (nl = pending.find('\n')) != std::string::npos) {
        running = handle(pending.substr(0, nl));
        pending.erase(0, nl + 1);
      }
    }
    if (echo) {
      while (auto j = joy_in->try_take()) {
        nlohmann::json axes = nlohmann::json::array();
        for (const auto& a : j->axes()) {
          axes.push_back({{"stick", a.stick()}, {"axis", a.axis()}, {"deflection", a.deflection()}});
        }
        say("joystick-rx " + nlohmann::json{{"robot_id", j->robot_id()},
                                            {"pattern", j->pattern()},
                                            {"axes", axes}}.dump());
      }
    }
    if (dds::Clock::now() >= next_status) {
      for (const auto& [name, st] : alive) status_out->write(st);
      next_status = dds::Clock::now() + 500ms;
    }
    if (dds::Clock::now() >= next) {
      const double now = app::wall_time();
      if (instruction && send_instruction) {
        instruction->stamp(now);
        instruction->source_stamp(now);
        instruction->source_sequence(sequence++);
        ins_out->write(*instruction);
      }
      if (joystick && send_joystick) {
        joystick->stamp(now);
        joy_out->write(*joystick);
      }
      next += period;
      if (next < dds::Clock::now()) next = dds::Clock::now() + period;
    }
  }
  joy_in.reset();
  status_out.reset();
  ins_out.reset();
  joy_out.reset();
  participant.reset();
  return 0;
}

}  // namespace coteach::test

int main(int argc, char** argv) { return coteach::test::feeder_main(argc, argv); }
