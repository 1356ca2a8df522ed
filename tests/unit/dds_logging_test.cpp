// The service log (crane/dds/logging.h, crane/dds/log_line.h): the text and JSON formats, the
// level filter, whole lines from many threads, and --log-level / --log-json of dds::service_main
// (in-process, and a bad value given to each real service executable).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "crane/util/text.h"
#include "crane/dds/log_line.h"
#include "crane/dds/logging.h"
#include "crane/dds/service.h"

namespace crane::dds {
namespace {

const std::string kTimestamp = R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)";

/// Points the log at a temporary file for one test; restores stderr and the default settings.
class LogCapture : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = std::tmpfile();
    ASSERT_NE(file_, nullptr);
    old_fd_ = set_log_fd(fileno(file_));
  }
  void TearDown() override {
    set_log_fd(old_fd_);
    std::fclose(file_);
    configure_logging({});
  }
  /// Every line written so far, without its newline; fails the test on a last line without one.
  std::vector<std::string> lines() const {
    std::string all;
    char buffer[4096];
    for (off_t at = 0;;) {
      const ssize_t n = ::pread(fileno(file_), buffer, sizeof buffer, at);
      if (n <= 0) break;
      all.append(buffer, static_cast<std::size_t>(n));
      at += n;
    }
    std::vector<std::string> out;
    std::size_t start = 0;
    for (std::size_t nl; (nl = all.find('\n', start)) != std::string::npos; start = nl + 1) {
      out.push_back(all.substr(start, nl - start));
    }
    EXPECT_EQ(start, all.size()) << "a line without its newline: " << all.substr(start);
    return out;
  }

 private:
  std::FILE* file_ = nullptr;
  int old_fd_ = -1;
};

using LogText = LogCapture;
using LogJson = LogCapture;
using LogLevels = LogCapture;
using ServiceLogOptions = LogCapture;

TEST_F(LogText, LineCarriesUtcTimestampLevelServiceCraneAndJob) {
  configure_logging({"controller"});
  const auto before = std::chrono::system_clock::now();
  LogLine(Level::kWarn).crane("lab-crane").job("a") << "job 'a': tracking " << 2.5 << " s move\n";
  LogLine() << "running (config plant.yaml)";
  const auto all = lines();
  ASSERT_EQ(all.size(), 2u);
  std::smatch m;
  ASSERT_TRUE(std::regex_match(
      all[0], m,
      std::regex("(" + kTimestamp +
                 ") warn  crane=lab-crane job=a crane-controller: job 'a': tracking 2\\.5 s move")))
      << all[0];
  EXPECT_TRUE(std::regex_match(
      all[1], std::regex(kTimestamp + " info  crane-controller: running \\(config plant.yaml\\)")))
      << all[1];
  // The timestamp is UTC (timegm of it is now, give or take the test's own run time).
  std::tm tm{};
  ASSERT_NE(strptime(m[1].str().c_str(), "%Y-%m-%dT%H:%M:%S", &tm), nullptr);
  const auto at = std::chrono::system_clock::from_time_t(timegm(&tm));
  EXPECT_LE(std::chrono::abs(at - before), std::chrono::seconds(5)) << m[1];
}

TEST_F(LogText, OddIdsAreQuotedAndAnOddMessageStaysOneLine) {
  configure_logging({"dispatcher"});
  LogLine(Level::kError).crane("crane 2").job("say \"hi\"") << "bad\nbytes \x01\xff end";
  const auto all = lines();
  ASSERT_EQ(all.size(), 1u);
  const std::string expected =
      R"( error crane="crane 2" job="say \"hi\"" crane-dispatcher: bad\x0abytes \x01\xff end)";
  ASSERT_GE(all[0].size(), expected.size());
  EXPECT_EQ(all[0].substr(all[0].size() - expected.size()), expected) << all[0];
  EXPECT_TRUE(text::is_valid_utf8(all[0]));
}

