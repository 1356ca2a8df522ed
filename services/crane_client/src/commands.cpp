// The cranectl subcommands that talk to the running system over DDS.
#include <unistd.h>

#include <asio/io_context.hpp>
#include <asio/signal_set.hpp>
#include <asio/steady_timer.hpp>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <sstream>
#include <thread>

#include "crane/util/text.h"
#include "crane_client/client.h"
#include "crane/dds/convert.h"

namespace crane::client {
namespace {

constexpr auto kFixed = text::Notation::kFixed;

std::ostream& out_of(std::ostream* s) { return s ? *s : std::cout; }
std::ostream& err_of(std::ostream* s) { return s ? *s : std::cerr; }

std::string default_submitter(const std::string& given) {
  if (!given.empty()) return given;
  const char* user = std::getenv("USER");
  return user && *user ? user : "cranectl";
}

std::string generate_job_id() {
  return "job-" + dds::process_id() + "-" + std::to_string(dds::wall_ns() / 1000000);
}

/// Config + client + dispatcher found, or an exit code.
struct Session {
  std::unique_ptr<CraneClient> client;
  int exit_code = kOk;
};

/// Config + client, without waiting for anything on the bus.
Session open_client(const std::string& config_file, const std::string& identity, std::ostream& err) {
  Session s;
  auto config = load_config(config_file);
  if (!config) {
    err << "cranectl: " << config.error().message << "\n";
    s.exit_code = kConfigError;
    return s;
  }
  auto client = CraneClient::create(*config, identity);
  if (!client) {
    err << "cranectl: " << client.error().message << "\n";
    s.exit_code = client.error().code == "bad_domain_id" ? kConfigError : kNoSystem;
    return s;
  }
  s.client = std::move(client).value();
  return s;
}

Session open_session(const std::string& config_file, const std::string& identity, double discovery_timeout_s,
                     std::ostream& err) {
  Session s = open_client(config_file, identity, err);
  if (s.exit_code != kOk) return s;
  if (!s.client->wait_for_dispatcher(discovery_timeout_s)) {
    err << "cranectl: no dispatcher answered within " << discovery_timeout_s << " s (" << s.client->bus() << ")\n";
    s.exit_code = kNoSystem;
  }
  return s;
}

int exit_code_of(const crane_dds::JobStatus& s) {
  switch (s.state()) {
    case crane_dds::JOB_SUCCEEDED:
      return kOk;
    case crane_dds::JOB_REJECTED:
      return kJobRejected;
    default:
      return kJobFailed;
  }
}

std::string progress_line(const crane_dds::JobStatus& s, const std::optional<crane_dds::Telemetry>& t) {
  std::ostringstream line;
  line << s.job_id().to_string() << " " << std::setw(9) << std::left << dds::to_string(s.state())
       << std::right;
  if (s.state() == crane_dds::JOB_QUEUED) line << " #" << s.queue_position();
  // A transport order: the step it is in, and whether the load is on the hook.
  static constexpr const char* kSteps[] = {"", "to_pick", "attach", "carry", "release", "done"};
  if (s.step() != crane_dds::STEP_NONE && s.step() <= crane_dds::STEP_DONE) {
    line << " " << kSteps[s.step()] << (s.load_on_hook() ? " (load on hook)" : "");
  }
  if (s.state() == crane_dds::JOB_EXECUTING)
    line << " " << std::setw(3) << std::lround(s.progress() * 100) << "%";
  // A job still running with a reason: something the operator must know (e.g. link_lost).
  if (!dds::is_final(s.state()) && !s.reason_code().to_string().empty()) line << " [" << s.reason_code().to_string() << "]";
  if (t) {
    line << "  x " << std::setw(7) << text::number(t->trolley_position_m(), 3, kFixed) << " m  v "
         << std::setw(6) << text::number(t->trolley_speed_mps(), 3, kFixed) << " m/s";
    // A crane with a bridge (its telemetry moves along y or swings out of the trolley's plane).
    const bool bridge = s.target_bridge_position_m() != 0.0 || t->bridge_position_m() != 0.0 || t->swing_y_rad() != 0.0;
    if (bridge) line << "  y " << std::setw(7) << text::number(t->bridge_position_m(), 3, kFixed) << " m";
    line << "  L " << text::number(t->cable_length_m(), 3, kFixed) << " m  swing " << std::setw(5)
         << text::number(t->swing_rad() * 180.0 / std::numbers::pi, 2, kFixed) << " deg";
    if (bridge) line << " / " << text::number(t->swing_y_rad() * 180.0 / std::numbers::pi, 2, kFixed) << " deg";
  }
  return line.str();
}

double confirm_timeout(const CancelOptions& o, const CraneClient& client) {
  return o.confirm_timeout_s.value_or(client.secured() ? 3.0 : 1.0);
}

/// `cranectl cancel --emergency`: no discovery first; the command is written at once and kept in
/// force until the controller and the dispatcher confirm it, or the timeout.
int emergency_stop(const CancelOptions& o, const std::string& submitter, std::ostream& out, std::ostream& err) {
  Session session = open_client(o.config_file, o.identity, err);
  if (session.exit_code != kOk) return session.exit_code;
  CraneClient& client = *session.client;
  const std::string crane = o.crane_id.empty() ? client.config().crane.id : o.crane_id;
  const double timeout_s = confirm_timeout(o, client);
  const Confirmation c = client.emergency_stop_confirmed(crane, submitter, timeout_s);
  const auto when = [](double s) { return s < 0.0 ? nlohmann::json(nullptr) : nlohmann::json(s); };
  nlohmann::json j{{"crane_id", crane},
                   {"emergency_stop", c.confirmed() ? "confirmed" : "not_confirmed"},
                   {"controller_confirmed", c.controller},
                   {"dispatcher_latched", c.dispatcher},
                   {"controller_confirmed_after_s", when(c.controller_s)},
                   {"dispatcher_latched_after_s", when(c.dispatcher_s)},
                   {"elapsed_s", c.elapsed_s}};
  out << j.dump(2) << "\n";
  if (!c.confirmed()) {
    err << "cranectl: emergency stop of crane '" << crane << "' NOT confirmed within " << timeout_s
        << " s: " << c.missing() << " did not confirm (" << client.bus() << "); treat the crane as not stopped\n";
    return kNoSystem;
  }
  err << "cranectl: emergency stop of crane '" << crane << "' confirmed in " << text::number(c.elapsed_s, 3)
      << " s (controller braking after " << text::number(c.controller_s, 3) << " s, dispatcher latched after "
      << text::number(c.dispatcher_s, 3) << " s)\n";
  return kOk;
}

}  // namespace

int cmd_submit(const SubmitOptions& o) {
  std::ostream& out = out_of(o.out);
  std::ostream& err = err_of(o.err);
  Session session = open_session(o.config_file, o.identity, o.discovery_timeout_s, err);
  if (session.exit_code != kOk) return session.exit_code;
  CraneClient& client = *session.client;
  const config::PlantConfig& config = client.config();

  crane_dds::JobRequest r;
  r.job_id(o.job_id.empty() ? generate_job_id() : o.job_id);
  r.crane_id(o.crane_id.empty() ? config.crane.id : o.crane_id);
  r.load_height_m(o.load_height_m.value_or(0.0));
  r.max_speed_mps(o.vmax_mps.value_or(0.0));
  r.alpha_s_per_rad(o.alpha.value_or(0.0));
  r.payload_mass_kg(o.payload_mass_kg.value_or(0.0));
  r.priority(o.priority);
  r.submitter(default_submitter(o.submitter));
  const bool order = !o.from_location.empty() || !o.to_location.empty();
  if (order) {
    // A transport order: where it goes and how high follow from the plant's locations.
    r.from_location(o.from_location);
    r.to_location(o.to_location);
  } else {
    r.target_position_m(o.target_m);
    // Cable lengths default to the crane's current one (L0), as `cranectl plan` does; a bridge's
    // target to where the bridge stands (a move of the trolley alone).
    const config::CraneConfig* crane = config.find_crane(r.crane_id().to_string());
    const bool bridge = crane != nullptr && crane->bridge.has_value();
    double current_cable = crane ? crane->park_cable_m : config.crane.park_cable_m;
    std::optional<double> current_bridge;
    if (!o.cable_travel_m || !o.cable_drop_m || (bridge && !o.target_y_m)) {
      if (client.wait_for_telemetry(2.0)) {
        if (auto t = client.latest_telemetry(r.crane_id().to_string())) {
          current_cable = t->cable_length_m();
          current_bridge = t->bridge_position_m();
        }
      }
    }
    // Where the bridge stands is a guess without its telemetry: a job meant for the trolley alone
    // would drive the bridge to its park position. Asked for instead.
    if (bridge && !o.target_y_m && !current_bridge) {
      err << "cranectl: no telemetry from crane '" << r.crane_id().to_string()
          << "' says where its bridge stands: give the bridge's target with --to-y\n";
      return kUsageError;
    }
    r.target_bridge_position_m(o.target_y_m.value_or(bridge ? *current_bridge : 0.0));
    r.cable_travel_m(o.cable_travel_m.value_or(current_cable));
    r.cable_drop_m(o.cable_drop_m.value_or(current_cable));
  }
  if (!client.submit(r)) {
    err << "cranectl: could not send the job request\n";
    return kNoSystem;
  }

  if (!o.wait) {
    const auto first = client.wait_status(
        r.job_id().to_string(), [](const crane_dds::JobStatus&) { return true; }, 10.0);
    if (!first) {
      err << "cranectl: no answer from the dispatcher for job '" << r.job_id().to_string() << "'\n";
      return kNoSystem;
    }
    out << to_json(*first).dump(2) << "\n";
    return first->state() == crane_dds::JOB_REJECTED ? kJobRejected : kOk;
  }

  // --wait: a live one-line display until the job is final.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.timeout_s);
  const bool tty = isatty(fileno(stderr));
  std::optional<crane_dds::JobStatus> last;
  std::string logged;  // without a terminal: one line per change of state or reason
  while (std::chrono::steady_clock::now() < deadline) {
    last = client.wait_status(
        r.job_id().to_string(), [](const crane_dds::JobStatus& s) { return dds::is_final(s.state()); }, 0.1);
    if (last) {
      const std::string line = progress_line(*last, client.latest_telemetry(r.crane_id().to_string()));
      const std::string change = std::string(dds::to_string(last->state())) + " " + last->reason_code().to_string();
      if (tty) {
        err << "\r\033[K" << line << std::flush;
      } else if (change != logged && !dds::is_final(last->state())) {
        err << line << (last->reason_text().to_string().empty() ? "" : ": " + last->reason_text().to_string()) << "\n";
      }
      logged = change;
      if (dds::is_final(last->state())) break;
    }
  }
  if (tty) err << "\n";
  if (!last || !dds::is_final(last->state())) {
    err << "cranectl: job '" << r.job_id().to_string() << "' not finished within " << o.timeout_s << " s\n";
    if (last) out << to_json(*last).dump(2) << "\n";
    return kNoSystem;
  }
  if (!tty) err << progress_line(*last, client.latest_telemetry(r.crane_id().to_string())) << "\n";
  out << to_json(*last).dump(2) << "\n";
  return exit_code_of(*last);
}

int cmd_load(const LoadOptions& o) {
  std::ostream& out = out_of(o.out);
  std::ostream& err = err_of(o.err);
  Session session = open_session(o.config_file, o.identity, o.discovery_timeout_s, err);
  if (session.exit_code != kOk) return session.exit_code;
  CraneClient& client = *session.client;
  const std::string crane = o.crane_id.empty() ? client.config().crane.id : o.crane_id;
  const char* what = o.attached ? "attached" : "released";
  const auto status = client.confirm_load_confirmed(crane, o.job_id, o.attached, default_submitter(o.who), o.wait_s);
  if (!status) {
    const auto known = client.status(o.job_id);
    if (known) out << to_json(*known).dump(2) << "\n";
    err << "cranectl: load " << what << " for job '" << o.job_id << "' on crane '" << crane << "' not taken within "
        << o.wait_s << " s ("
        << (known ? "the order waits for something else, or the dispatcher refused it"
                  : "no status of the job: is the dispatcher there, and may identity '" + o.identity +
                        "' confirm loads?")
        << "; " << client.bus() << ")\n";
    return known ? kJobFailed : kNoSystem;
  }
  out << to_json(*status).dump(2) << "\n";
  return kOk;
}

int cmd_status(const StatusOptions& o) {
  std::ostream& out = out_of(o.out);
  std::ostream& err = err_of(o.err);
  Session session = open_session(o.config_file, o.identity, o.discovery_timeout_s, err);
  if (session.exit_code != kOk) return session.exit_code;
  CraneClient& client = *session.client;
  if (!o.job_id.empty()) {
    // Transient-local: the dispatcher's stored status arrives right after matching.
    auto s = client.wait_status(
        o.job_id, [](const crane_dds::JobStatus&) { return true; }, 2.0);
    // The stored samples of the job arrive in one burst: take the newest once it is over.
    for (std::size_t seen = 0, rounds = 0; s && rounds < 20; ++rounds) {
      const std::size_t now_seen = client.history(o.job_id).size();
      if (now_seen == seen) break;
      seen = now_seen;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    s = client.status(o.job_id);
    if (!s) {
      err << "cranectl: no job '" << o.job_id << "' known to the dispatcher\n";
      return kJobFailed;
    }
    out << to_json(*s).dump(2) << "\n";
    return kOk;
  }
  client.wait_status_quiet(0.5, 5.0);
  std::vector<crane_dds::JobStatus> all;
  for (auto& [id, s] : client.statuses()) all.push_back(s);
  std::sort(all.begin(), all.end(),
            [](const auto& a, const auto& b) { return a.submitted_ns() < b.submitted_ns(); });
  nlohmann::json array = nlohmann::json::array();
  for (const auto& s : all) array.push_back(to_json(s));
  out << array.dump(2) << "\n";
  return kOk;
}

int cmd_watch(const WatchOptions& o) {
  std::ostream& out = out_of(o.out);
  std::ostream& err = err_of(o.err);
  Session session = open_client(o.config_file, o.identity, err);
  if (session.exit_code != kOk) return session.exit_code;
  CraneClient& client = *session.client;

  std::ofstream csv;
  std::mutex csv_mutex;
  if (!o.csv_file.empty()) {
    csv.open(o.csv_file);
    if (!csv) {
      err << "cranectl: cannot write " << o.csv_file << "\n";
      return kUsageError;
    }
    // swing_rad is the swing in the trolley's direction (θx on a crane with a bridge).
    csv << "stamp_ns,crane_id,sample,time_s,trolley_position_m,trolley_speed_mps,cable_length_m,"
           "cable_speed_mps,swing_rad,swing_rate_radps,applied_force_n,braked,bridge_position_m,"
           "bridge_speed_mps,swing_y_rad,swing_y_rate_radps\n";
  }
  client.on_telemetry([&](const crane_dds::Telemetry& t) {
    if (!o.crane_id.empty() && t.crane_id().to_string() != o.crane_id) return;
    if (!csv.is_open()) return;
    std::lock_guard lock(csv_mutex);
    csv << t.stamp_ns() << "," << t.crane_id().to_string() << "," << t.sample_number() << ","
        << text::number(t.time_s(), 9) << "," << text::number(t.trolley_position_m(), 9) << ","
        << text::number(t.trolley_speed_mps(), 9) << "," << text::number(t.cable_length_m(), 9) << ","
        << text::number(t.cable_speed_mps(), 9) << "," << text::number(t.swing_rad(), 9) << ","
        << text::number(t.swing_rate_radps(), 9) << "," << text::number(t.applied_force_n(), 9) << ","
        << (t.braked() ? 1 : 0) << "," << text::number(t.bridge_position_m(), 9) << ","
        << text::number(t.bridge_speed_mps(), 9) << "," << text::number(t.swing_y_rad(), 9) << ","
        << text::number(t.swing_y_rate_radps(), 9) << "\n";
  });
  std::mutex out_mutex;
  client.on_status([&](const crane_dds::JobStatus& s) {
    std::lock_guard lock(out_mutex);
    out << "job " << s.job_id().to_string() << " " << dds::to_string(s.state())
        << (s.reason_code().to_string().empty() ? "" : " (" + s.reason_code().to_string() + ")") << "\n";
  });

  asio::io_context io;
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const std::error_code&, int) { io.stop(); });
  asio::steady_timer print(io);
  std::function<void()> each_second = [&] {
    print.expires_after(std::chrono::seconds(1));
    print.async_wait([&](const std::error_code& ec) {
      if (ec) return;
      std::vector<std::string> cranes;
      if (!o.crane_id.empty())
        cranes.push_back(o.crane_id);
      else
        cranes.push_back(client.config().crane.id);
      for (const auto& id : cranes) {
        auto t = client.latest_telemetry(id);
        std::lock_guard lock(out_mutex);
        if (!t) {
          out << id << ": no telemetry\n";
          continue;
        }
        const config::CraneConfig* crane = client.config().find_crane(id);
        constexpr double kDeg = 180.0 / std::numbers::pi;
        out << id << " t " << text::number(t->time_s(), 4, kFixed) << " s  x "
            << text::number(t->trolley_position_m(), 4, kFixed) << " m  v "
            << text::number(t->trolley_speed_mps(), 4, kFixed) << " m/s";
        if (crane != nullptr && crane->bridge) {
          out << "  y " << text::number(t->bridge_position_m(), 4, kFixed) << " m  vy "
              << text::number(t->bridge_speed_mps(), 4, kFixed) << " m/s";
        }
        out << "  L " << text::number(t->cable_length_m(), 4, kFixed) << " m  swing "
            << text::number(t->swing_rad() * kDeg, 4, kFixed) << " deg";
        if (crane != nullptr && crane->bridge) {
          out << "  swing_y " << text::number(t->swing_y_rad() * kDeg, 4, kFixed) << " deg  Fy "
              << text::number(t->bridge_force_n(), 4, kFixed) << " N";
        }
        out << "  F " << text::number(t->applied_force_n(), 4, kFixed) << " N" << (t->braked() ? "  braked" : "")
            << "\n";
      }
      each_second();
    });
  };
  each_second();
  asio::steady_timer stop_after(io);
  if (o.duration_s > 0) {
    stop_after.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(o.duration_s)));
    stop_after.async_wait([&](const std::error_code& ec) {
      if (!ec) io.stop();
    });
  }
  io.run();
  client.on_telemetry({});
  client.on_status({});
  return kOk;
}

