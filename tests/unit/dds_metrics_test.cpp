// The metrics module (crane/dds/metrics.h) on a real loopback port: what --metrics accepts, the
// exposer's /metrics text fetched over a plain socket, handles that are no-ops while metrics are
// off, a service refusing a bad --metrics with exit 2, and the dispatcher's job counts
// (services/dispatcher/dispatcher_metrics.h) from a sequence of status effects.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "crane/config/plant_config.h"
#include "crane/dds/metrics.h"
#include "dispatcher_metrics.h"

namespace crane::dds {
namespace {

/// The body of GET /metrics on 127.0.0.1:port ("" when nothing answers).
std::string scrape(std::uint16_t port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  timeval timeout{5, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(port);
  inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
  std::string response;
  if (connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0) {
    const std::string request = "GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
    if (send(fd, request.data(), request.size(), 0) == static_cast<ssize_t>(request.size())) {
      char buffer[4096];
      for (ssize_t n; (n = recv(fd, buffer, sizeof buffer, 0)) > 0;)
        response.append(buffer, static_cast<std::size_t>(n));
    }
  }
  close(fd);
  const std::size_t body = response.find("\r\n\r\n");
  return body == std::string::npos ? "" : response.substr(body + 4);
}

/// A loopback TCP socket listening on a free port (closed on destruction).
struct BusyPort {
  BusyPort() {
    fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    inet_pton(AF_INET, "127.0.0.1", &address.sin_addr);
    socklen_t size = sizeof address;
    if (bind(fd, reinterpret_cast<sockaddr*>(&address), size) == 0 && listen(fd, 1) == 0 &&
        getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) == 0) {
      port = ntohs(address.sin_port);
    }
  }
  ~BusyPort() { close(fd); }
  int fd = -1;
  std::uint16_t port = 0;
};

std::unique_ptr<MetricsServer> start_on_free_port() {
  auto server = MetricsServer::start(MetricsEndpoint{"127.0.0.1", 0});
  EXPECT_TRUE(server.ok()) << (server.ok() ? "" : server.error().message);
  return server.ok() ? std::move(server).value() : nullptr;
}

TEST(DdsMetrics, EndpointIsAddrColonPort) {
  auto full = parse_metrics_endpoint("127.0.0.1:9464");
  ASSERT_TRUE(full.ok()) << full.error().message;
  EXPECT_EQ(full->address, "127.0.0.1");
  EXPECT_EQ(full->port, 9464);
  auto port_only = parse_metrics_endpoint(":9100");
  ASSERT_TRUE(port_only.ok()) << port_only.error().message;
  EXPECT_EQ(port_only->address, "127.0.0.1");
  EXPECT_EQ(port_only->port, 9100);
  EXPECT_TRUE(parse_metrics_endpoint("0.0.0.0:0").ok());
  EXPECT_TRUE(parse_metrics_endpoint("localhost:9464").ok());
  for (const char* bad : {"nonsense", "", "127.0.0.1", "127.0.0.1:", "127.0.0.1:65536", "127.0.0.1:-1",
                          "127.0.0.1:94x", "crane-host:9464", "1.2.3:9464"}) {
    auto parsed = parse_metrics_endpoint(bad);
    ASSERT_FALSE(parsed.ok()) << bad;
    EXPECT_EQ(parsed.error().code, "bad_metrics_endpoint");
    EXPECT_NE(parsed.error().message.find(std::string("'") + bad + "'"), std::string::npos)
        << parsed.error().message;
  }
}

TEST(DdsMetrics, HandlesAreNoOpsWhileMetricsAreOff) {
  ASSERT_FALSE(metrics().enabled());
  metrics().counter("crane_test_total", "test").inc();
  metrics().gauge("crane_test_gauge", "test").set(2.0);
  metrics().histogram("crane_test_seconds", "test", {0.1, 1.0}).observe(0.5);
  Counter().inc();
  Gauge().add(1.0);
  Histogram().observe(1.0);
}

TEST(DdsMetrics, ExposerServesTheRegistryAndResidentMemory) {
  auto server = start_on_free_port();
  ASSERT_NE(server, nullptr);
  ASSERT_NE(server->port(), 0);
  ASSERT_TRUE(metrics().enabled());
  const Counter jobs = metrics().counter("crane_test_jobs_total", "Test jobs.", {{"crane", "lab-crane"}});
  jobs.inc();
  jobs.inc(2.0);
  metrics().gauge("crane_test_length", "Test gauge.").set(4.0);
  metrics().histogram("crane_test_seconds", "Test histogram.", {0.1, 1.0}).observe(0.5);

  const std::string text = scrape(server->port());
  EXPECT_NE(text.find("# TYPE crane_test_jobs_total counter"), std::string::npos) << text;
  EXPECT_NE(text.find("crane_test_jobs_total{crane=\"lab-crane\"} 3"), std::string::npos) << text;
  EXPECT_NE(text.find("crane_test_length 4"), std::string::npos) << text;
  EXPECT_NE(text.find("crane_test_seconds_bucket{le=\"1\"} 1"), std::string::npos) << text;
  EXPECT_NE(text.find("crane_test_seconds_count 1"), std::string::npos) << text;
  const std::size_t rss = text.find("\nprocess_resident_memory_bytes ");
  ASSERT_NE(rss, std::string::npos) << text;
  EXPECT_GT(std::stod(text.substr(rss + 31)), 1e6);  // this test process: some MB

  const std::uint16_t port = server->port();
  server.reset();
  EXPECT_FALSE(metrics().enabled());
  EXPECT_EQ(scrape(port), "");  // no longer served
}

TEST(DdsMetrics, APortInUseIsRefusedWithTheReason) {
  BusyPort busy;
  ASSERT_NE(busy.port, 0);
  auto server = MetricsServer::start(MetricsEndpoint{"127.0.0.1", busy.port});
  ASSERT_FALSE(server.ok());
  EXPECT_EQ(server.error().code, "metrics_listen");
  EXPECT_NE(server.error().message.find("in use"), std::string::npos) << server.error().message;
  EXPECT_FALSE(metrics().enabled());
}

TEST(DdsMetrics, OneServerPerProcess) {
  auto first = start_on_free_port();
  ASSERT_NE(first, nullptr);
  auto second = MetricsServer::start(MetricsEndpoint{"127.0.0.1", 0});
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.error().code, "metrics_listen");
}

/// `command` with its stderr; its exit status.
int run(const std::string& command, std::string& output) {
  std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(DdsMetrics, AServiceRefusesABadMetricsFlagWithExit2) {
  const std::string planner =
      std::string(CRANE_PLANNER_EXE) + " --config " CRANE_CONFIG_DIR "/lab-crane.yaml";
  std::string output;
  EXPECT_EQ(run(planner + " --metrics nonsense", output), 2) << output;
  EXPECT_NE(output.find("--metrics 'nonsense': no port"), std::string::npos) << output;

  BusyPort busy;
  ASSERT_NE(busy.port, 0);
  output.clear();
  EXPECT_EQ(run(planner + " --metrics 127.0.0.1:" + std::to_string(busy.port), output), 2) << output;
  EXPECT_NE(output.find("--metrics: cannot listen on 127.0.0.1:" + std::to_string(busy.port) +
                        ": the port is in use"),
            std::string::npos)
      << output;
}

// ------------------------------------------------------------------------------ dispatcher

dispatch::Effect status_effect(const std::string& job, const std::string& lane, dispatch::JobState state,
                               std::int64_t finished_ns = 0) {
  dispatch::JobStatus status;
  status.job_id = job;
  status.crane_id = lane;
  status.state = state;
  status.finished_ns = finished_ns;
  return {lane, dispatch::PublishStatus{status}};
}

constexpr std::int64_t kNowNs = 1'000'000'000'000;
std::int64_t fake_wall_ns() { return kNowNs; }

TEST(DdsMetrics, DispatcherCountsEachJobStateOnce) {
  auto server = start_on_free_port();
  ASSERT_NE(server, nullptr);
  auto plant = config::parse_plant_config("crane:\n  id: lab-crane\n", "plant.yaml");
  ASSERT_TRUE(plant.ok()) << plant.error().message;
  services::DispatcherMetrics counts(*plant, metrics(), &fake_wall_ns);
  using S = dispatch::JobState;
  const std::string text_before = scrape(server->port());
  EXPECT_NE(text_before.find("crane_jobs_total{crane=\"lab-crane\",state=\"cancelled\"} 0"),
            std::string::npos)
      << text_before;
  EXPECT_NE(text_before.find("crane_queue_length{crane=\"lab-crane\"} 0"), std::string::npos) << text_before;

  // Job a runs; its queue position and progress are published again and again.
  for (S state : {S::kQueued, S::kQueued, S::kPlanning, S::kExecuting, S::kExecuting}) {
    counts.observe(status_effect("a", "lab-crane", state));
  }
  counts.observe(status_effect("b", "lab-crane", S::kQueued));
  counts.observe(status_effect("c", "lab-crane", S::kQueued));
  counts.observe(status_effect("a", "lab-crane", S::kSucceeded, kNowNs));
  counts.observe(status_effect("a", "lab-crane", S::kSucceeded, kNowNs));  // a repeated request
  counts.observe(status_effect("c", "lab-crane", S::kCancelled, kNowNs));
  counts.observe(status_effect("x", "", S::kRejected, kNowNs));         // no crane of the plant
  counts.observe(status_effect("y", "made-up", S::kRejected, kNowNs));  // never a label
  // The final statuses a restarted dispatcher publishes again: history, not counted.
  counts.observe(status_effect("old", "lab-crane", S::kSucceeded, kNowNs - 3'600'000'000'000));
  counts.observe(status_effect("old", "lab-crane", S::kSucceeded, kNowNs - 3'600'000'000'000));
  counts.observe({"lab-crane", dispatch::Log{"not a status"}});
  dispatch::HeartbeatInfo beat;
  beat.jobs_active = 1;
  counts.heartbeat(beat);

  const std::string text = scrape(server->port());
  for (const char* line : {"crane_jobs_total{crane=\"lab-crane\",state=\"queued\"} 3",
                           "crane_jobs_total{crane=\"lab-crane\",state=\"planning\"} 1",
                           "crane_jobs_total{crane=\"lab-crane\",state=\"executing\"} 1",
                           "crane_jobs_total{crane=\"lab-crane\",state=\"succeeded\"} 1",
                           "crane_jobs_total{crane=\"lab-crane\",state=\"cancelled\"} 1",
                           "crane_jobs_total{crane=\"lab-crane\",state=\"failed\"} 0",
                           "crane_jobs_total{crane=\"\",state=\"rejected\"} 2",
                           "crane_queue_length{crane=\"lab-crane\"} 1", "crane_jobs_active 1"}) {
    EXPECT_NE(text.find(std::string("\n") + line + "\n"), std::string::npos) << line << " in\n" << text;
  }
  EXPECT_EQ(text.find("made-up"), std::string::npos) << text;
}

}  // namespace
}  // namespace crane::dds
