#pragma once
// Typed writer and reader helpers. Every wait has a timeout. Reader listeners run on Fast DDS
// threads and only copy samples into a bounded queue (capacity 1 = latest-value slot); the owner's
// thread takes them from there.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "coteach/dds/participant.hpp"
#include "coteach/dds/qos.hpp"
#include "coteach/dds/topics.hpp"

namespace coteach::dds {

using Clock = std::chrono::steady_clock;

/// Throws std::logic_error when the participant has a role the topic table does not let
/// publish (`publish`) or subscribe to the topic.
void check_role(const Participant& participant, const TopicSpec& spec, bool publish);

/// Waits (bounded) until `count` endpoints are matched; shared by writers and readers.
class MatchCounter {
 public:
  void set(int current) {
    {
      std::lock_guard lock(mutex_);
      matched_ = current;
    }
    cv_.notify_all();
  }
  int get() const {
    std::lock_guard lock(mutex_);
    return matched_;
  }
  bool wait_for(int count, std::chrono::milliseconds timeout) const {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return matched_ >= count; });
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable cv_;
  int matched_ = 0;  // guarded by mutex_
};

template <class PubSubType>
class Writer {
 public:
  using Message = typename PubSubType::type;

  /// A writer on a topic of the table, with the table's QoS recipe and depths. Throws
  /// std::runtime_error when the writer cannot be created.
  explicit Writer(Participant& participant, Topic<PubSubType> topic,
                  const qos::Tuning& tuning = {})
      : Writer(participant, topic.name(), qos::writer_qos(topic.spec(), tuning), &topic.spec()) {}

  /// A writer with a QoS of its own, on any topic name: for tests of the QoS recipes and of
  /// misbehaving peers only (services use the table).
  Writer(Participant& participant, const std::string& topic_name,
         const eprosima::fastdds::dds::DataWriterQos& qos)
      : Writer(participant, topic_name, qos, nullptr) {}

 private:
  Writer(Participant& participant, const std::string& topic_name,
         const eprosima::fastdds::dds::DataWriterQos& qos, const TopicSpec* spec)
      : participant_(participant) {
    if (spec != nullptr) check_role(participant, *spec, true);
    auto* topic = participant.topic<PubSubType>(topic_name);
    writer_ = participant.publisher()->create_datawriter(
        topic, qos, &listener_, eprosima::fastdds::dds::StatusMask::publication_matched());
    if (writer_ == nullptr) throw std::runtime_error("cannot create DDS writer on " + topic_name);
  }

 public:
  ~Writer() {
    writer_->set_listener(nullptr);
    participant_.publisher()->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// One write; for reliable streams RETCODE_TIMEOUT means the history stayed full for
  /// max_blocking_time (the sample was not accepted).
  eprosima::fastrtps::types::ReturnCode_t write(const Message& message) {
    return writer_->write(const_cast<Message*>(&message), eprosima::fastdds::dds::HANDLE_NIL);
  }

  /// Writes, retrying on RETCODE_TIMEOUT until `timeout` has passed. Returns true when accepted.
  bool write_reliably(const Message& message, std::chrono::milliseconds timeout) {
    const auto until = Clock::now() + timeout;
    for (;;) {
      const auto rc = write(message);
      if (rc == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) return true;
      if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_TIMEOUT || Clock::now() >= until) {
        return false;
      }
    }
  }

  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const {
    return listener_.matched.wait_for(count, timeout);
  }
  int matched() const { return listener_.matched.get(); }

  /// Blocks until every matched reliable reader acknowledged every sample, or timeout.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
               static_cast<double>(timeout.count()) / 1000.0)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  eprosima::fastdds::dds::DataWriter* get() const { return writer_; }

 private:
  struct Listener : eprosima::fastdds::dds::DataWriterListener {
    void on_publication_matched(
        eprosima::fastdds::dds::DataWriter*,
        const eprosima::fastdds::dds::PublicationMatchedStatus& s) override {
      matched.set(s.current_count);
    }
    MatchCounter matched;
  };

  Participant& participant_;
  Listener listener_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

/// Counters of a reader, for status messages.
struct ReaderCounters {
  std::uint64_t received = 0;          ///< valid samples copied into the queue
  std::uint64_t dropped = 0;           ///< samples pushed out of a full queue, never taken
  std::uint64_t deadline_missed = 0;   ///< requested-deadline-missed events
};

template <class PubSubType>
class Reader {
 public:
  using Message = typename PubSubType::type;

  /// A reader on a topic of the table, with the table's QoS recipe and depths. queue_capacity
  /// >= 1 is this process's own buffer: when full, the oldest sample is dropped (and counted).
  Reader(Participant& participant, Topic<PubSubType> topic, std::size_t queue_capacity,
         const qos::Tuning& tuning = {})
      : Reader(participant, topic.name(), qos::reader_qos(topic.spec(), tuning), queue_capacity,
               &topic.spec()) {}

  /// A reader with a QoS of its own, on any topic name: for tests of the QoS recipes and of
  /// misbehaving peers only (services use the table).
  Reader(Participant& participant, const std::string& topic_name,
         const eprosima::fastdds::dds::DataReaderQos& qos, std::size_t queue_capacity)
      : Reader(participant, topic_name, qos, queue_capacity, nullptr) {}

