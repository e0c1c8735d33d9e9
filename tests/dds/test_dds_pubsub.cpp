// Loopback publish/subscribe through the project's participant factory, in one process.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "coteach/dds/endpoints.hpp"
#include "coteach/dds/participant.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "coteach/msg/PolicyModelPubSubTypes.h"
#include "coteach/msg/RobotStatePubSubTypes.h"
#include "test_dds_util.hpp"

namespace coteach::dds {
namespace {

using namespace std::chrono_literals;
using msg::RobotState;
using msg::RobotStatePubSubType;

NetworkConfig loopback(int domain) {
  NetworkConfig c;
  c.domain = domain;
  return c;
}

RobotState state(std::uint64_t seq) {
  RobotState s;
  s.robot_id("exc1");
  s.stamp(0.04 * static_cast<double>(seq));
  s.sequence_number(seq);
  s.position({0.1, 0.2, -1.0, 0.3});
  s.velocity({0.0, 0.5, 0.0, -0.2});
  s.pose().x(0.5);
  s.pose().pitch(-1.1);
  return s;
}

class DdsPubSub : public ::testing::Test {
 protected:
  void SetUp() override { test::clear_dds_environment(); }
};

TEST_F(DdsPubSub, LoopbackRoundTripReliable) {
  Participant a(loopback(test::kDomainRoundTrip), "test_a");
  Participant b(loopback(test::kDomainRoundTrip), "test_b");
  Writer<RobotStatePubSubType> ping(a, "rt/coteach_test/ping", qos::event_writer(16));
  Reader<RobotStatePubSubType> ping_in(b, "rt/coteach_test/ping", qos::event_reader(16), 16);
  Writer<RobotStatePubSubType> pong(b, "rt/coteach_test/pong", qos::event_writer(16));
  Reader<RobotStatePubSubType> pong_in(a, "rt/coteach_test/pong", qos::event_reader(16), 16);

  const auto t0 = Clock::now();
  ASSERT_TRUE(ping.wait_for_matched(1, 10s));
  ASSERT_TRUE(pong.wait_for_matched(1, 10s));
  ASSERT_TRUE(ping_in.wait_for_matched(1, 10s));
  ASSERT_TRUE(pong_in.wait_for_matched(1, 10s));
  const auto discovery = Clock::now() - t0;

  // The echo runs on its own thread, like a peer process would.
  std::atomic<bool> done{false};
  std::thread echo([&] {
    while (!done) {
      if (auto m = ping_in.take(50ms)) {
        EXPECT_TRUE(pong.write_reliably(*m, 2s));
      }
    }
  });
  constexpr int kTrips = 200;
  std::vector<double> rtt_us;
  for (int i = 0; i < kTrips; ++i) {
    const auto t = Clock::now();
    ASSERT_TRUE(ping.write_reliably(state(static_cast<std::uint64_t>(i)), 2s));
    auto back = pong_in.take(2s);
    ASSERT_TRUE(back.has_value()) << "trip " << i;
    rtt_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t).count());
    EXPECT_EQ(back->sequence_number(), static_cast<std::uint64_t>(i));
    EXPECT_EQ(back->robot_id(), "exc1");
    EXPECT_EQ(back->position(), state(0).position());
    EXPECT_DOUBLE_EQ(back->pose().pitch(), -1.1);
  }
  done = true;
  echo.join();
  std::sort(rtt_us.begin(), rtt_us.end());
  std::printf("discovery %.1f ms; round trip p50 %.0f us, p99 %.0f us over %d trips\n",
              std::chrono::duration<double, std::milli>(discovery).count(),
              rtt_us[rtt_us.size() / 2], rtt_us[rtt_us.size() * 99 / 100], kTrips);
  EXPECT_EQ(pong_in.counters().dropped, 0u);
}

