#include "crane_dds/participant.h"

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <filesystem>
#include <iostream>

namespace crane::dds {
namespace {

namespace fd = eprosima::fastdds::dds;
namespace fs = std::filesystem;

Expected<int> domain_from_env(int configured) {
  const char* env = std::getenv("CRANE_DOMAIN_ID");
  if (env == nullptr || *env == '\0') return configured;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(env, &end, 10);
  if (errno != 0 || end == env || *end != '\0' || v < 0 || v > 232) {
    return Error{"bad_domain_id",
                 std::string("CRANE_DOMAIN_ID: must be an integer in [0, 232], got '") + env + "'"};
  }
  return static_cast<int>(v);
}

/// Loads the profile that defines PARTICIPANT_QOS_DEFAULT.
///
/// Fast DDS 2.9 computes the default participant QoS once, in the first create_participant()
/// (DomainParticipantFactory::load_profiles(), which also loads the file named by
/// FASTRTPS_DEFAULT_PROFILES_FILE or ./DEFAULT_FASTRTPS_PROFILES.xml), from the default profile
/// of everything loaded so far. So the profile is loaded before the first participant, and
/// load_profiles() must not be called earlier (a later load_XML_profiles_file does not update
/// the default QoS any more).
std::optional<Error> load_profile(const DdsSettings& settings) {
  auto* factory = fd::DomainParticipantFactory::get_instance();
  if (!settings.profile_file.empty()) {
    if (factory->load_XML_profiles_file(settings.profile_file) != ReturnCode_t::RETCODE_OK) {
      return Error{"bad_profile", settings.profile_file + ": not a valid Fast DDS XML profile"};
    }
    return std::nullopt;
  }
  const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE");
  if (env != nullptr && *env != '\0') return std::nullopt;  // the operator's explicit choice
  const std::string& xml = builtin_loopback_profile();
  if (factory->load_XML_profiles_string(xml.c_str(), xml.size()) != ReturnCode_t::RETCODE_OK) {
    return Error{"bad_profile", "the built-in loopback profile does not load"};
  }
  return std::nullopt;
}

/// One line on the transports a participant really uses.
std::string describe_transports(const fd::DomainParticipantQos& qos) {
  std::string out = qos.transport().use_builtin_transports ? "built-in transports (all interfaces)" : "";
  for (const auto& t : qos.transport().user_transports) {
    if (!out.empty()) out += " + ";
    if (auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
      out += "UDPv4[";
      for (std::size_t i = 0; i < udp->interfaceWhiteList.size(); ++i)
        out += (i ? "," : "") + udp->interfaceWhiteList[i];
      out += udp->interfaceWhiteList.empty() ? "all interfaces]" : "]";
    } else if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) {
      out += "SHM";
    } else {
      out += "other";
    }
  }
  return out;
}

}  // namespace

void report_write_error(const std::string& topic, std::uint32_t return_code) {
  static std::atomic<int> reported{0};
  if (reported.fetch_add(1) < 20) {
    std::cerr << "crane-dds: write on " << topic << " refused (Fast DDS return code " << return_code << ")\n";
  }
}

std::string DdsSettings::describe() const {
  return "domain " + std::to_string(domain_id) + ", profile " +
         (profile_file.empty() ? std::string("<built-in loopback>") : profile_file);
}

Expected<DdsSettings> resolve_dds_settings(const config::PlantConfig& config) {
  DdsSettings settings;
  auto domain = domain_from_env(config.dds.domain_id);
  if (!domain) return domain.error();
  settings.domain_id = *domain;
  const std::string& file = config.dds.profile_file;
  if (!file.empty()) {
    fs::path path(file);
    if (path.is_relative() && config.source != "<built-in>") {
      path = fs::path(config.source).parent_path() / path;
    }
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      return Error{"profile_not_found",
                   config.source + ": dds.profile_file: no such file '" + path.string() + "'"};
    }
    settings.profile_file = fs::absolute(path, ec).lexically_normal().string();
  }
  return settings;
}

Expected<std::unique_ptr<Participant>> Participant::create(const config::PlantConfig& config,
                                                           const std::string& name) {
  auto settings = resolve_dds_settings(config);
  if (!settings) return settings.error();
  static std::mutex load_mutex;  // profile loading touches process-wide state
  std::unique_ptr<Participant> p(new Participant());
  p->settings_ = *settings;
  {
    std::lock_guard lock(load_mutex);
    if (auto error = load_profile(p->settings_)) return *error;
    // PARTICIPANT_QOS_DEFAULT itself, so that the XML default profile applies.
    p->participant_ = fd::DomainParticipantFactory::get_instance()->create_participant(
        static_cast<fd::DomainId_t>(p->settings_.domain_id), fd::PARTICIPANT_QOS_DEFAULT);
  }
  if (p->participant_ == nullptr) {
    return Error{"dds", name + ": cannot create a DDS participant (" + p->settings_.describe() + ")"};
  }
  const fd::DomainParticipantQos qos = p->participant_->get_qos();
  p->transports_ = describe_transports(qos);
  if (p->settings_.profile_file.empty() && std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE") == nullptr &&
      qos.transport().use_builtin_transports) {
    // Never fall back to Fast DDS's defaults (multicast on every interface) by accident.
    return Error{"profile_not_applied",
                 "the built-in loopback profile did not apply (a participant was created earlier in this "
                 "process, or ./DEFAULT_FASTRTPS_PROFILES.xml overrides it; set SKIP_DEFAULT_XML_FILE=1)"};
  }
  p->publisher_ = p->participant_->create_publisher(fd::PUBLISHER_QOS_DEFAULT);
  p->subscriber_ = p->participant_->create_subscriber(fd::SUBSCRIBER_QOS_DEFAULT);
  if (p->publisher_ == nullptr || p->subscriber_ == nullptr) {
    return Error{"dds", "cannot create a DDS publisher/subscriber"};
  }
  return p;
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  // Every DataWriter/DataReader is gone by now (they are destroyed before the participant).
  if (publisher_) participant_->delete_publisher(publisher_);
  if (subscriber_) participant_->delete_subscriber(subscriber_);
  for (auto& [name, topic] : topics_) participant_->delete_topic(topic);
  fd::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

}  // namespace crane::dds
