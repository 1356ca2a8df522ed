#include "system_fixture.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace crane::it {
namespace {

namespace fs = std::filesystem;

pid_t spawn(const std::string& executable, const std::vector<std::string>& args,
            const std::string& log_file, const std::vector<std::string>& extra_env) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(executable.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  // The child's environment, built before fork (the test process has DDS threads: after fork
  // only async-signal-safe calls).
  std::vector<char*> envp;
  for (char** e = environ; *e != nullptr; ++e) envp.push_back(*e);
  for (const auto& e : extra_env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    // A crashed or killed test must not leave services behind on its domain.
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() == 1) _exit(127);
    const int fd = open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    execve(executable.c_str(), argv.data(), envp.data());
    _exit(127);
  }
  return pid;
}

/// waitpid with a timeout; returns the exit code, or -1 (signal) / -2 (still running).
int wait_exit(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    if (r < 0) return -1;
    if (std::chrono::steady_clock::now() > deadline) return -2;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace

ServiceProcess::ServiceProcess(std::string name, std::string exe, std::vector<std::string> args,
                               std::string log_file)
    : name_(std::move(name)), log_file_(std::move(log_file)) {
  std::vector<std::string> env;
  if (name_.rfind("dispatcher", 0) == 0 && std::getenv("CRANE_JOB_STORE") == nullptr) {
    env.push_back("CRANE_JOB_STORE=" + job_store_path(log_file_, name_));
  }
  pid_ = spawn(exe, args, log_file_, env);
}

std::string ServiceProcess::job_store_path(const std::string& log_file, const std::string& name) {
  return fs::path(log_file).parent_path().string() + "/" + name + ".jobs.sqlite";
}

ServiceProcess::~ServiceProcess() {
  if (pid_ > 0) stop(2.0);
}

bool ServiceProcess::running() const {
  if (pid_ <= 0) return false;
  return kill(pid_, 0) == 0 && waitpid(pid_, nullptr, WNOHANG) == 0;
}

int ServiceProcess::stop(double timeout_s) {
  if (pid_ <= 0) return exit_code_;
  kill(pid_, SIGTERM);
  exit_code_ = wait_exit(pid_, timeout_s);
  if (exit_code_ == -2) {
    kill(pid_, SIGKILL);
    wait_exit(pid_, 5.0);
    exit_code_ = -1;
  }
  pid_ = -1;
  return exit_code_;
}

void ServiceProcess::kill_hard() {
  if (pid_ <= 0) return;
  kill(pid_, SIGKILL);
  wait_exit(pid_, 5.0);
  exit_code_ = -1;
  pid_ = -1;
}

void ServiceProcess::signal(int sig) {
  if (pid_ > 0) kill(pid_, sig);
}

int ServiceProcess::wait(double timeout_s) {
  if (pid_ <= 0) return exit_code_;
  const int code = wait_exit(pid_, timeout_s);
  if (code == -2) return code;
  exit_code_ = code;
  pid_ = -1;
  return code;
}

int run_to_completion(const std::string& exe, const std::vector<std::string>& args, std::string& output,
                      double timeout_s, const std::vector<std::string>& env) {
  const std::string log =
      (fs::temp_directory_path() / ("crane-it-" + std::to_string(getpid()) + ".out")).string();
  const pid_t pid = spawn(exe, args, log, env);
  int code = wait_exit(pid, timeout_s);
  if (code == -2) {
    kill(pid, SIGKILL);
    wait_exit(pid, 5.0);
  }
  std::ifstream in(log);
  std::stringstream s;
  s << in.rdbuf();
  output = s.str();
  fs::remove(log);
  return code;
}

std::string config_path() { return CRANE_IT_SOURCE_DIR "/lab-crane-it.yaml"; }
std::string executable(const std::string& service) {
  return CRANE_IT_BINARY_DIR "/../../services/" + service + "/crane-" + service;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void remove_job_stores(const std::string& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().filename().string().find(".jobs.sqlite") != std::string::npos) fs::remove(entry.path(), ec);
  }
}

bool eventually(const std::function<bool()>& condition, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!condition()) {
    if (std::chrono::steady_clock::now() > deadline) return condition();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

void CraneSystemTest::SetUp() {
  ASSERT_NE(std::getenv("CRANE_DOMAIN_ID"), nullptr)
      << "run through ctest: each test gets its own CRANE_DOMAIN_ID";
  if (plant_file_.empty()) plant_file_ = config_path();
  auto config = config::load_plant_config(plant_file_);
  ASSERT_TRUE(config.ok()) << config.error().message;
  config_ = *config;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  log_dir_ = std::string(CRANE_IT_BINARY_DIR) + "/logs/" + info->test_suite_name() + "." + info->name();
  fs::create_directories(log_dir_);
  remove_job_stores(log_dir_);
  for (const char* name : {"simulator", "controller", "planner", "dispatcher"}) {
    const auto special = service_config_.find(name);
    const std::string file = special == service_config_.end() ? plant_file_ : special->second;
    services_.push_back(std::make_unique<ServiceProcess>(
        name, executable(name), std::vector<std::string>{"--config", file}, log_dir_ + "/" + name + ".log"));
  }
  mes_ = connect();
  ASSERT_NE(mes_, nullptr);
  ASSERT_TRUE(mes_->wait_for_telemetry(10.0)) << "no telemetry from the simulator";
}

void CraneSystemTest::TearDown() {
  mes_.reset();
  stop_services();
}

void CraneSystemTest::stop_services() {
  for (auto it = services_.rbegin(); it != services_.rend(); ++it) {
    const int code = (*it)->stop(10.0);
    EXPECT_EQ(code, 0) << (*it)->name() << " did not exit cleanly on SIGTERM; log: " << (*it)->log_file();
  }
  services_.clear();
}

std::unique_ptr<client::CraneClient> CraneSystemTest::connect() {
  auto client = client::CraneClient::create(config_);
  EXPECT_TRUE(client.ok()) << (client.ok() ? "" : client.error().message);
  if (!client.ok()) return nullptr;
  auto c = std::move(client).value();
  EXPECT_TRUE(c->wait_for_dispatcher(15.0)) << "no dispatcher on the domain";
  return c;
}

crane_dds::JobRequest CraneSystemTest::job(const std::string& id, double target_m, double cable_m,
                                           double vmax_mps, double alpha) const {
  crane_dds::JobRequest r;
  r.job_id(id);
  r.crane_id(config_.crane.id);
  r.target_position_m(target_m);
  r.cable_travel_m(cable_m);
  r.cable_drop_m(cable_m);
  r.max_speed_mps(vmax_mps);
  r.alpha_s_per_rad(alpha);
  r.submitter("integration-test");
  return r;
}

double process_cpu_s(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto paren = stat.rfind(')');  // the command name may hold spaces
  if (paren == std::string::npos) return 0.0;
  std::istringstream fields(stat.substr(paren + 2));
  std::string field;
  long utime = 0, stime = 0;
  for (int n = 3; fields >> field; ++n) {  // field 3 is the state
    if (n == 14) utime = std::stol(field);
    if (n == 15) {
      stime = std::stol(field);
      break;
    }
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

}  // namespace crane::it