TEST_F(DdsPubSub, LatestValueReachesLateJoiner) {
  Participant a(loopback(test::kDomainLatestLateJoin), "test_writer");
  Writer<msg::PolicyModelPubSubType> w(a, topics::kPolicyModel);
  for (std::uint64_t v = 1; v <= 3; ++v) {
    msg::PolicyModel m;
    m.robot_name("excavator-1-14");
    m.version(v);
    m.text(std::string(200000, 'x'));  // large enough to be fragmented
    ASSERT_EQ(w.write(m), ReturnCode_t::RETCODE_OK);
  }
  Participant b(loopback(test::kDomainLatestLateJoin), "test_late");
  Reader<msg::PolicyModelPubSubType> r(b, topics::kPolicyModel, 4);
  // Late joins may take ~2 s to match in Fast DDS 2.9 (fixed 1 s EDP heartbeat).
  auto m = r.take(10s);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->version(), 3u);  // KEEP_LAST 1: only the newest is kept for late joiners
  EXPECT_EQ(m->text().size(), 200000u);
  EXPECT_FALSE(r.take(300ms).has_value());
  msg::PolicyModel m4;
  m4.robot_name("excavator-1-14");
  m4.version(4);
  const auto t0 = Clock::now();
  ASSERT_EQ(w.write(m4), ReturnCode_t::RETCODE_OK);
  EXPECT_TRUE(w.wait_for_acknowledgments(3s));
  std::printf("acknowledged after %.1f ms\n",
              std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
}