 private:
  Reader(Participant& participant, const std::string& topic_name,
         const eprosima::fastdds::dds::DataReaderQos& qos, std::size_t queue_capacity,
         const TopicSpec* spec)
      : participant_(participant), listener_(*this), capacity_(queue_capacity) {
    if (capacity_ == 0) throw std::invalid_argument("reader queue capacity must be >= 1");
    if (spec != nullptr) check_role(participant, *spec, false);
    auto* topic = participant.topic<PubSubType>(topic_name);
    namespace fdds = eprosima::fastdds::dds;
    const fdds::StatusMask mask = fdds::StatusMask::data_available() <<
                                  fdds::StatusMask::subscription_matched() <<
                                  fdds::StatusMask::requested_deadline_missed();
    reader_ = participant.subscriber()->create_datareader(topic, qos, &listener_, mask);
    if (reader_ == nullptr) throw std::runtime_error("cannot create DDS reader on " + topic_name);
  }

 public:
  ~Reader() {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Called from the DDS listener thread after every sample or deadline event; must be cheap and
  /// must not call back into this reader's DDS entity. Set before any data flows.
  void set_notify(std::function<void()> notify) {
    std::lock_guard lock(mutex_);
    notify_ = std::move(notify);
  }

  std::optional<Message> try_take() {
    std::lock_guard lock(mutex_);
    return pop_locked();
  }

  /// Waits up to timeout for a sample.
  std::optional<Message> take(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, timeout, [&] { return !queue_.empty(); });
    return pop_locked();
  }

  /// The last sample of an instance whose requested deadline was missed (so the caller knows
  /// its key); a default Message if the instance never delivered data.
  std::optional<Message> take_deadline_missed() {
    std::lock_guard lock(mutex_);
    if (deadline_keys_.empty()) return std::nullopt;
    Message m = std::move(deadline_keys_.front());
    deadline_keys_.pop_front();
    return m;
  }

  bool wait_for_matched(int count, std::chrono::milliseconds timeout) const {
    return listener_.matched.wait_for(count, timeout);
  }
  int matched() const { return listener_.matched.get(); }

  ReaderCounters counters() const {
    std::lock_guard lock(mutex_);
    return counters_;
  }

  eprosima::fastdds::dds::DataReader* get() const { return reader_; }

 private:
  std::optional<Message> pop_locked() {
    if (queue_.empty()) return std::nullopt;
    Message m = std::move(queue_.front());
    queue_.pop_front();
    return m;
  }

  // Listener thread: copy out, notify, nothing else.
  void on_data(eprosima::fastdds::dds::DataReader* reader) {
    Message m;
    eprosima::fastdds::dds::SampleInfo info;
    std::function<void()> notify;
    while (reader->take_next_sample(&m, &info) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard lock(mutex_);
      if (queue_.size() >= capacity_) {
        queue_.pop_front();
        ++counters_.dropped;
      }
      remember_instance_locked(info.instance_handle, m);
      queue_.push_back(std::move(m));
      m = Message();
      ++counters_.received;
      notify = notify_;
    }
    cv_.notify_all();
    if (notify) notify();
  }

  void on_deadline(eprosima::fastdds::dds::DataReader* reader,
                   const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) {
    (void)reader;  // DataReader::get_key_value is unsupported in Fast DDS 2.9
    std::function<void()> notify;
    {
      std::lock_guard lock(mutex_);
      Message key;
      for (const auto& [handle, last] : instances_) {
        if (handle == status.last_instance_handle) key = last;
      }
      ++counters_.deadline_missed;
      // Bounded like the data queue: a burst of misses for one silent robot must not grow it.
      if (deadline_keys_.size() >= 64) deadline_keys_.pop_front();
      deadline_keys_.push_back(std::move(key));
      notify = notify_;
    }
    if (notify) notify();
  }

  void remember_instance_locked(const eprosima::fastdds::dds::InstanceHandle_t& handle,
                                const Message& m) {
    for (auto& [h, last] : instances_) {
      if (h == handle) {
        last = m;
        return;
      }
    }
    if (instances_.size() >= kMaxInstances) instances_.erase(instances_.begin());
    instances_.emplace_back(handle, m);
  }

  static constexpr std::size_t kMaxInstances = 256;

  struct Listener : eprosima::fastdds::dds::DataReaderListener {
    explicit Listener(Reader& r) : owner(r) {}
    void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
      owner.on_data(reader);
    }
    void on_subscription_matched(
        eprosima::fastdds::dds::DataReader*,
        const eprosima::fastdds::dds::SubscriptionMatchedStatus& s) override {
      matched.set(s.current_count);
    }
    void on_requested_deadline_missed(
        eprosima::fastdds::dds::DataReader* reader,
        const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& s) override {
      owner.on_deadline(reader, s);
    }
    Reader& owner;
    MatchCounter matched;
  };

  Participant& participant_;
  Listener listener_;
  const std::size_t capacity_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  mutable std::mutex mutex_;  // guards queue_, deadline_keys_, instances_, counters_, notify_
  std::condition_variable cv_;
  std::deque<Message> queue_;
  std::deque<Message> deadline_keys_;
  std::vector<std::pair<eprosima::fastdds::dds::InstanceHandle_t, Message>> instances_;
  ReaderCounters counters_;
  std::function<void()> notify_;
};

/// A flag the owner's thread sleeps on and listeners raise (bounded waits only).
class Wakeup {
 public:
  void notify() {
    {
      std::lock_guard lock(mutex_);
      raised_ = true;
    }
    cv_.notify_all();
  }
  /// Returns true when raised (and clears it), false on timeout.
  bool wait(std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    const bool r = cv_.wait_for(lock, timeout, [&] { return raised_; });
    raised_ = false;
    return r;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool raised_ = false;  // guarded by mutex_
};

}  // namespace coteach::dds
