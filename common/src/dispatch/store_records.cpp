#include "crane/dispatch/store_records.h"

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "crane/util/interface_bounds.h"
#include "crane/util/text.h"

namespace crane::dispatch {
namespace {

using nlohmann::json;

using bounds::kIdBytes;
using bounds::kTextBytes;

/// A double as JSON: a number, or "nan" / "inf" / "-inf".
json number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

double number_of(const json& j) {
  if (j.is_string()) {
    const auto& s = j.get_ref<const std::string&>();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
    throw std::invalid_argument("not a number: '" + text::printable(s, 32) + "'");
  }
  return j.get<double>();  // throws json::type_error unless a number
}

/// An integer of type T: a JSON integer within T's range. A float (JSON reads an integer literal
/// beyond 64 bits as one) or an integer out of range is refused: converting either is undefined.
template <typename T>
T integer_of(const json& j) {
  if (j.is_number_unsigned()) {
    const auto v = j.get<std::uint64_t>();
    if (v <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())) return static_cast<T>(v);
  } else if (j.is_number_integer()) {
    const auto v = j.get<std::int64_t>();
    if (v >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
        (v < 0 || static_cast<std::uint64_t>(v) <= static_cast<std::uint64_t>(std::numeric_limits<T>::max()))) {
      return static_cast<T>(v);
    }
  }
  throw std::invalid_argument("not an integer in range: " +
                              text::printable(j.dump(-1, ' ', false, json::error_handler_t::replace), 32));
}

Expected<std::string> dump(const json& j) {
  try {
    // Invalid UTF-8 (which the core never stores, but a record must never make it throw) is
    // replaced rather than thrown on.
    return j.dump(-1, ' ', false, json::error_handler_t::replace);
  } catch (const json::exception& e) {
    return Error{"bad_record", std::string("cannot encode store record: ") + e.what()};
  }
}

json request_json(const JobRequest& r) {
  json j = {{"job_id", r.job_id},
          {"crane_id", r.crane_id},
          {"target_m", number(r.target_position_m)},
          {"cable_travel_m", number(r.cable_travel_m)},
          {"cable_drop_m", number(r.cable_drop_m)},
          {"vmax_mps", number(r.max_speed_mps)},
          {"alpha", number(r.alpha_s_per_rad)},
          {"priority", r.priority},
          {"submitter", r.submitter},
          {"payload_kg", number(r.payload_mass_kg)}};
  // A crane with a bridge (interface version 6); a one-axis job's record is as before.
  if (r.target_bridge_position_m != 0.0) j["target_y_m"] = number(r.target_bridge_position_m);
  // A transport order (interface version 7); a move of coordinates' record is as before.
  if (r.is_order()) {
    j["from_location"] = r.from_location;
    j["to_location"] = r.to_location;
  }
  if (r.load_height_m != 0.0) j["load_height_m"] = number(r.load_height_m);
  return j;
}

/// An id read back: clean text within its bound (a hand-edited or hostile store must not put
/// anything into a status that the bus would not accept).
std::string id_of(const json& j, bool allow_empty) {
  std::string s = j.get<std::string>();
  if (auto problem = text::text_problem(s, kIdBytes, allow_empty)) {
    throw std::invalid_argument("id '" + text::printable(s, 64) + "': " + *problem);
  }
  return s;
}

/// A text read back, made printable and fit to its bound.
std::string text_of(const json& j, std::size_t bound) {
  const std::string s = j.get<std::string>();
  return text::fit(text::is_clean_text(s, bound) ? s : text::printable(s, bound), bound);
}

JobRequest request_of(const json& j) {
  JobRequest r;
  r.job_id = id_of(j.at("job_id"), false);
  r.crane_id = id_of(j.at("crane_id"), true);
  r.target_position_m = number_of(j.at("target_m"));
  r.cable_travel_m = number_of(j.at("cable_travel_m"));
  r.cable_drop_m = number_of(j.at("cable_drop_m"));
  r.max_speed_mps = number_of(j.at("vmax_mps"));
  r.alpha_s_per_rad = number_of(j.at("alpha"));
  r.priority = integer_of<std::int32_t>(j.at("priority"));
  r.submitter = text_of(j.at("submitter"), kIdBytes);
  // Records written before interface version 4 carry no payload: the plant model's.
  if (j.contains("payload_kg")) r.payload_mass_kg = number_of(j.at("payload_kg"));
  if (j.contains("target_y_m")) r.target_bridge_position_m = number_of(j.at("target_y_m"));
  if (j.contains("from_location")) r.from_location = id_of(j.at("from_location"), false);
  if (j.contains("to_location")) r.to_location = id_of(j.at("to_location"), false);
  if (j.contains("load_height_m")) r.load_height_m = number_of(j.at("load_height_m"));
  return r;
}

StoreRecord decode(const json& j) {
  StoreRecord out;
  const std::string e = j.at("e").get<std::string>();
  if (e == "start") {
    out.kind = StoreRecord::Kind::kStart;
    out.job_id = id_of(j.at("job_id"), false);
    out.ns = integer_of<std::int64_t>(j.at("started_ns"));
    return out;
  }
  if (e == "estop" || e == "reset") {
    out.kind = e == "estop" ? StoreRecord::Kind::kEmergencyStop : StoreRecord::Kind::kReset;
    out.crane_id = id_of(j.at("crane_id"), false);
    out.ns = integer_of<std::int64_t>(j.at("ns"));
    if (e == "estop" && j.contains("by")) out.by = text_of(j.at("by"), kTextBytes);
    return out;
  }
  if (e != "accept" && e != "final") throw std::invalid_argument("unknown event '" + text::printable(e, 32) + "'");
  out.request = request_of(j.at("request"));
  out.ns = integer_of<std::int64_t>(j.at("submitted_ns"));
  if (e == "accept") {
    out.kind = StoreRecord::Kind::kAccept;
    return out;
  }
  out.kind = StoreRecord::Kind::kFinal;
  JobStatus& st = out.status;
  const int state = integer_of<int>(j.at("state"));
  if (state < static_cast<int>(JobState::kSucceeded) || state > static_cast<int>(JobState::kCancelled)) {
    throw std::invalid_argument("final record with state " + std::to_string(state));
  }
  st.state = static_cast<JobState>(state);
  st.reason_code = text_of(j.at("reason_code"), kIdBytes);
  st.reason_text = text_of(j.at("reason_text"), kTextBytes);
  st.submitted_ns = out.ns;
  st.started_ns = integer_of<std::int64_t>(j.at("started_ns"));
  st.finished_ns = integer_of<std::int64_t>(j.at("finished_ns"));
  st.start_position_m = number_of(j.at("start_m"));
  st.progress = number_of(j.at("progress"));
  if (j.contains("start_y_m")) st.start_bridge_position_m = number_of(j.at("start_y_m"));
  if (j.contains("load_on_hook")) st.load_on_hook = j.at("load_on_hook").get<bool>();
  if (j.contains("step")) {
    const int step = integer_of<int>(j.at("step"));
    if (step < 0 || step > static_cast<int>(OrderStep::kDone)) {
      throw std::invalid_argument("final record with step " + std::to_string(step));
    }
    st.step = static_cast<OrderStep>(step);
  }
  if (j.contains("plan")) {
    const json& a = j.at("plan");
    st.plan = {true,
               number_of(a.at(0)),
               number_of(a.at(1)),
               number_of(a.at(2)),
               number_of(a.at(3)),
               number_of(a.at(4)),
               number_of(a.at(5))};
  }
  if (j.contains("outcome")) {
    const json& a = j.at("outcome");
    st.outcome = {true,
                  number_of(a.at(0)),
                  number_of(a.at(1)),
                  number_of(a.at(2)),
                  number_of(a.at(3)),
                  number_of(a.at(4)),
                  integer_of<std::uint32_t>(a.at(5)),
                  number_of(a.at(6))};
    if (j.contains("outcome_y")) {
      st.outcome.final_bridge_position_m = number_of(j.at("outcome_y").at(0));
      st.outcome.max_bridge_speed_mps = number_of(j.at("outcome_y").at(1));
    }
  }
  return out;
}

}  // namespace