TEST_F(DdsPubSub, DeadlineMissedNamesTheSilentInstance) {
  Participant a(loopback(test::kDomainDeadline), "test_writer");
  Participant b(loopback(test::kDomainDeadline), "test_reader");
  Writer<RobotStatePubSubType> w(a, topics::kLiveState, qos::Tuning{100ms});
  Reader<RobotStatePubSubType> r(b, topics::kLiveState, 8, qos::Tuning{100ms});
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  ASSERT_TRUE(r.wait_for_matched(1, 10s));
  ASSERT_EQ(w.write(state(0)), ReturnCode_t::RETCODE_OK);
  ASSERT_TRUE(r.take(2s).has_value());
  // Now silent: the reader must report the instance within a few periods.
  std::optional<RobotState> key;
  const auto until = Clock::now() + 2s;
  while (!key && Clock::now() < until) {
    key = r.take_deadline_missed();
    if (!key) std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(key.has_value());
  EXPECT_EQ(key->robot_id(), "exc1");
}

TEST_F(DdsPubSub, LosslessStreamDeliversEverySampleInOrder) {
  Participant a(loopback(test::kDomainLossless), "test_writer");
  Participant b(loopback(test::kDomainLossless), "test_reader");
  Writer<msg::DemoEventPubSubType> w(a, topics::kDemoState, qos::Tuning{.max_blocking = 5000ms});
  Reader<msg::DemoEventPubSubType> r(b, topics::kDemoState, 10000);
  ASSERT_TRUE(w.wait_for_matched(1, 10s));
  ASSERT_TRUE(r.wait_for_matched(1, 10s));
  constexpr std::uint64_t kCount = 5000;
  const auto t0 = Clock::now();
  for (std::uint64_t i = 0; i < kCount; ++i) {
    msg::DemoEvent e;
    e.robot_id("exc1");
    e.kind(msg::DEMO_SAMPLE);
    e.state(state(i));
    ASSERT_TRUE(w.write_reliably(e, 5s)) << i;
  }
  EXPECT_TRUE(w.wait_for_acknowledgments(10s));
  std::vector<msg::DemoEvent> got;
  const auto until = Clock::now() + 10s;
  while (got.size() < kCount && Clock::now() < until) {
    if (auto m = r.take(100ms)) got.push_back(std::move(*m));
  }
  std::printf("%zu lossless samples in %.0f ms\n", got.size(),
              std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  ASSERT_EQ(got.size(), kCount);
  for (std::uint64_t i = 0; i < kCount; ++i) ASSERT_EQ(got[i].state().sequence_number(), i);
  EXPECT_EQ(r.counters().dropped, 0u);
}

TEST_F(DdsPubSub, ParticipantQosIsLoopbackOnlyByDefault) {
  const auto q = participant_qos(NetworkConfig{}, "x");
  EXPECT_FALSE(q.transport().use_builtin_transports);
  ASSERT_EQ(q.wire_protocol().builtin.initialPeersList.size(), 1u);
  EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::ip_to_string(
                *q.wire_protocol().builtin.initialPeersList.begin()),
            "127.0.0.1");
  bool udp_whitelisted = false;
  for (const auto& t : q.transport().user_transports) {
    if (auto u = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
      EXPECT_EQ(u->interfaceWhiteList, std::vector<std::string>{"127.0.0.1"});
      EXPECT_EQ(u->maxInitialPeersRange, 32u);
      udp_whitelisted = true;
    }
  }
  EXPECT_TRUE(udp_whitelisted);
}

// A site's slow links: a policy model in 64 KiB datagrams never crossed a 1 Mbit/s link with a
// 400 ms queue (site.faults); loopback keeps Fast DDS's default.
TEST_F(DdsPubSub, SiteModeSendsDatagramsOfAtMost8KiB) {
  auto udp_of = [](const auto& q) {
    for (const auto& t : q.transport().user_transports) {
      if (auto u =
              std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
        return u;
      }
    }
    return std::shared_ptr<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  };
  NetworkConfig site;
  site.mode = NetworkMode::kSite;
  site.interfaces = {"10.0.0.5"};
  site.security.mode = SecurityMode::kOff;
  const auto s = udp_of(participant_qos(site, "x"));
  ASSERT_TRUE(s);
  EXPECT_EQ(s->maxMessageSize, 8192u);
  const auto l = udp_of(participant_qos(NetworkConfig{}, "x"));
  ASSERT_TRUE(l);
  EXPECT_EQ(l->maxMessageSize, eprosima::fastdds::rtps::UDPv4TransportDescriptor().maxMessageSize);
}

TEST_F(DdsPubSub, ARoleGetsOnlyTheEndpointsOfTheTopicTable) {
  // The display's participant may read instructions but not publish a policy or instructions:
  // what a secured site's permissions would refuse fails at start-up on loopback too.
  Participant display(loopback(test::kDomainRoundTrip), "display", Role::kDisplay);
  EXPECT_NO_THROW(Reader<msg::InstructionPubSubType>(display, topics::kInstruction, 4));
  try {
    Writer<msg::PolicyModelPubSubType> w(display, topics::kPolicyModel);
    FAIL() << "the display could publish a policy";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("display publish rt/coteach/policy/model"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(Writer<msg::InstructionPubSubType>(display, topics::kInstruction), std::logic_error);
  EXPECT_THROW(Reader<msg::PolicyModelPubSubType>(display, topics::kPolicyModel, 4),
               std::logic_error);
}

TEST_F(DdsPubSub, SiteSettingsNeedSiteMode) {
  NetworkConfig c;
  c.interfaces = {"10.0.0.5"};
  EXPECT_THROW(validate_network_config(c), std::invalid_argument);
  c.mode = NetworkMode::kSite;
  EXPECT_THROW(validate_network_config(c), std::invalid_argument);  // security unset
  c.security.mode = SecurityMode::kOff;
  EXPECT_NO_THROW(validate_network_config(c));
  c.discovery_servers = {"10.0.0.1"};
  EXPECT_THROW(validate_network_config(c), std::invalid_argument);
  c.discovery_servers = {"10.0.0.1:11811", "10.0.0.2:11812"};
  EXPECT_NO_THROW(validate_network_config(c));
  c.discovery_servers.assign(kMaxDiscoveryServers + 1, "10.0.0.1:11811");
  EXPECT_THROW(validate_network_config(c), std::invalid_argument);
  c.discovery_servers.clear();
  c.domain = 300;
  EXPECT_THROW(validate_network_config(c), std::invalid_argument);
}

}  // namespace
}  // namespace coteach::dds
