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
// boundary). A Reader checks every sample it takes with dds::validate() (crane/dds/validate.h)
// and hands only the valid ones to its on_sample hook, on a Fast DDS thread; an invalid one is
// counted, logged (rate-limited, escaped) and given to on_invalid when that hook is set. All hooks
// are fixed at construction, before the listener can fire. Writer::write never throws: a sample
// Fast DDS refuses or cannot serialise is a false return, logged. Entities must be destroyed
// before their participant (declare the participant first).

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastcdr/exceptions/Exception.h>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/util/expected.h"
#include "crane/dds/safe_type.h"
#include "crane/dds/topics.h"
#include "crane/dds/validate.h"

namespace crane::dds {

/// Where the participant's settings come from, resolved.
struct DdsSettings {
  int domain_id = 0;
  bool domain_from_env = false;  ///< $CRANE_DOMAIN_ID set it (not the plant file)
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
  /// Creates the participant with the XML profile's default QoS. `name` (e.g.
  /// "crane-dispatcher") is for messages only. `identity` is the security role it takes when the
  /// plant file secures the bus (crane/dds/security.h: the security files are checked first, and
  /// a bad one is an error naming the file); a profile that reaches beyond loopback without
  /// dds.security_dir is refused unless dds.security is off.
  static Expected<std::unique_ptr<Participant>> create(const config::PlantConfig& config, const std::string& name,
                                                       const std::string& identity);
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
  /// "secured as ROLE (DIR)" or "unsecured".
  const std::string& security() const { return security_; }
  /// settings().describe() plus the transports and the security.
  std::string describe() const { return settings_.describe() + ", " + transports_ + ", " + security_; }

 private:
  Participant() = default;
  DdsSettings settings_;
  std::string transports_;
  std::string security_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::mutex mutex_;
};

/// Logs a refused write (rate-limited per process).
void report_write_error(const std::string& topic, const std::string& reason) noexcept;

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
      : participant_(participant), topic_name_(spec.name) {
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

  /// Writes one sample; false (with the reason on stderr, rate-limited) when Fast DDS refuses it
  /// or cannot serialise it. Never throws.
  bool write(const Sample& sample) noexcept {
    try {
      const ReturnCode_t rc = writer_->write(const_cast<Sample*>(&sample), eprosima::fastdds::dds::HANDLE_NIL);
      if (rc == ReturnCode_t::RETCODE_OK) return true;
      report_write_error(topic_name_, "Fast DDS return code " + std::to_string(rc()));
    } catch (const eprosima::fastcdr::exception::Exception& e) {
      // Serialisation overflow (a sample larger than the type's bound): refused, not fatal.
      report_write_error(topic_name_, std::string("serialisation failed: ") + e.what());
    } catch (const std::bad_alloc&) {
      report_write_error(topic_name_, "out of memory");
    }
    return false;
  }
  /// Writes a sample whose instance (job id) is written once or a few times and then never
  /// again (a plan request, a plan; keyed by job_id alone), and queues the instance for unregistration: the writer frees
  /// an instance once every matched reader has acknowledged its unregistration, and the readers
  /// once they have taken it. Without this, Fast DDS 2.9 keeps every key a volatile writer ever
  /// wrote registered, and after max_instances (20 000) distinct job ids every further write
  /// fails. The queued instances are unregistered by retire_acknowledged(), and only once every
  /// matched reader has acknowledged everything written: Fast DDS 2.9.1 frees an unregistered
  /// instance's entries only when nothing else in the writer's history is still unacknowledged
  /// (its acknowledgement handler skips them otherwise, and they stay for good: a soak run kept
  /// most executed plans that way, ~9 kB per job and up to a full plan's payload). More than
  /// kMaxRetiring queued (a reader that never acknowledges) unregisters the oldest at once.
  /// Never throws.
  bool write_once(const Sample& sample) noexcept {
    if (!write(sample)) return false;
    try {
      // (register_instance of a registered key returns its handle; lookup_instance does not
      // answer for a writer in Fast DDS 2.9.)
      const auto handle = writer_->register_instance(const_cast<Sample*>(&sample));
      std::lock_guard lock(once_mutex_);
      if (std::none_of(retiring_.begin(), retiring_.end(), [&](const auto& r) { return r.second == handle; })) {
        Sample key;  // the key alone (a plan's samples need not wait in the queue)
        key.job_id(sample.job_id());
        retiring_.emplace_back(std::move(key), handle);
      }
      if (retiring_.size() > kMaxRetiring) {
        unregister(retiring_.front());
        retiring_.pop_front();
      }
    } catch (const std::exception& e) {
      report_write_error(topic_name_, std::string("unregister failed: ") + e.what());
    }
    return true;  // the sample itself is written
  }
  /// Unregisters the instances write_once() queued, when every matched reader has acknowledged
  /// every sample (checked without waiting); otherwise leaves them for a later call. Call it
  /// periodically (a node's tick). Never throws.
  void retire_acknowledged() noexcept {
    try {
      std::lock_guard lock(once_mutex_);
      if (retiring_.empty()) return;
      if (writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(0, 0)) != ReturnCode_t::RETCODE_OK) {
        return;
      }
      for (const auto& r : retiring_) unregister(r);
      retiring_.clear();
    } catch (const std::exception& e) {
      report_write_error(topic_name_, std::string("unregister failed: ") + e.what());
    }
  }
  /// Instances write_once() has queued and retire_acknowledged() has not yet unregistered.
  std::size_t retiring() const {
    std::lock_guard lock(once_mutex_);
    return retiring_.size();
  }
  /// Most instances write_once() keeps queued for retire_acknowledged().
  static constexpr std::size_t kMaxRetiring = 256;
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
  const std::string topic_name_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  MatchCounter matched_;
  mutable std::mutex readers_mutex_;
  using Retiring = std::pair<Sample, eprosima::fastrtps::rtps::InstanceHandle_t>;
  void unregister(const Retiring& r) {
    const ReturnCode_t rc = writer_->unregister_instance(const_cast<Sample*>(&r.first), r.second);
    if (rc != ReturnCode_t::RETCODE_OK) {
      report_write_error(topic_name_, "unregister: Fast DDS return code " + std::to_string(rc()));
    }
  }
  mutable std::mutex once_mutex_;  ///< guards retiring_
  std::deque<Retiring> retiring_;  ///< written by write_once, not yet unregistered
  std::vector<eprosima::fastrtps::rtps::InstanceHandle_t> readers_;  // matched readers
};

