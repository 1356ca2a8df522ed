#pragma once
// A DDS participant set up the crane system's way, and typed writers and readers on it.
//
// Participant::create loads the XML profile (the plant YAML's dds.profile_file, else the
// profile named by FASTRTPS_DEFAULT_PROFILES_FILE, else the loopback profile compiled in from
// configs/loopback-profile.xml) and creates the participant with PARTICIPANT_QOS_DEFAULT so the
// profile applies. The domain id is dds.domain_id, or $CRANE_DOMAIN_ID when set.
//
// Writer<T> and Reader<T> own one DataWriter / DataReader, keep the matched count, and check
// every entity they create (construction throws std::runtime_error on failure: a process
// boundary). A Reader hands every valid sample to its callback, on a Fast DDS thread. Entities
// must be destroyed before their participant (declare the participant first).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/util/expected.h"
#include "crane_dds/topics.h"

namespace crane::dds {

/// Where the participant's settings come from, resolved.
struct DdsSettings {
  int domain_id = 0;
  std::string profile_file;  ///< absolute path, or "" for the built-in loopback profile
  std::string describe() const;
};

/// Domain id (with $CRANE_DOMAIN_ID) and profile path (relative to the YAML file) of `config`.
/// Errors: "bad_domain_id" (env var not an integer in 0..232), "profile_not_found".
Expected<DdsSettings> resolve_dds_settings(const config::PlantConfig& config);

/// The loopback profile compiled into the program (configs/loopback-profile.xml).
const std::string& builtin_loopback_profile();

class Participant {
 public:
  /// Creates the participant. `name` (e.g. "crane-dispatcher") is for messages only: the
  /// participant is created with PARTICIPANT_QOS_DEFAULT itself, which carries no name.
  static Expected<std::unique_ptr<Participant>> create(const config::PlantConfig& config,
                                                       const std::string& name);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// The topic `topic_name` of type `PubSubType` (registered once, created once).
  template <typename PubSubType>
  eprosima::fastdds::dds::Topic* topic(const std::string& topic_name);

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  const DdsSettings& settings() const { return settings_; }
  /// The transports in use, e.g. "SHM + UDPv4[127.0.0.1]".
  const std::string& transports() const { return transports_; }
  /// settings().describe() plus the transports.
  std::string describe() const { return settings_.describe() + ", " + transports_; }

 private:
  Participant() = default;
  DdsSettings settings_;
  std::string transports_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::mutex mutex_;
};

/// Logs a refused write (rate-limited per process).
void report_write_error(const std::string& topic, std::uint32_t return_code);

/// Counts matches and lets a caller wait for them.
class MatchCounter {
 public:
  void update(int current) {
    {
      std::lock_guard lock(mutex_);
      count_ = current;
    }
    changed_.notify_all();
  }
  int count() const {
    std::lock_guard lock(mutex_);
    return count_;
  }
  /// Waits until at least `n` matches, at most `timeout`. True when reached.
  bool wait_for(int n, std::chrono::milliseconds timeout) const {
    std::unique_lock lock(mutex_);
    return changed_.wait_for(lock, timeout, [&] { return count_ >= n; });
  }

 private:
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  int count_ = 0;
};

template <typename PubSubType>
class Writer : public eprosima::fastdds::dds::DataWriterListener {
 public:
  using Sample = typename PubSubType::type;

  Writer(Participant& participant, const TopicSpec& spec, const EndpointTiming& timing = {})
      : participant_(participant) {
    auto* topic = participant.topic<PubSubType>(spec.name);
    writer_ = participant.publisher()->create_datawriter(topic, writer_qos(spec, timing), this,
                                                         eprosima::fastdds::dds::StatusMask::all());
    if (writer_ == nullptr) throw std::runtime_error(std::string("cannot create writer on ") + spec.name);
  }
  ~Writer() override {
    writer_->set_listener(nullptr);
    participant_.publisher()->delete_datawriter(writer_);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Writes one sample; false (with the reason on stderr) when Fast DDS refuses it.
  bool write(const Sample& sample) {
    const ReturnCode_t rc = writer_->write(const_cast<Sample*>(&sample), eprosima::fastdds::dds::HANDLE_NIL);
    if (rc == ReturnCode_t::RETCODE_OK) return true;
    report_write_error(writer_->get_topic()->get_name(), rc());
    return false;
  }
  int matched() const { return matched_.count(); }
  bool wait_matched(int n, std::chrono::milliseconds timeout) const { return matched_.wait_for(n, timeout); }
  /// True when a reader of the participant (process) that `remote` belongs to is matched;
  /// `remote` is the handle of any of its entities, e.g. the writer of a sample it sent.
  /// matched() alone is not enough after a peer was killed: its readers stay matched until its
  /// participant lease ends, so a restarted peer's status can arrive while only the dead
  /// process's reader is matched, and a volatile sample written then reaches nobody.
  bool matched_with_participant_of(const eprosima::fastrtps::rtps::InstanceHandle_t& remote) const {
    const auto prefix = eprosima::fastrtps::rtps::iHandle2GUID(remote).guidPrefix;
    std::lock_guard lock(readers_mutex_);
    for (const auto& reader : readers_) {
      if (eprosima::fastrtps::rtps::iHandle2GUID(reader).guidPrefix == prefix) return true;
    }
    return false;
  }
  eprosima::fastdds::dds::DataWriter* raw() const { return writer_; }

  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& info) override {
    {
      std::lock_guard lock(readers_mutex_);
      if (info.current_count_change > 0) {
        readers_.push_back(info.last_subscription_handle);
      } else if (info.current_count_change < 0) {
        readers_.erase(std::remove(readers_.begin(), readers_.end(), info.last_subscription_handle), readers_.end());
      }
    }
    matched_.update(info.current_count);
  }

