// The simulator's joystick topic: the conversions (pure), and the real coteach-sim binary as a
// child process on its own loopback domain: in replay mode it publishes, for every state, the
// stick deflections that produce the state's joint velocities; in joystick mode the newest
// JoystickInput for its robot_id drives the joints, and a released joystick stops them.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "child_process.hpp"
#include "coteach/app/status.hpp"
#include "coteach/dds/endpoints.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/io/robot_yaml.hpp"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "coteach/msg/TaskConfigPubSubTypes.h"
#include "sim_node.hpp"
#include "test_dds_util.hpp"

namespace coteach::test {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using dds::Clock;

// Domains of the display tier's DDS range 200-209 (test_dds_util.hpp; the browser tests use
// 140-159).
constexpr int kDomainSimReplayJoystick = 208;
constexpr int kDomainSimJoystickMode = 209;
const fs::path kRobotFile = fs::path(COTEACH_SOURCE_DIR) / "config/robots/excavator.yaml";

msg::StickCommand axis(const std::string& s, const std::string& a, double d) {
  msg::StickCommand c;
  c.stick(s);
  c.axis(a);
  c.deflection(d);
  return c;
}

TEST(SimJoystick, DeflectionsAndVelocitiesAreInverse) {
  const RobotModel robot = io::load_robot(kRobotFile);
  const ControlPattern& iso = *robot.find_pattern("iso");
  Eigen::VectorXd v(4);
  v << 0.4, -0.3, 0.8, 1.5;  // [rad/s] swing, boom, arm, bucket (bucket beyond its 1.2 max)
  const std::vector<double> d = iso.deflections(robot.joints, v);
  ASSERT_EQ(d.size(), 4u);  // iso order: left x (swing, -1), left y (arm), right y (boom, -1),
                            // right x (bucket)
  EXPECT_DOUBLE_EQ(d[0], -0.5);
  EXPECT_DOUBLE_EQ(d[1], 1.0);
  EXPECT_DOUBLE_EQ(d[2], 0.5);
  EXPECT_DOUBLE_EQ(d[3], 1.0);  // clamped
  const msg::JoystickInput j = sim_node::make_joystick("sim1", 3.5, iso, d);
  EXPECT_EQ(j.robot_id(), "sim1");
  EXPECT_EQ(j.pattern(), "iso");
  EXPECT_EQ(j.stamp(), 3.5);
  ASSERT_EQ(j.axes().size(), 4u);
  EXPECT_EQ(j.axes()[2].stick(), "right");
  EXPECT_EQ(j.axes()[2].axis(), "y");
  const Eigen::VectorXd back =
      iso.joint_velocities(robot.joints, sim_node::axis_deflections(iso, j.axes()));
  EXPECT_NEAR(back[0], 0.4, 1e-12);
  EXPECT_NEAR(back[1], -0.3, 1e-12);
  EXPECT_NEAR(back[2], 0.8, 1e-12);
  EXPECT_NEAR(back[3], 1.2, 1e-12);  // the stick's end stop
  // The same stick motion read in the other pattern moves other joints.
  const ControlPattern& sae_pattern = *robot.find_pattern("sae");
  const Eigen::VectorXd sae = sae_pattern.joint_velocities(
      robot.joints, sim_node::axis_deflections(sae_pattern, {axis("left", "y", 1)}));
  EXPECT_NEAR(sae[1], -0.6, 1e-12);  // sae: push left = boom down
  EXPECT_EQ(sae[2], 0.0);
}

class SimJoystickBench : public ::testing::Test {
 protected:
  void SetUp() override {
    clear_dds_environment();
    dir_ = fresh_test_dir();
    robot_ = io::load_robot(kRobotFile);
  }
  void TearDown() override {
    sim_.reset();
    readers_reset();
    participant_.reset();
    test::remove_shm_leftovers(domain_);
  }
  virtual void readers_reset() {
    states_.reset();
    tasks_.reset();
    joystick_in_.reset();
    joystick_out_.reset();
  }
  /// A joystick reader (replay) or writer (joystick mode), never both: a local writer would
  /// match the local reader and spoil the matched counts.
  void open(int domain, bool joystick_writer) {
    domain_ = domain;
    dds::NetworkConfig net;
    net.domain = domain;
    participant_ = std::make_unique<dds::Participant>(net, "sim_joystick_test");
    states_ = std::make_unique<dds::Reader<msg::RobotStatePubSubType>>(
        *participant_, dds::topics::kLiveState, 100000, dds::qos::Tuning{200ms});
    // The simulator starts once a live-state and a task-configuration reader matched.
    tasks_ = std::make_unique<dds::Reader<msg::TaskConfigPubSubType>>(
        *participant_, dds::topics::kTaskConfig, 16);
    if (joystick_writer) {
      joystick_out_ = std::make_unique<dds::Writer<msg::JoystickInputPubSubType>>(
          *participant_, dds::topics::kJoystick);
    } else {
      joystick_in_ = std::make_unique<dds::Reader<msg::JoystickInputPubSubType>>(
          *participant_, dds::topics::kJoystick, 100000);
    }
  }
  void launch_sim(const std::string& body) {
    const fs::path cfg = dir_ / "sim.yaml";
    std::ofstream(cfg) << "name: sim\nnetwork: {domain: " << domain_ << "}\nrobot: "
                       << kRobotFile.string() << "\n" << body;
    sim_ = std::make_unique<ChildProcess>(COTEACH_SIM_EXE,
                                          std::vector<std::string>{"--config", cfg.string()},
                                          (dir_ / "sim.log").string());
  }
  std::string sim_log() const {
    std::ifstream in(dir_ / "sim.log");
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

  fs::path dir_;
  int domain_ = 0;
  RobotModel robot_;
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Reader<msg::RobotStatePubSubType>> states_;
  std::unique_ptr<dds::Reader<msg::TaskConfigPubSubType>> tasks_;
  std::unique_ptr<dds::Reader<msg::JoystickInputPubSubType>> joystick_in_;
  std::unique_ptr<dds::Writer<msg::JoystickInputPubSubType>> joystick_out_;
  std::unique_ptr<ChildProcess> sim_;
};

TEST_F(SimJoystickBench, ReplayPublishesTheSticksOfEveryState) {
  open(kDomainSimReplayJoystick, false);
  launch_sim("cycles: 1\nspeed: 4\nloop: true\nwait_for_readers: 1\nstart_delay_ms: 0\n");
  ASSERT_TRUE(joystick_in_->wait_for_matched(1, 10s)) << sim_log();
  std::vector<msg::RobotState> states;
  std::map<double, msg::JoystickInput> sticks;  // by stamp
  const auto until = Clock::now() + 4s;
  while (Clock::now() < until && (states.size() < 200 || sticks.size() < 200)) {
    if (auto s = states_->take(20ms)) states.push_back(*s);
    while (auto j = joystick_in_->try_take()) sticks[j->stamp()] = *j;
  }
  ASSERT_GT(states.size(), 100u) << sim_log();
  const ControlPattern& iso = *robot_.find_pattern("iso");
  std::size_t compared = 0, moving = 0;
  for (const auto& s : states) {
    const auto it = sticks.find(s.stamp());
    if (it == sticks.end()) continue;  // best-effort state or a joystick sample before matching
    const msg::JoystickInput& j = it->second;
    EXPECT_EQ(j.robot_id(), "sim1");
    EXPECT_EQ(j.pattern(), "iso");
    ASSERT_EQ(j.axes().size(), iso.axes.size());
    const Eigen::VectorXd v = Eigen::Map<const Eigen::VectorXd>(
        s.velocity().data(), static_cast<Eigen::Index>(s.velocity().size()));
    const std::vector<double> want = iso.deflections(robot_.joints, v);
    ASSERT_EQ(s.joystick().size(), want.size());
    for (std::size_t a = 0; a < want.size(); ++a) {
      EXPECT_EQ(j.axes()[a].stick(), iso.axes[a].stick);
      EXPECT_EQ(j.axes()[a].axis(), iso.axes[a].axis);
      EXPECT_EQ(j.axes()[a].deflection(), want[a]);
      EXPECT_EQ(s.joystick()[a], want[a]);  // the state carries the same sticks
      EXPECT_LE(std::abs(want[a]), 1.0);
    }
    // Reading the sticks back gives the state's velocities (below the joints' max velocity).
    const Eigen::VectorXd back =
        iso.joint_velocities(robot_.joints, sim_node::axis_deflections(iso, j.axes()));
    bool any = false;
    for (Eigen::Index k = 0; k < v.size(); ++k) {
      if (std::abs(v[k]) < robot_.joints[static_cast<std::size_t>(k)].max_velocity) {
        EXPECT_NEAR(back[k], v[k], 1e-9);
      }
      any = any || v[k] != 0.0;
    }
    moving += any ? 1 : 0;
    ++compared;
  }
  std::printf("%zu states, %zu joystick samples, %zu compared, %zu moving\n", states.size(),
              sticks.size(), compared, moving);
  EXPECT_GT(compared, states.size() / 2);
  EXPECT_GT(moving, compared / 4);
  EXPECT_EQ(sim_->stop(SIGTERM, 2s), std::optional<int>(0)) << sim_log();
}

TEST_F(SimJoystickBench, JoystickModeDrivesTheJoints) {
  open(kDomainSimJoystickMode, true);
  launch_sim("operator: joystick\nwait_for_readers: 1\nstart_delay_ms: 0\n"
             "joystick_timeout_ms: 300\n");
  ASSERT_TRUE(joystick_out_->wait_for_matched(1, 10s)) << sim_log();
  std::vector<msg::RobotState> states;
  auto collect = [&](std::chrono::milliseconds d,
                     const std::vector<msg::JoystickInput>& publish) {
    const auto until = Clock::now() + d;
    auto next = Clock::now();
    while (Clock::now() < until) {
      if (Clock::now() >= next) {
        for (auto j : publish) {
          j.stamp(app::wall_time());
          joystick_out_->write(j);
        }
        next += 40ms;
      }
      if (auto s = states_->take(5ms)) states.push_back(*s);
    }
  };
  auto input = [](const std::string& robot, const std::string& pattern,
                  std::vector<msg::StickCommand> axes) {
    msg::JoystickInput j;
    j.robot_id(robot);
    j.pattern(pattern);
    j.axes(std::move(axes));
    return j;
  };
  // At rest first.
  collect(500ms, {});
  ASSERT_GT(states.size(), 3u) << sim_log();
  for (const auto& s : states) {
    for (double v : s.velocity()) EXPECT_EQ(v, 0.0);
  }
  // Right stick pulled (ISO: boom up, +0.6 rad/s) for sim1; another robot's stick is ignored.
  const std::size_t start = states.size();
  collect(1000ms, {input("sim1", "iso", {axis("right", "y", -1.0)}),
                   input("other", "iso", {axis("left", "x", 1.0)})});
  std::size_t boom_up = 0;
  for (std::size_t i = start; i < states.size(); ++i) {
    const auto& v = states[i].velocity();
    boom_up += v[1] == 0.6 ? 1 : 0;
    EXPECT_EQ(v[0], 0.0) << "swing moved by another robot's joystick";
    EXPECT_EQ(v[2], 0.0);
    EXPECT_EQ(v[3], 0.0);
  }
  EXPECT_GT(boom_up, (states.size() - start) / 2) << sim_log();
  EXPECT_GT(states.back().position()[1] - states[start].position()[1], 0.2);  // [rad] raised
  // SAE sample: its left stick's y drives the boom; pushing it halfway is boom down 0.3 rad/s.
  const std::size_t sae_start = states.size();
  collect(600ms, {input("sim1", "sae", {axis("left", "y", 0.5)})});
  std::size_t boom_down = 0;
  for (std::size_t i = sae_start; i < states.size(); ++i) {
    boom_down += std::abs(states[i].velocity()[1] + 0.3) < 1e-12 ? 1 : 0;
    EXPECT_EQ(states[i].velocity()[2], 0.0) << "arm moved: SAE sample read as ISO";
  }
  EXPECT_GT(boom_down, (states.size() - sae_start) / 2);
  // Released (no more samples): the joints stop after joystick_timeout_ms (300 ms).
  const std::size_t released = states.size();
  collect(900ms, {});
  ASSERT_GT(states.size(), released + 10);
  for (std::size_t i = states.size() - 5; i < states.size(); ++i) {
    for (double v : states[i].velocity()) EXPECT_EQ(v, 0.0);
    for (double d : states[i].joystick()) EXPECT_EQ(d, 0.0);
  }
  EXPECT_EQ(sim_->stop(SIGTERM, 2s), std::optional<int>(0)) << sim_log();
}

}  // namespace
}  // namespace coteach::test
