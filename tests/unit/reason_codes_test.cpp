// The reason codes: one list in code (crane/dispatch/reason_codes.h), one table for people
// (idl/README.md, "Reason codes"), and the sources that emit them. Fails when
//  (a) the list and the table differ (a code, who sets it, the job state), or
//  (b) the sources emit a code literal that is not in the list (the file and line are named), or
//  (c) the list holds a code that no source emits.
// The sources are read, not run: the patterns below are the ways codes are emitted here.
#include "crane/dispatch/reason_codes.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using crane::dispatch::find_reason_code;
using crane::dispatch::kReasonCodes;
using crane::dispatch::SetBy;

const fs::path kSource{CRANE_SOURCE_DIR};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  const auto e = s.find_last_not_of(" \t");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

/// "transport, dispatcher" -> the set, as in the header.
std::string set_by_text(SetBy s) {
  std::string out;
  const std::pair<SetBy, const char*> names[] = {{SetBy::kTransport, "transport"},
                                                 {SetBy::kDispatcher, "dispatcher"},
                                                 {SetBy::kPlanner, "planner"},
                                                 {SetBy::kController, "controller"}};
  for (const auto& [one, name] : names) {
    if (crane::dispatch::has(s, one)) out += (out.empty() ? "" : ", ") + std::string(name);
  }
  return out;
}

struct TableRow {
  std::string set_by;
  std::string job_state;
  int line = 0;
};

/// The rows of the table under "## Reason codes" in idl/README.md: | `code` | set by | state | meaning |.
std::map<std::string, TableRow> readme_table() {
  std::ifstream in(kSource / "idl" / "README.md");
  std::map<std::string, TableRow> rows;
  std::string line;
  bool inside = false;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.rfind("## ", 0) == 0) inside = line == "## Reason codes";
    if (!inside || line.rfind("| `", 0) != 0) continue;
    std::vector<std::string> cells;
    std::stringstream s(line.substr(1));
    std::string cell;
    while (std::getline(s, cell, '|')) cells.push_back(trim(cell));
    if (cells.size() < 4) {
      ADD_FAILURE() << "idl/README.md:" << n << ": a reason-code row needs 4 cells: " << line;
      continue;
    }
    const std::string code = cells[0].substr(1, cells[0].find('`', 1) - 1);
    rows[code] = TableRow{cells[1], cells[2] == "—" ? "" : cells[2], n};
  }
  return rows;
}

struct Emitted {
  std::string code;
  std::string where;  // file:line
};

std::vector<Emitted> scan_sources();

const std::vector<Emitted>& emitted_codes() {
  static const std::vector<Emitted> codes = scan_sources();
  return codes;
}

/// Every code literal the sources under common/src and services emit, by the patterns codes are
/// emitted with here (read once).
std::vector<Emitted> scan_sources() {
  const char* const id = R"re("([a-z][a-z0-9_]*)")re";
  const std::vector<std::regex> patterns = {
      std::regex(std::string(R"re(Error\{)re") + id),                      // crane::Error{"code", ...}
      std::regex(std::string(R"re(Phase::k[A-Za-z]+,\s*)re") + id),       // finish(lane, job, Phase::kX, "code", ...)
      std::regex(std::string(R"re(StopKind::k[A-Za-z]+,\s*)re") + id),    // stop_job(lane, job, StopKind::kX, "code", ...)
      std::regex(std::string(R"re(reason_code\s*=\s*)re") + id),          // status.reason_code = "code"
      std::regex(std::string(R"re(reason_code\()re") + id + R"re(\))re"),     // plan.reason_code("code")
      std::regex(std::string(R"re(\brefuse\([^,()]*,\s*)re") + id),       // ControllerCore::refuse(job, "code", ...)
      std::regex(std::string(R"re(\bfail\()re") + id),                    // dds::validate's checker: fail("code", ...)
      std::regex(std::string(R"re(\.text\([^;]*,\s*)re") + id + R"re(\))re"), // c.text(field, value, empty_ok, "code")
      std::regex(std::string(R"re(code\s*:\s*)re") + id),                 // cond ? error.code : "fallback"
  };
  std::vector<Emitted> out;
  for (const char* dir : {"common/src", "services"}) {
    for (const auto& entry : fs::recursive_directory_iterator(kSource / dir)) {
      const auto ext = entry.path().extension();
      if (!entry.is_regular_file() || (ext != ".cpp" && ext != ".h")) continue;
      std::ifstream in(entry.path());
      std::string line;
      int n = 0;
      while (std::getline(in, line)) {
        ++n;
        if (trim(line).rfind("//", 0) == 0) continue;  // a comment names codes without emitting them
        for (const auto& pattern : patterns) {
          for (std::sregex_iterator it(line.begin(), line.end(), pattern), end; it != end; ++it) {
            out.push_back({(*it)[1].str(), fs::relative(entry.path(), kSource).string() + ":" + std::to_string(n)});
          }
        }
      }
    }
  }
  return out;
}