Expected<std::string> encode_accept(const JobRequest& request, std::int64_t submitted_ns) {
  return dump({{"e", "accept"}, {"request", request_json(request)}, {"submitted_ns", submitted_ns}});
}

Expected<std::string> encode_start(const std::string& job_id, std::int64_t started_ns) {
  return dump({{"e", "start"}, {"job_id", job_id}, {"started_ns", started_ns}});
}

Expected<std::string> encode_final(const JobRequest& request, const JobStatus& st) {
  json j = {{"e", "final"},
            {"request", request_json(request)},
            {"state", static_cast<int>(st.state)},
            {"reason_code", st.reason_code},
            {"reason_text", st.reason_text},
            {"submitted_ns", st.submitted_ns},
            {"started_ns", st.started_ns},
            {"finished_ns", st.finished_ns},
            {"start_m", number(st.start_position_m)},
            {"progress", number(st.progress)}};
  if (st.start_bridge_position_m != 0.0) j["start_y_m"] = number(st.start_bridge_position_m);
  if (request.is_order()) {
    j["step"] = static_cast<int>(st.step);
    j["load_on_hook"] = st.load_on_hook;
  }
  if (st.plan.valid) {
    const auto& p = st.plan;
    j["plan"] = json::array({number(p.duration_s), number(p.peak_swing_rad), number(p.cruise_speed_mps),
                 number(p.objective),  number(p.tf1_s),          number(p.tf2_s)});
  }
  if (st.outcome.valid) {
    const auto& o = st.outcome;
    j["outcome"] = json::array({number(o.final_position_m),   number(o.final_position_error_m), number(o.max_swing_rad),
                    number(o.residual_swing_rad), number(o.max_speed_mps),          o.telemetry_samples,
                    number(o.telemetry_gap_max_s)});
    if (o.final_bridge_position_m != 0.0 || o.max_bridge_speed_mps != 0.0) {
      j["outcome_y"] = json::array({number(o.final_bridge_position_m), number(o.max_bridge_speed_mps)});
    }
  }
  return dump(j);
}

Expected<std::string> encode_emergency_stop(const std::string& crane_id, std::int64_t ns, const std::string& by) {
  return dump({{"e", "estop"}, {"crane_id", crane_id}, {"ns", ns}, {"by", by}});
}

Expected<std::string> encode_reset(const std::string& crane_id, std::int64_t ns) {
  return dump({{"e", "reset"}, {"crane_id", crane_id}, {"ns", ns}});
}

Expected<StoreRecord> decode_record(std::string_view payload) {
  try {
    return decode(json::parse(payload.begin(), payload.end()));
  } catch (const json::exception& e) {  // parse_error, type_error (wrong type), out_of_range (missing)
    return Error{"bad_record", text::printable(e.what(), 200)};
  } catch (const std::invalid_argument& e) {  // a value out of its domain (number_of, id_of, state)
    return Error{"bad_record", text::printable(e.what(), 200)};
  }
}

}  // namespace crane::dispatch
