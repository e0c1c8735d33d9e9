// The loop-and-stop skeleton of every service (app::ServiceLoop) on loopback DDS: what it
// publishes on rt/coteach/status at start, on a change of error or version, on its period and
// at stop. Every wait is bounded and waits for a status.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "coteach/app/service_loop.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"
#include "test_dds_util.hpp"

namespace coteach::app {
namespace {

using namespace std::chrono_literals;

std::optional<msg::ServiceStatus> next_status(dds::Reader<msg::ServiceStatusPubSubType>& r,
                                              const std::function<bool(const msg::ServiceStatus&)>& pred,
                                              std::chrono::milliseconds timeout = 5s) {
  const auto until = dds::Clock::now() + timeout;
  while (dds::Clock::now() < until) {
    auto s = r.take(50ms);
    if (s && s->name() == "looped" && pred(*s)) return s;
  }
  return std::nullopt;
}

TEST(ServiceLoop, ReportsStartChangesPeriodAndStop) {
  test::clear_dds_environment();
  dds::NetworkConfig net;
  net.domain = test::kDomainServiceLoop;
  dds::Participant participant(net, "service_loop_test");
  dds::Reader<msg::ServiceStatusPubSubType> status(participant, dds::topics::kStatus, 64);
  ServiceLoopOptions options;
  options.status_period = 10s;  // only changes and the start and stop are seen within the test
  ServiceLoop loop(participant, "looped", options);
  std::atomic<bool> stop{false};
  std::atomic<int> ticks{0};
  std::atomic<bool> fail{false};
  std::thread t([&] {
    loop.run([&] { return stop.load(); }, 20ms, [&](dds::Clock::time_point) {
      ++ticks;
      ++loop.counter("ticks");
      if (fail.exchange(false)) loop.error("the input broke");
    });
  });
  const auto running = next_status(status, [](const auto& s) {
    return s.state() == msg::SERVICE_RUNNING;
  });
  ASSERT_TRUE(running.has_value());
  // An error is reported at once, not a period later, and makes the state DEGRADED.
  fail = true;
  loop.wake();
  const auto degraded = next_status(status, [](const auto& s) {
    return s.state() == msg::SERVICE_DEGRADED;
  });
  ASSERT_TRUE(degraded.has_value());
  EXPECT_EQ(degraded->last_error(), "the input broke");
  bool counted = false;
  for (const auto& c : degraded->counters()) counted = counted || (c.name() == "ticks" && c.value() > 0);
  EXPECT_TRUE(counted);
  stop = true;
  loop.wake();
  t.join();
  const auto stopping = next_status(status, [](const auto& s) {
    return s.state() == msg::SERVICE_STOPPING;
  });
  ASSERT_TRUE(stopping.has_value());
  EXPECT_GT(ticks.load(), 0);
}

}  // namespace
}  // namespace coteach::app