TEST_F(LogJson, LinesParseAndCarryTheFieldsWhateverTheMessage) {
  configure_logging({"dispatcher", Level::kInfo, true});
  const std::string message = "quote \" backslash \\ newline \n tab \t bell \x07 invalid \xff\xc3( end";
  LogLine(Level::kError).crane("lab-crane").job("job \"1\"") << message << "\n";
  LogLine() << "no crane, no job";
  const auto all = lines();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].rfind(R"({"ts":")", 0), 0u) << all[0];
  nlohmann::json first;
  ASSERT_NO_THROW(first = nlohmann::json::parse(all[0])) << all[0];
  EXPECT_TRUE(std::regex_match(first.at("ts").get<std::string>(), std::regex(kTimestamp)));
  EXPECT_EQ(first.at("level"), "error");
  EXPECT_EQ(first.at("service"), "crane-dispatcher");
  EXPECT_EQ(first.at("crane"), "lab-crane");
  EXPECT_EQ(first.at("job"), "job \"1\"");
  const std::string msg = first.at("msg").get<std::string>();
  EXPECT_EQ(msg.rfind("quote \" backslash \\ newline \n tab \t bell \x07 invalid ", 0), 0u) << msg;
  EXPECT_NE(msg.find("\xEF\xBF\xBD"), std::string::npos) << "invalid UTF-8 not replaced by U+FFFD: " << msg;
  EXPECT_EQ(msg.substr(msg.size() - 4), " end");  // the trailing newline is not part of the message
  EXPECT_TRUE(text::is_valid_utf8(msg));

  nlohmann::json second;
  ASSERT_NO_THROW(second = nlohmann::json::parse(all[1])) << all[1];
  EXPECT_EQ(second.at("level"), "info");
  EXPECT_EQ(second.at("msg"), "no crane, no job");
  EXPECT_FALSE(second.contains("crane"));
  EXPECT_FALSE(second.contains("job"));
}

TEST_F(LogLevels, LinesBelowTheLevelAreDropped) {
  configure_logging({"planner", Level::kWarn});
  EXPECT_FALSE(log_enabled(Level::kInfo));
  EXPECT_TRUE(log_enabled(Level::kWarn));
  LogLine(Level::kTrace) << "trace line";
  LogLine(Level::kDebug) << "debug line";
  LogLine() << "info line";
  LogLine(Level::kWarn) << "warn line";
  LogLine(Level::kError) << "error line";
  auto all = lines();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_NE(all[0].find(" warn  crane-planner: warn line"), std::string::npos) << all[0];
  EXPECT_NE(all[1].find(" error crane-planner: error line"), std::string::npos) << all[1];

  configure_logging({"planner", Level::kTrace});
  LogLine(Level::kTrace) << "trace line";
  configure_logging({"planner", Level::kOff});
  LogLine(Level::kError) << "error line";
  LogLine(Level::kOff) << "off line";
  all = lines();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_NE(all[2].find(" trace crane-planner: trace line"), std::string::npos) << all[2];
}

TEST(LogLevelNames, ReadBackAndUnknownOnesAreRefused) {
  for (const Level level :
       {Level::kTrace, Level::kDebug, Level::kInfo, Level::kWarn, Level::kError, Level::kOff}) {
    EXPECT_EQ(level_from_name(name_of(level)), level);
  }
  EXPECT_FALSE(level_from_name("warning").has_value());
  EXPECT_FALSE(level_from_name("INFO").has_value());
}

TEST(LogLevelOfSeverity, EachSeverityHasItsLevel) {
  EXPECT_EQ(level_of(Severity::kDebug), Level::kDebug);
  EXPECT_EQ(level_of(Severity::kInfo), Level::kInfo);
  EXPECT_EQ(level_of(Severity::kWarn), Level::kWarn);
  EXPECT_EQ(level_of(Severity::kError), Level::kError);
}

