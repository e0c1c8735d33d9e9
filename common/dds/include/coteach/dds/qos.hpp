#pragma once
// QoS recipes, one named pair (writer, reader) per kind of stream, so that the two sides of a
// topic cannot drift apart. docs/topics.md says which topic uses which recipe and why. Reliable
// writers send heartbeats every 100 ms (Fast DDS default: 3 s), so acknowledgments and repairs
// of lost fragments take a fraction of a second.
#include <chrono>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "coteach/dds/topic_table.hpp"

namespace coteach::dds::qos {

using Milliseconds = std::chrono::milliseconds;

/// Live robot state: BEST_EFFORT, VOLATILE, KEEP_LAST 1 (a late sample is worthless), offered
/// DEADLINE `deadline` (the writer promises a sample per instance at least this often).
eprosima::fastdds::dds::DataWriterQos live_state_writer(Milliseconds deadline);
/// Requested DEADLINE must be >= the writer's offered one, or the endpoints do not match.
eprosima::fastdds::dds::DataReaderQos live_state_reader(Milliseconds deadline);

/// Recorded demonstrations: RELIABLE, KEEP_ALL, resource limits of 8 robots x 25000 samples in
/// flight (readers' defaults of 5000 / 400 would throttle the stream), write() blocks up to
/// `max_blocking` when the reader falls behind instead of dropping. The writer's history uses
/// dynamic reusable memory: each kept sample takes its own size, not the type's maximum.
eprosima::fastdds::dds::DataWriterQos lossless_writer(Milliseconds max_blocking);
eprosima::fastdds::dds::DataReaderQos lossless_reader();

/// Latest value per instance for late joiners (task configuration, policy model, status, datasets,
/// segments): RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 on both sides, room for `max_instances`
/// instances (Fast DDS's default of 10 would refuse the 11th demo's segments).
eprosima::fastdds::dds::DataWriterQos latest_writer(int max_instances = 64);
eprosima::fastdds::dds::DataReaderQos latest_reader(int max_instances = 64);

/// Event streams that should arrive but are useless late (instructions, commands, joystick):
/// RELIABLE, VOLATILE, KEEP_LAST `depth`.
eprosima::fastdds::dds::DataWriterQos event_writer(int depth);
eprosima::fastdds::dds::DataReaderQos event_reader(int depth);

/// The per-process settings a recipe leaves open; everything else comes from the topic table.
struct Tuning {
  /// kLiveState: the writer's offered / the reader's requested DEADLINE (reader >= writer).
  Milliseconds deadline{200};
  /// kLossless writers: how long write() blocks on a full history before RETCODE_TIMEOUT.
  Milliseconds max_blocking{200};
};

/// The writer / reader QoS of a topic: its recipe with the table's depths.
eprosima::fastdds::dds::DataWriterQos writer_qos(const TopicSpec& spec, const Tuning& tuning);
eprosima::fastdds::dds::DataReaderQos reader_qos(const TopicSpec& spec, const Tuning& tuning);

}  // namespace coteach::dds::qos