int cmd_cancel(const CancelOptions& o) {
  std::ostream& out = out_of(o.out);
  std::ostream& err = err_of(o.err);
  if (!o.emergency && o.job_id.empty()) {
    err << "cranectl: cancel needs a job id\n";
    return kUsageError;
  }
  const std::string submitter = default_submitter(o.submitter);
  if (o.emergency) return emergency_stop(o, submitter, out, err);
  Session session = open_session(o.config_file, o.identity, o.discovery_timeout_s, err);
  if (session.exit_code != kOk) return session.exit_code;
  CraneClient& client = *session.client;
  client.wait_status(
      o.job_id, [](const crane_dds::JobStatus&) { return true; }, 2.0);
  if (!client.status(o.job_id)) {
    err << "cranectl: no job '" << o.job_id << "' known to the dispatcher\n";
    return kJobFailed;
  }
  // Kept in force until the dispatcher's status shows it: one sample can be lost.
  const double timeout_s = confirm_timeout(o, client);
  if (!client.cancel_confirmed(o.job_id, submitter, timeout_s)) {
    err << "cranectl: the dispatcher did not confirm the cancel of job '" << o.job_id << "' within " << timeout_s
        << " s\n";
    return kNoSystem;
  }
  auto final_status = client.wait_final(o.job_id, o.wait_s);
  if (!final_status || !dds::is_final(final_status->state())) {
    err << "cranectl: job '" << o.job_id << "' not stopped within " << o.wait_s << " s\n";
    return kNoSystem;
  }
  out << to_json(*final_status).dump(2) << "\n";
  return final_status->state() == crane_dds::JOB_CANCELLED ? kOk : kJobFailed;
}

}  // namespace crane::client

