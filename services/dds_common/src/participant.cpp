#include "crane/dds/participant.h"
#include "crane/dds/log_line.h"

#include <fastdds/rtps/transport/SocketTransportDescriptor.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>
#include <filesystem>
#include <mutex>

#include "crane/util/text.h"
#include "crane/dds/security.h"

namespace crane::dds {
namespace {

namespace fd = eprosima::fastdds::dds;
namespace fs = std::filesystem;

/// The domain id: $CRANE_DOMAIN_ID when set (then *from_env is true), else `configured`.
Expected<int> domain_from_env(int configured, bool* from_env) {
  const char* env = std::getenv("CRANE_DOMAIN_ID");
  *from_env = env != nullptr && *env != '\0';
  if (!*from_env) return configured;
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

/// True when `address` is in 127.0.0.0/8.
bool is_loopback_address(const std::string& address) { return address.rfind("127.", 0) == 0; }

/// True when a participant with `qos` can send to or listen on anything beyond 127.0.0.0/8.
bool reaches_beyond_loopback(const fd::DomainParticipantQos& qos) {
  if (qos.transport().use_builtin_transports) return true;
  for (const auto& t : qos.transport().user_transports) {
    if (std::dynamic_pointer_cast<eprosima::fastdds::rtps::SharedMemTransportDescriptor>(t)) continue;
    auto ip = std::dynamic_pointer_cast<eprosima::fastdds::rtps::SocketTransportDescriptor>(t);
    if (!ip || ip->interfaceWhiteList.empty()) return true;
    for (const auto& address : ip->interfaceWhiteList) {
      if (!is_loopback_address(address)) return true;
    }
  }
  return false;
}

}  // namespace

void report_write_error(const std::string& topic, const std::string& reason) noexcept {
  static std::atomic<int> reported{0};
  if (reported.fetch_add(1) < 20) {
    dds::LogLine(Level::kWarn) << "write on " << topic << " refused (" << reason << ")";
  }
}

void report_invalid_sample(const std::string& topic, const Error& error) {
  // At most 20 lines, then one line per 1000 drops: a flood of bad samples must not flood the log.
  static std::atomic<std::uint64_t> dropped{0};
  const std::uint64_t n = dropped.fetch_add(1) + 1;
  if (worth_logging(n)) {
    dds::LogLine(Level::kWarn) << "dropped an invalid sample on " << topic << " (" << n
                               << " so far): " << text::printable(error.code, 64) << ": "
                               << (text::is_clean_text(error.message, 512) ? error.message
                                                                           : text::printable(error.message));
  }
}

std::string DdsSettings::describe() const {
  return "domain " + std::to_string(domain_id) + (domain_from_env ? " ($CRANE_DOMAIN_ID)" : "") + ", profile " +
         (profile_file.empty() ? std::string("<built-in loopback>") : profile_file);
}

Expected<DdsSettings> resolve_dds_settings(const config::PlantConfig& config) {
  DdsSettings settings;
  auto domain = domain_from_env(config.dds.domain_id, &settings.domain_from_env);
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
                                                           const std::string& name, const std::string& identity) {
  auto settings = resolve_dds_settings(config);
  if (!settings) return settings.error();
  // Fast DDS's own messages (errors, e.g. a writer DDS Security refuses) go to stderr, never
  // into a program's output: cranectl's stdout is JSON.
  static std::once_flag log_to_stderr;
  std::call_once(log_to_stderr, [] {
    fd::Log::ClearConsumers();
    fd::Log::RegisterConsumer(std::make_unique<fd::StdoutErrConsumer>());
  });
  static std::mutex load_mutex;  // profile loading touches process-wide state
  std::unique_ptr<Participant> p(new Participant());
  p->settings_ = *settings;
  {
    std::lock_guard lock(load_mutex);
    if (auto error = load_profile(p->settings_)) return *error;
    auto* factory = fd::DomainParticipantFactory::get_instance();
    // The default participant QoS is the XML default profile once load_profiles() has run.
    if (factory->load_profiles() != ReturnCode_t::RETCODE_OK) {
      return Error{"bad_profile", "the Fast DDS XML profiles do not load"};
    }
    fd::DomainParticipantQos qos;
    factory->get_default_participant_qos(qos);
    auto security = resolve_security(config, identity, reaches_beyond_loopback(qos));
    if (!security) return security.error();
    if (security->has_value()) {
      const SecurityFiles& files = **security;
      if (auto error = check_security_files(files)) return *error;
      add_security_properties(qos, files);
      p->security_ = "secured as " + files.role + " (" + files.dir + ")";
    } else {
      p->security_ = config.dds.security == "off" ? "unsecured (dds.security: off)" : "unsecured";
    }
    p->participant_ = factory->create_participant(static_cast<fd::DomainId_t>(p->settings_.domain_id), qos);
  }
  if (p->participant_ == nullptr) {
    return Error{"dds", name + ": cannot create a DDS participant (" + p->settings_.describe() + ", " +
                            p->security_ + ")"};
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