/// What a Reader calls, all on Fast DDS threads. Every hook is optional.
template <typename Sample>
struct ReaderHooks {
  using Handle = eprosima::fastrtps::rtps::InstanceHandle_t;
  /// A valid sample, with the handle of the writer that sent it (SampleInfo::publication_handle).
  std::function<void(const Sample&, const Handle&)> on_sample;
  /// A sample that failed dds::validate(), with the reason (already counted and logged).
  std::function<void(const Sample&, const Error&)> on_invalid;
  /// A requested deadline was missed for the instance with this handle.
  std::function<void(const Handle&)> on_deadline_missed;
  /// A writer lost its liveliness (its handle).
  std::function<void(const Handle&)> on_liveliness_lost;
};

/// The rate limit of every repeated log line of a service: the first 20 occurrences, then every
/// 1000th, so that a flood of bad input cannot flood the log (`n` counts from 1).
inline bool worth_logging(std::uint64_t n) { return n <= 20 || n % 1000 == 0; }

/// Logs a dropped (invalid) sample: topic, reason, escaped; rate-limited per process.
void report_invalid_sample(const std::string& topic, const Error& error);

template <typename PubSubType>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using Sample = typename PubSubType::type;
  using Hooks = ReaderHooks<Sample>;
  using Callback = std::function<void(const Sample&)>;
  /// The sample with the handle of the writer that sent it (SampleInfo::publication_handle).
  using SourcedCallback = std::function<void(const Sample&, const eprosima::fastrtps::rtps::InstanceHandle_t&)>;

  Reader(Participant& participant, const TopicSpec& spec, Callback on_sample, const EndpointTiming& timing = {})
      : Reader(participant, spec,
               Hooks{[cb = std::move(on_sample)](const Sample& s, const auto&) {
                       if (cb) cb(s);
                     },
                     {}, {}, {}},
               timing) {}
  Reader(Participant& participant, const TopicSpec& spec, SourcedCallback on_sample,
         const EndpointTiming& timing = {})
      : Reader(participant, spec, Hooks{std::move(on_sample), {}, {}, {}}, timing) {}
  Reader(Participant& participant, const TopicSpec& spec, Hooks hooks, const EndpointTiming& timing = {})
      : participant_(participant), hooks_(std::move(hooks)), topic_name_(spec.name) {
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

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    Sample sample;
    eprosima::fastdds::dds::SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (auto error = validate(sample)) {
        report_invalid_sample(topic_name_, *error);
        if (hooks_.on_invalid) hooks_.on_invalid(sample, *error);
        continue;
      }
      if (hooks_.on_sample) hooks_.on_sample(sample, info.publication_handle);
    }
  }
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus& status) override {
    if (hooks_.on_deadline_missed) hooks_.on_deadline_missed(status.last_instance_handle);
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
    if (status.not_alive_count_change > 0 && hooks_.on_liveliness_lost) {
      hooks_.on_liveliness_lost(status.last_publication_handle);
    }
  }
  /// Samples Fast DDS refused below this reader (e.g. a payload larger than the type's bound):
  /// logged as invalid samples are, so that no drop goes unseen.
  void on_sample_rejected(eprosima::fastdds::dds::DataReader*,
                          const eprosima::fastdds::dds::SampleRejectedStatus& status) override {
    if (status.total_count_change <= 0) return;
    report_invalid_sample(topic_name_, Error{"rejected", "refused by the DDS layer (" +
                                                             std::to_string(status.total_count) + " in all)"});
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override {
    matched_.update(info.current_count);
  }

 private:
  Participant& participant_;
  const Hooks hooks_;
  const std::string topic_name_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  MatchCounter matched_;
};

template <typename PubSubType>
eprosima::fastdds::dds::Topic* Participant::topic(const std::string& topic_name) {
  std::lock_guard lock(mutex_);
  if (auto it = topics_.find(topic_name); it != topics_.end()) return it->second;
  // SafePubSubType: a payload that cannot be deserialised is refused, never thrown out of Fast
  // DDS's receive thread (crane/dds/safe_type.h).
  eprosima::fastdds::dds::TypeSupport type(new SafePubSubType<PubSubType>());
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
