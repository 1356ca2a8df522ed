#pragma once
// Integration-test fixture: the four real service executables as child processes on one DDS
// domain (CRANE_DOMAIN_ID, set per test by CTest), and an in-process MES client.
// Children are started with fork/exec, logged to <build>/tests/integration/logs/<test>/<name>.log,
// stopped with SIGTERM, and must exit 0 (clean shutdown is part of every test). A dispatcher's
// job store is <log folder>/<name>.jobs.sqlite (ServiceProcess::job_store_path).

#include <gtest/gtest.h>
#include <sys/types.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "crane_client/client.h"

namespace crane::it {

/// One child process.
class ServiceProcess {
 public:
  ServiceProcess(std::string name, std::string executable, std::vector<std::string> args,
                 std::string log_file);
  ~ServiceProcess();
  /// SIGTERM, then wait up to `timeout_s`; returns the exit code (-1: killed / crashed).
  int stop(double timeout_s = 10.0);
  bool running() const;
  /// SIGKILL (no clean-up: a crash) and reap.
  void kill_hard();
  /// Sends `signal` without waiting.
  void signal(int sig);
  /// Waits up to `timeout_s` for an exit after signal(); exit code, -1 signal, -2 still running.
  int wait(double timeout_s);
  pid_t pid() const { return pid_; }
  /// A dispatcher (name "dispatcher...") gets its own job store, CRANE_JOB_STORE = this path
  /// (next to its log: each test's, kept across restarts of the same name), unless the test's
  /// environment sets CRANE_JOB_STORE itself.
  static std::string job_store_path(const std::string& log_file, const std::string& name);
  const std::string& name() const { return name_; }
  const std::string& log_file() const { return log_file_; }

 private:
  std::string name_;
  std::string log_file_;
  pid_t pid_ = -1;
  int exit_code_ = -1;
};

/// Runs a program to completion; returns its exit code and fills `output` (stdout + stderr).
/// `env`: NAME=VALUE entries added to its environment.
int run_to_completion(const std::string& executable, const std::vector<std::string>& args,
                      std::string& output, double timeout_s = 20.0, const std::vector<std::string>& env = {});

std::string config_path();                           ///< tests/integration/lab-crane-it.yaml
std::string executable(const std::string& service);  ///< path of crane-<service>

class CraneSystemTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;

  /// A new MES client on the test's domain, connected to the dispatcher.
  std::unique_ptr<client::CraneClient> connect();
  /// A job request for the plant's crane.
  crane_dds::JobRequest job(const std::string& id, double target_m, double cable_m = 0.4,
                            double vmax_mps = 0.3, double alpha = 5.0) const;
  /// Stops every service and expects a clean exit.
  void stop_services();
  std::string log_dir() const { return log_dir_; }

  config::PlantConfig config_;
  /// The plant file of the test (set before SetUp; default config_path()).
  std::string plant_file_;
  /// Plant file per service, when a test gives one service a different plant (set before SetUp).
  std::map<std::string, std::string> service_config_;
  std::vector<std::unique_ptr<ServiceProcess>> services_;
  std::unique_ptr<client::CraneClient> mes_;

 private:
  std::string log_dir_;
};

/// Every telemetry sample a client sees, with its wall-clock stamp.
class TelemetryLog {
 public:
  explicit TelemetryLog(client::CraneClient& c) : client_(c) {
    c.on_telemetry([this](const crane_dds::Telemetry& t) {
      std::lock_guard lock(mutex_);
      samples_.push_back(t);
    });
  }
  ~TelemetryLog() { client_.on_telemetry({}); }
  std::vector<crane_dds::Telemetry> between(std::int64_t from_ns, std::int64_t to_ns) const {
    std::lock_guard lock(mutex_);
    std::vector<crane_dds::Telemetry> out;
    for (const auto& t : samples_) {
      if (t.stamp_ns() >= from_ns && t.stamp_ns() <= to_ns) out.push_back(t);
    }
    return out;
  }

 private:
  client::CraneClient& client_;
  mutable std::mutex mutex_;
  std::vector<crane_dds::Telemetry> samples_;
};

/// Deletes the job stores (*.jobs.sqlite*) in `dir`: a test's job ids start unknown.
void remove_job_stores(const std::string& dir);

/// Polls `condition` every 10 ms until true or `timeout_s`. Returns the last value.
bool eventually(const std::function<bool()>& condition, double timeout_s);

/// This process's monotonic clock [s].
double now_s();
/// CPU time (utime + stime) of a process so far [s], 0 when unknown.
double process_cpu_s(pid_t pid);
/// The whole file ("" when it cannot be read: a log not written yet).
std::string read_file(const std::string& path);

}  // namespace crane::it