 private:
  Participant& participant_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  MatchCounter matched_;
  mutable std::mutex readers_mutex_;
  std::vector<eprosima::fastrtps::rtps::InstanceHandle_t> readers_;  // matched readers
};

template <typename PubSubType>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using Sample = typename PubSubType::type;
  using Callback = std::function<void(const Sample&)>;
  /// The sample with the handle of the writer that sent it (SampleInfo::publication_handle).
  using SourcedCallback = std::function<void(const Sample&, const eprosima::fastrtps::rtps::InstanceHandle_t&)>;
  /// A requested deadline was missed for the instance with this handle, or a writer lost its
  /// liveliness (its handle). Called on a Fast DDS thread.
  using HandleCallback = std::function<void(const eprosima::fastrtps::rtps::InstanceHandle_t&)>;

  Reader(Participant& participant, const TopicSpec& spec, Callback on_sample, const EndpointTiming& timing = {})
      : Reader(participant, spec,
               SourcedCallback([cb = std::move(on_sample)](const Sample& s, const auto&) {
                 if (cb) cb(s);
               }),
               timing) {}
  Reader(Participant& participant, const TopicSpec& spec, SourcedCallback on_sample,
         const EndpointTiming& timing = {})
      : participant_(participant), on_sample_(std::move(on_sample)) {
    auto* topic = participant.topic<PubSubType>(spec.name);
    reader_ = participant.subscriber()->create_datareader(topic, reader_qos(spec, timing), this,
                                                          eprosima::fastdds::dds::StatusMask::all());
    if (reader_ == nullptr) throw std::runtime_error(std::string("cannot create reader on ") + spec.name);
  }
  ~Reader() override {
    reader_->set_listener(nullptr);
    participant_.subscriber()->delete_datareader(reader_);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  int matched() const { return matched_.count(); }
  bool wait_matched(int n, std::chrono::milliseconds timeout) const { return matched_.wait_for(n, timeout); }
  eprosima::fastdds::dds::DataReader* raw() const { return reader_; }

  /// Set before samples flow (not thread-safe against the callbacks themselves).
  void on_deadline_missed(HandleCallback callback) { deadline_missed_ = std::move(callback); }
  void on_liveliness_lost(HandleCallback callback) { liveliness_lost_ = std::move(callback); }
  /// Writers of this topic currently alive (liveliness QoS), as Fast DDS reports them.
  int alive_writers() const { return alive_.load(); }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    Sample sample;
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data && on_sample_) on_sample_(sample, info.publication_handle);
    }
  }
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override {
    if (deadline_missed_) deadline_missed_(status.last_instance_handle);
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
    alive_.store(status.alive_count);
    if (status.not_alive_count_change > 0 && liveliness_lost_) liveliness_lost_(status.last_publication_handle);
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override {
    matched_.update(info.current_count);
  }

 private:
  Participant& participant_;
  SourcedCallback on_sample_;
  HandleCallback deadline_missed_, liveliness_lost_;
  std::atomic<int> alive_{0};
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  MatchCounter matched_;
};

template <typename PubSubType>
eprosima::fastdds::dds::Topic* Participant::topic(const std::string& topic_name) {
  std::lock_guard lock(mutex_);
  if (auto it = topics_.find(topic_name); it != topics_.end()) return it->second;
  eprosima::fastdds::dds::TypeSupport type(new PubSubType());
  if (participant_->find_type(type.get_type_name()).empty()) {
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register type " + type.get_type_name());
    }
  }
  auto* t =
      participant_->create_topic(topic_name, type.get_type_name(), eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw std::runtime_error("cannot create topic " + topic_name);
  topics_.emplace(topic_name, t);
  return t;
}

}  // namespace crane::dds