TEST_F(LogText, LinesFromManyThreadsStayWhole) {
  configure_logging({"simulator"});
  constexpr int kThreads = 4;
  constexpr int kLines = 250;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([t] {
      for (int i = 0; i < kLines; ++i) {
        LogLine().crane("c" + std::to_string(t))
            << "thread " << t << " line " << i << " " << std::string(200, 'x');
      }
    });
  }
  for (auto& thread : threads) thread.join();
  const auto all = lines();
  ASSERT_EQ(all.size(), static_cast<std::size_t>(kThreads * kLines));
  const std::regex whole(kTimestamp + " info  crane=c(\\d) crane-simulator: thread (\\d) line \\d+ x{200}");
  for (const auto& line : all) {
    std::smatch m;
    ASSERT_TRUE(std::regex_match(line, m, whole)) << line;
    EXPECT_EQ(m[1], m[2]);
  }
}

/// Runs dds::service_main in-process with `flags` and a node factory that logs one line at each
/// level and then fails (exit 1): what the service's flags make of its log.
int run_service(const std::vector<std::string>& flags) {
  std::vector<std::string> args = {"crane-test", "--config", CRANE_CONFIG_DIR "/lab-crane.yaml"};
  args.insert(args.end(), flags.begin(), flags.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return service_main(
      static_cast<int>(argv.size()), argv.data(), "test",
      [](asio::io_context&, const config::PlantConfig& config) -> Expected<std::unique_ptr<Node>> {
        LogLine(Level::kDebug).crane(config.crane.id) << "debug from the node";
        LogLine(Level::kInfo).crane(config.crane.id) << "info from the node";
        LogLine(Level::kWarn).crane(config.crane.id).job("j") << "warn from the node";
        return Error{"test", "the test node does not start"};
      });
}

TEST_F(ServiceLogOptions, LogLevelFiltersTheServicesLines) {
  EXPECT_EQ(run_service({"--log-level", "warn"}), 1);
  const auto all = lines();
  ASSERT_EQ(all.size(), 2u) << "info or debug lines passed --log-level warn";
  EXPECT_NE(all[0].find(" warn  crane=lab-crane job=j crane-test: warn from the node"), std::string::npos)
      << all[0];
  EXPECT_NE(all[1].find(" error crane-test: the test node does not start"), std::string::npos) << all[1];
}

TEST_F(ServiceLogOptions, DefaultLevelIsInfo) {
  EXPECT_EQ(run_service({}), 1);
  const auto all = lines();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_NE(all[0].find(" info  crane=lab-crane crane-test: info from the node"), std::string::npos)
      << all[0];
}

TEST_F(ServiceLogOptions, LogJsonWritesOneObjectPerLine) {
  EXPECT_EQ(run_service({"--log-json", "--log-level", "debug"}), 1);
  const auto all = lines();
  ASSERT_EQ(all.size(), 4u);
  for (const auto& line : all) {
    nlohmann::json j;
    ASSERT_NO_THROW(j = nlohmann::json::parse(line)) << line;
    EXPECT_EQ(j.at("service"), "crane-test");
  }
  EXPECT_EQ(nlohmann::json::parse(all[0]).at("level"), "debug");
  EXPECT_EQ(nlohmann::json::parse(all[2]).at("job"), "j");
  EXPECT_EQ(nlohmann::json::parse(all[3]).at("msg"), "the test node does not start");
}

/// Runs `command` through the shell; returns its exit status and fills `output` (stdout + stderr).
int run_command(const std::string& command, std::string& output) {
  std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[512];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;) output.append(buffer, n);
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(ServiceExecutables, BadLogLevelExitsTwoNamingTheOption) {
  for (const char* exe :
       {CRANE_DISPATCHER_EXE, CRANE_PLANNER_EXE, CRANE_CONTROLLER_EXE, CRANE_SIMULATOR_EXE}) {
    std::string output;
    EXPECT_EQ(run_command(std::string(exe) + " --config " CRANE_CONFIG_DIR "/lab-crane.yaml --log-level loud",
                          output),
              2)
        << exe << ": " << output;
    EXPECT_NE(output.find("--log-level"), std::string::npos) << exe << ": " << output;
    EXPECT_NE(output.find("loud"), std::string::npos) << exe << ": " << output;
  }
}

}  // namespace
}  // namespace crane::dds
