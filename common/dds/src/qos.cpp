#include "coteach/dds/qos.hpp"

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <stdexcept>

namespace coteach::dds::qos {
namespace fdds = eprosima::fastdds::dds;

namespace {

eprosima::fastrtps::Duration_t duration(Milliseconds ms) {
  return eprosima::fastrtps::Duration_t(static_cast<double>(ms.count()) / 1000.0);
}

// Fast DDS requires max_samples >= max_instances * max_samples_per_instance. 25000 samples are
// 16 min of one robot at 25 Hz in flight: far more than a reader ever falls behind.
void set_lossless_limits(fdds::ResourceLimitsQosPolicy& limits) {
  limits.max_instances = 8;
  limits.max_samples_per_instance = 25000;
  limits.max_samples = 8 * 25000;
}

// One sample per instance (KEEP_LAST 1).
void set_latest_limits(fdds::ResourceLimitsQosPolicy& limits, int max_instances) {
  limits.max_instances = max_instances;
  limits.max_samples_per_instance = 1;
  limits.max_samples = max_instances;
}

// Per-robot topics (keyed by robot id): how many robots a reader or writer tracks over its
// lifetime. Fast DDS's default (10 instances) made the 11th robot id ever seen unanswerable:
// instances are not reclaimed while their writer lives, so a policy server that had answered
// ten ids (a few of them malformed) could never answer a new robot.
constexpr int kMaxRobots = 256;

void set_per_robot_limits(fdds::ResourceLimitsQosPolicy& limits, int depth) {
  limits.max_instances = kMaxRobots;
  limits.max_samples_per_instance = depth;
  limits.max_samples = kMaxRobots * depth;
}

// The default heartbeat period (3 s) means a lone sample is acknowledged (and a lost fragment
// of a large one repaired) only seconds later; wait_for_acknowledgments() then times out.
void set_fast_heartbeat(fdds::DataWriterQos& q) {
  q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 100000000);
}

}  // namespace

fdds::DataWriterQos live_state_writer(Milliseconds deadline) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  q.deadline().period = duration(deadline);
  set_per_robot_limits(q.resource_limits(), 1);
  return q;
}

fdds::DataReaderQos live_state_reader(Milliseconds deadline) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  q.deadline().period = duration(deadline);
  set_per_robot_limits(q.resource_limits(), 1);
  return q;
}

fdds::DataWriterQos lossless_writer(Milliseconds max_blocking) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.reliability().max_blocking_time = duration(max_blocking);
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  set_lossless_limits(q.resource_limits());
  set_fast_heartbeat(q);
  return q;
}

fdds::DataReaderQos lossless_reader() {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  // Reader defaults (5000 samples, 400 per instance) would throttle a 25 Hz robot to 16 s.
  set_lossless_limits(q.resource_limits());
  return q;
}

fdds::DataWriterQos latest_writer(int max_instances) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.reliability().max_blocking_time = duration(Milliseconds(2000));
  q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  set_latest_limits(q.resource_limits(), max_instances);
  set_fast_heartbeat(q);
  return q;
}

fdds::DataReaderQos latest_reader(int max_instances) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 1;
  set_latest_limits(q.resource_limits(), max_instances);
  return q;
}

fdds::DataWriterQos event_writer(int depth) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.reliability().max_blocking_time = duration(Milliseconds(100));
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  set_per_robot_limits(q.resource_limits(), depth);
  set_fast_heartbeat(q);
  return q;
}

fdds::DataReaderQos event_reader(int depth) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  set_per_robot_limits(q.resource_limits(), depth);
  return q;
}

fdds::DataWriterQos writer_qos(const TopicSpec& spec, const Tuning& tuning) {
  switch (spec.recipe) {
    case Recipe::kLiveState: return live_state_writer(tuning.deadline);
    case Recipe::kLossless: return lossless_writer(tuning.max_blocking);
    case Recipe::kLatest: return latest_writer(spec.writer_depth);
    case Recipe::kEvent: return event_writer(spec.writer_depth);
  }
  throw std::logic_error("unknown QoS recipe");
}

fdds::DataReaderQos reader_qos(const TopicSpec& spec, const Tuning& tuning) {
  switch (spec.recipe) {
    case Recipe::kLiveState: return live_state_reader(tuning.deadline);
    case Recipe::kLossless: return lossless_reader();
    case Recipe::kLatest: return latest_reader(spec.reader_depth);
    case Recipe::kEvent: return event_reader(spec.reader_depth);
  }
  throw std::logic_error("unknown QoS recipe");
}

}  // namespace coteach::dds::qos