/// crane::Error codes that are not reason codes: they stop a process or a command, or stay inside
/// one component, and never reach a JobStatus, a Plan or a ControllerStatus.
const std::map<std::string, std::string> kNotReasonCodes = {
    {"config", "a bad plant file (common/src/config): the service stops at start-up"},
    {"bad_crane_list", "a bad --cranes list: the service stops at start-up"},
    {"bad_record", "a job-store record that does not decode (the dispatcher reports job_store_error)"},
    {"job_store", "a job-store failure (the dispatcher reports job_store_error or stops)"},
    {"bad_baseline", "cranectl compare's baseline settings: offline only"},
    {"bad_stop_start", "the stop ramp's guard on its start: the controller brakes instead"},
    {"usage", "cranectl's command line"},
    {"reset_not_permitted", "cranectl reset as a role that may not reset"},
    {"bad_domain_id", "a bad $CRANE_DOMAIN_ID: the program stops"},
    {"bad_profile", "a Fast DDS XML profile that does not load: the program stops"},
    {"profile_not_found", "a missing Fast DDS XML profile: the program stops"},
    {"profile_not_applied", "the built-in loopback profile did not take effect: the program stops"},
    {"dds", "a DDS entity that cannot be created: the program stops"},
    {"bad_identity", "a security role that does not exist: the program stops"},
    {"security_file", "a security file that is missing or does not verify: the program stops"},
    {"security_required", "a profile beyond loopback without security: the program stops"},
    {"bad_metrics_endpoint", "a bad --metrics value: the service stops"},
    {"metrics_listen", "a --metrics address the service cannot listen on: the service stops"},
    {"rejected", "a sample the DDS layer refused: counted and logged by the reader"},
    {"bad_load_height", "plan_route's guard on a negative load height: the bus refuses one first (bad_field)"},
    {"io", "cranectl's output files (a CSV or a plot it cannot write)"},
};

/// Codes the sources compose at run time instead of writing them out.
const std::map<std::string, std::string> kComposed = {
    {"planner_lost", "common/src/dispatch/dispatcher_core.cpp: lost + \"_lost\""},
};

TEST(ReasonCodes, ListIsWellFormed) {
  std::set<std::string> seen;
  for (const auto& r : kReasonCodes) {
    EXPECT_TRUE(seen.insert(std::string(r.code)).second) << "listed twice: " << r.code;
    EXPECT_TRUE(std::regex_match(std::string(r.code), std::regex("[a-z][a-z0-9_]*"))) << r.code;
    EXPECT_LE(r.code.size(), 63U) << r.code;
    EXPECT_FALSE(r.meaning.empty()) << r.code;
    const std::set<std::string> states = {"", "EXECUTING", "SUCCEEDED", "FAILED", "REJECTED", "CANCELLED"};
    EXPECT_TRUE(states.count(std::string(r.job_state))) << r.code << ": job state '" << r.job_state << "'";
    EXPECT_EQ(find_reason_code(r.code), &r);
  }
  EXPECT_EQ(find_reason_code("no_such_code"), nullptr);
}

TEST(ReasonCodes, ListAndReadmeTableAgree) {
  const auto table = readme_table();
  ASSERT_FALSE(table.empty()) << "no table under \"## Reason codes\" in idl/README.md";
  for (const auto& r : kReasonCodes) {
    const auto it = table.find(std::string(r.code));
    if (it == table.end()) {
      ADD_FAILURE() << "'" << r.code << "' is in reason_codes.h but not in the table of idl/README.md";
      continue;
    }
    EXPECT_EQ(it->second.set_by, set_by_text(r.set_by))
        << "idl/README.md:" << it->second.line << ": '" << r.code << "': set by";
    EXPECT_EQ(it->second.job_state, r.job_state) << "idl/README.md:" << it->second.line << ": '" << r.code
                                                 << "': job state (\"—\" for none)";
  }
  for (const auto& [code, row] : table) {
    EXPECT_NE(find_reason_code(code), nullptr)
        << "idl/README.md:" << row.line << ": '" << code << "' is in the table but not in reason_codes.h";
  }
}

TEST(ReasonCodes, EverySourceCodeIsListed) {
  const auto emitted = emitted_codes();
  ASSERT_FALSE(emitted.empty()) << "no code found under " << kSource << ": the patterns no longer match";
  for (const auto& e : emitted) {
    if (find_reason_code(e.code) || kNotReasonCodes.count(e.code)) continue;
    ADD_FAILURE() << e.where << ": code '" << e.code
                  << "' is emitted but not in common/include/crane/dispatch/reason_codes.h (a reason code: add "
                     "it there and to idl/README.md; not one: add it to kNotReasonCodes here)";
  }
}

TEST(ReasonCodes, EveryListedCodeIsEmitted) {
  std::set<std::string> emitted;
  for (const auto& e : emitted_codes()) emitted.insert(e.code);
  for (const auto& r : kReasonCodes) {
    const std::string code(r.code);
    EXPECT_TRUE(emitted.count(code) || kComposed.count(code))
        << "'" << code << "' is listed in reason_codes.h but no source under common/src or services emits it";
  }
  for (const auto& [code, why] : kNotReasonCodes) {
    EXPECT_EQ(find_reason_code(code), nullptr) << "'" << code << "' is both a reason code and not one (" << why << ")";
  }
}

}  // namespace