namespace crane::client {

int cmd_reset(const ResetOptions& o) {
  std::ostream& out = out_of(o.out);
  std::ostream& err = err_of(o.err);
  Session session = open_session(o.config_file, o.identity, o.discovery_timeout_s, err);
  if (session.exit_code != kOk) return session.exit_code;
  CraneClient& client = *session.client;
  if (auto refused = client.open_resets()) {
    err << "cranectl: " << refused->message << "\n";
    return kConfigError;
  }
  const std::string crane = o.crane_id.empty() ? client.config().crane.id : o.crane_id;
  const std::string person = default_submitter(o.submitter);
  const ResetAnswer answer = client.reset_confirmed(crane, person, o.wait_s);
  err << "cranectl: reset of crane '" << crane << "' sent as " << client.identity() << " for " << person << "\n";
  const auto c = client.controller_status(crane);
  const auto d = client.dispatcher_status();
  nlohmann::json j{{"crane_id", crane},
                   {"identity", client.identity()},
                   {"person", person},
                   {"controller_state", c ? dds::to_string(c->state()) : "unknown"},
                   {"latched_at_dispatcher", d && lists_crane(*d, crane)}};
  if (answer.refused) {
    j["reset"] = "refused";
    j["reason"] = answer.refusal_text;
    out << j.dump(2) << "\n";
    err << "cranectl: reset refused by crane '" << crane << "': " << answer.refusal_text << "\n";
    return kJobFailed;
  }
  if (!answer.done()) {
    j["reset"] = "no_answer";
    out << j.dump(2) << "\n";
    err << "cranectl: crane '" << crane << "' did not confirm the reset within " << o.wait_s << " s ("
        << (answer.controller_released ? "the dispatcher still lists it as latched" : "no answer from its controller")
        << ")\n";
    return kNoSystem;
  }
  j["reset"] = "done";
  out << j.dump(2) << "\n";
  return kOk;
}

}  // namespace crane::client
