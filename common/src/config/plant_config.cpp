#include "crane/config/plant_config.h"

#include "crane/util/interface_bounds.h"
#include "crane/util/text.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>
#include <sstream>

namespace crane::config {
namespace {

/// Thrown inside the loader only; parse_plant_config turns it into an Error.
struct ConfigError {
  std::string text;
};

// The largest plant the DDS contract can describe: the plausibility ranges the transport checks
// every sample against (positions, cable lengths, speeds, α; namespace crane::dds::bounds of
// services/dds_common). Written out here because common/ knows nothing of DDS.
constexpr double kMaxPositionM = 1e4, kMaxCableM = 1e4, kMaxSpeedMps = 1e3, kMaxAlpha = 1e6;

/// A YAML mapping whose keys are consumed one by one; whatever is left is an unknown key.
class Section {
 public:
  Section(const YAML::Node& node, std::string path, const std::string& source)
      : node_(node), path_(std::move(path)), source_(source) {
    if (node_ && !node_.IsMap()) fail(node_, path_, "must be a mapping of keys to values");
  }

  bool has(const char* key) const { return node_ && node_[key]; }

  /// A finite number within [lo, hi] (bounds inclusive unless `open_lo`).
  void number(const char* key, double& out, double lo, double hi, bool open_lo = false) {
    const YAML::Node value = take(key);
    if (!value) return;
    double v = 0.0;
    try {
      if (!value.IsScalar()) throw YAML::BadConversion(value.Mark());
      v = value.as<double>();
    } catch (const YAML::BadConversion&) {
      fail(value, name(key), "expected a number, got '" + scalar_text(value) + "'");
    }
    if (!std::isfinite(v)) fail(value, name(key), "must be a finite number, got " + text::number(v, 9));
    if (open_lo ? !(v > lo) : !(v >= lo)) {
      fail(value, name(key),
           std::string("must be ") + (open_lo ? "> " : "≥ ") + text::number(lo, 9) + ", got " +
               text::number(v, 9));
    }
    if (!(v <= hi))
      fail(value, name(key), "must be ≤ " + text::number(hi, 9) + ", got " + text::number(v, 9));
    out = v;
  }
  void positive(const char* key, double& out, double hi = std::numeric_limits<double>::max()) {
    number(key, out, 0.0, hi, true);
  }
  void optional_positive(const char* key, std::optional<double>& out) {
    if (!has(key)) return;
    double v = 0.0;
    positive(key, v);
    out = v;
  }
  /// A number within [lo, hi] as number(), when the key is given.
  void optional_number(const char* key, std::optional<double>& out, double lo, double hi,
                       bool open_lo = false) {
    if (!has(key)) return;
    double v = 0.0;
    number(key, v, lo, hi, open_lo);
    out = v;
  }
  /// Fails unless `key` is given; the message stands at the section's own key (a list entry has
  /// none: at the entry).
  void need(const char* key, const std::string& reason) const {
    if (!has(key)) fail(own_key_ && !own_key_.IsNull() ? own_key_ : node_, name(key), reason);
  }
  void integer(const char* key, long long& out, long long lo, long long hi) {
    const YAML::Node value = take(key);
    if (!value) return;
    long long v = 0;
    try {
      if (!value.IsScalar()) throw YAML::BadConversion(value.Mark());
      v = value.as<long long>();
    } catch (const YAML::BadConversion&) {
      fail(value, name(key), "expected an integer, got '" + scalar_text(value) + "'");
    }
    if (v < lo || v > hi) {
      fail(value, name(key), "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                 "], got " + std::to_string(v));
    }
    out = v;
  }
  template <typename Int>
  void integer(const char* key, Int& out, long long lo, long long hi) {
    long long v = out;
    integer(key, v, lo, hi);
    out = static_cast<Int>(v);
  }
  void boolean(const char* key, bool& out) {
    const YAML::Node value = take(key);
    if (!value) return;
    try {
      if (!value.IsScalar()) throw YAML::BadConversion(value.Mark());
      out = value.as<bool>();
    } catch (const YAML::BadConversion&) {
      fail(value, name(key), "expected true or false, got '" + scalar_text(value) + "'");
    }
  }
  void text(const char* key, std::string& out, bool allow_empty = false) {
    const YAML::Node value = take(key);
    if (!value) return;
    if (!value.IsScalar()) fail(value, name(key), "expected a string");
    out = value.Scalar();
    if (!allow_empty && out.empty()) fail(value, name(key), "must not be empty");
  }
  /// A string that must be one of `allowed`.
  void choice(const char* key, std::string& out, std::initializer_list<const char*> allowed) {
    const YAML::Node value = take(key);
    if (!value) return;
    const std::string v = value.IsScalar() ? value.Scalar() : "<not a scalar>";
    std::string list;
    for (const char* a : allowed) {
      if (v == a) {
        out = v;
        return;
      }
      list += std::string(list.empty() ? "" : ", ") + a;
    }
    fail(value, name(key), "must be one of " + list + ", got '" + v + "'");
  }
  Section child(const char* key) {
    Section c(take(key), name(key), source_);
    if (node_) c.own_key_ = key_node(key);
    return c;
  }
  /// The entries of a sequence under `key` (empty when absent); fails if it is not a list.
  std::vector<Section> list(const char* key) {
    const YAML::Node value = take(key);
    std::vector<Section> out;
    if (!value) return out;
    if (!value.IsSequence() || value.size() == 0) fail(value, name(key), "must be a non-empty list");
    for (std::size_t i = 0; i < value.size(); ++i) {
      out.emplace_back(value[i], name(key) + "[" + std::to_string(i) + "]", source_);
    }
    return out;
  }
  /// A range `[min, max]` of two finite numbers within [-limit, limit], min < max.
  void range(const char* key, double& min_out, double& max_out, double limit) {
    const YAML::Node value = take(key);
    if (!value) return;
    if (!value.IsSequence() || value.size() != 2) fail(value, name(key), "expected [min, max], two numbers");
    double v[2] = {0.0, 0.0};
    for (std::size_t i = 0; i < 2; ++i) {
      try {
        if (!value[i].IsScalar()) throw YAML::BadConversion(value[i].Mark());
        v[i] = value[i].as<double>();
      } catch (const YAML::BadConversion&) {
        fail(value[i], name(key), "expected a number, got '" + scalar_text(value[i]) + "'");
      }
      if (!std::isfinite(v[i]))
        fail(value[i], name(key), "must be finite numbers, got " + text::number(v[i], 9));
      if (!(std::abs(v[i]) <= limit)) {
        fail(value[i], name(key),
             "must lie within ±" + text::number(limit, 9) + ", got " + text::number(v[i], 9));
      }
    }
    if (!(v[0] < v[1])) {
      fail(value, name(key),
           "min must be less than max, got [" + text::number(v[0], 9) + ", " + text::number(v[1], 9) + "]");
    }
    min_out = v[0];
    max_out = v[1];
  }
  /// Line of `key` (or of the section) for messages about the section as a whole.
  void fail_at(const char* key, const std::string& reason) const { fail(key_node(key), name(key), reason); }
  /// Fails at the section itself (a list entry as a whole: "locations[2]: ...").
  [[noreturn]] void fail_here(const std::string& reason) const { fail(node_, path_, reason); }

  /// Fails on the first key that no one asked for.
  void finish() const {
    if (!node_) return;
    for (const auto& entry : node_) {
      const std::string key = entry.first.Scalar();
      if (!taken_.count(key)) fail(entry.first, name(key.c_str()), "unknown key");
    }
  }

  /// A cross-field check: fails at `key` when `ok` is false.
  void require(bool ok, const char* key, const std::string& reason) const {
    if (ok) return;
    const YAML::Node at = node_ && node_[key] ? node_[key] : node_;
    fail(at, name(key), reason);
  }

 private:
  YAML::Node take(const char* key) {
    taken_.insert(key);
    if (!node_) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node value = node_[key];
    if (value && value.IsNull()) fail(key_node(key), name(key), "has no value");
    return value;
  }
  YAML::Node key_node(const char* key) const {
    for (const auto& entry : node_) {
      if (entry.first.Scalar() == key) return entry.first;
    }
    return node_;
  }
  std::string name(const char* key) const { return path_.empty() ? key : path_ + "." + key; }
  static std::string scalar_text(const YAML::Node& n) { return n.IsScalar() ? n.Scalar() : "<not a scalar>"; }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& key, const std::string& reason) const {
    const int line = at ? at.Mark().line + 1 : 0;
    throw ConfigError{source_ + ":" + std::to_string(std::max(line, 1)) + ": " + key + ": " + reason};
  }

  YAML::Node node_;
  YAML::Node own_key_;  // the key this section stands under (child()), for need()
  std::string path_;
  const std::string& source_;
  std::set<std::string> taken_;
};

/// crane.bridge: the runway, what moves along it and its friction law (BridgeConfig).
void read_bridge(Section s, BridgeConfig& b) {
  auto& r = b.runway;
  const std::string needed =
      "missing: a bridge has no default runway (give runway_min_m, runway_max_m and speed_max_mps)";
  for (const char* key : {"runway_min_m", "runway_max_m", "speed_max_mps"}) s.need(key, needed);
  s.number("runway_min_m", r.runway_min_m, -kMaxPositionM, kMaxPositionM);
  s.number("runway_max_m", r.runway_max_m, -kMaxPositionM, kMaxPositionM);
  s.positive("speed_max_mps", r.bridge_speed_max_mps, kMaxSpeedMps);
  sim::BridgeParams& p = b.simulator;
  s.positive("mass_kg", p.mass_kg);
  s.number("friction_static_n", p.friction_static_n, 0.0, 1e9);
  s.positive("friction_epsilon_mps", p.friction_epsilon_mps);
  s.number("friction_kr_ns2pm2", p.friction_kr_ns2pm2, -1e9, 1e9);
  s.require(r.runway_min_m < r.runway_max_m, "runway_max_m",
            "must be greater than runway_min_m (" + text::number(r.runway_min_m, 9) + "), got " +
                text::number(r.runway_max_m, 9));
  // Left out: 0, or the runway's end nearest to it.
  b.park_position_m = std::clamp(0.0, r.runway_min_m, r.runway_max_m);
  s.number("park_position_m", b.park_position_m, -kMaxPositionM, kMaxPositionM);
  s.require(b.park_position_m >= r.runway_min_m && b.park_position_m <= r.runway_max_m, "park_position_m",
            "must lie on the runway [" + text::number(r.runway_min_m, 9) + ", " +
                text::number(r.runway_max_m, 9) + "], got " + text::number(b.park_position_m, 9));
  s.positive("emergency_decel_mps2", b.emergency_decel_mps2, 100.0);
  s.number("end_stop_overtravel_m", b.end_stop_overtravel_m, 0.0, 10.0, true);
  s.finish();
  b.model = b.simulator;
}

/// The bridge_* keys of simulator: (the truth) or model: (the controller's belief): each
/// overrides that value of every bridge of the plant.
struct BridgeOverrides {
  std::optional<double> mass_kg, friction_static_n, friction_epsilon_mps, friction_kr_ns2pm2;
  void apply(sim::BridgeParams& b) const {
    if (mass_kg) b.mass_kg = *mass_kg;
    if (friction_static_n) b.friction_static_n = *friction_static_n;
    if (friction_epsilon_mps) b.friction_epsilon_mps = *friction_epsilon_mps;
    if (friction_kr_ns2pm2) b.friction_kr_ns2pm2 = *friction_kr_ns2pm2;
  }
};

void read_bridge_overrides(Section& s, BridgeOverrides& o, bool plant_has_bridge) {
  if (!plant_has_bridge) {
    for (const char* key : {"bridge_mass_kg", "bridge_friction_static_n", "bridge_friction_epsilon_mps",
                            "bridge_friction_kr_ns2pm2"}) {
      if (s.has(key)) s.fail_at(key, "no crane of this plant has a bridge (crane.bridge)");
    }
  }
  s.optional_positive("bridge_mass_kg", o.mass_kg);
  s.optional_number("bridge_friction_static_n", o.friction_static_n, 0.0, 1e9);
  s.optional_positive("bridge_friction_epsilon_mps", o.friction_epsilon_mps);
  s.optional_number("bridge_friction_kr_ns2pm2", o.friction_kr_ns2pm2, -1e9, 1e9);
}

/// crane.hook: the hook and its rigging (HookConfig).
void read_hook(Section s, HookConfig& h) {
  s.positive("mass_kg", h.mass_kg, 1e6);
  s.number("pendulum_offset_m", h.pendulum_offset_m, 0.0, kMaxCableM);
  s.number("height_m", h.height_m, 0.0, kMaxCableM);
  s.finish();
}

/// Reads one crane; returns its bridge's section (for the checks that need the simulator's and the
/// model's values), none without a bridge. `plant_has_floor`: the plant lists locations or
/// blocked regions, so the crane must say how high its hoist is.
std::optional<Section> read_crane(Section s, CraneConfig& c, bool plant_has_floor) {
  auto& l = c.limits;
  s.text("id", c.id);
  // A crane id travels as an IDL string<64> (crane/util/interface_bounds.h).
  s.require(text::is_clean_text(c.id, bounds::kIdBytes, false), "id",
            "must be at most " + std::to_string(bounds::kIdBytes) +
                " bytes of UTF-8 without control characters (a DDS crane id), got '" +
                text::printable(c.id, 80) + "'");
  // Within the ranges the DDS contract carries (kMaxPositionM and the others above): a plant
  // beyond them could not be served over the bus.
  s.number("rail_min_m", l.rail_min_m, -kMaxPositionM, kMaxPositionM);
  s.number("rail_max_m", l.rail_max_m, -kMaxPositionM, kMaxPositionM);
  s.number("cable_min_m", l.cable_min_m, 0.0, kMaxCableM);
  s.positive("cable_max_m", l.cable_max_m, kMaxCableM);
  s.positive("trolley_speed_max_mps", l.trolley_speed_max_mps, kMaxSpeedMps);
  s.positive("hoist_speed_max_mps", l.hoist_speed_max_mps, kMaxSpeedMps);
  s.number("swing_limit_rad", l.swing_limit_rad, 0.0, std::numbers::pi / 2.0 - 1e-6, true);
  s.number("park_position_m", c.park_position_m, -kMaxPositionM, kMaxPositionM);
  s.positive("park_cable_m", c.park_cable_m);
  s.positive("emergency_decel_mps2", c.emergency_decel_mps2, 100.0);
  s.number("end_stop_overtravel_m", c.end_stop_overtravel_m, 0.0, 10.0, true);
  s.positive("payload_max_kg", c.payload_max_kg, 1e6);
  s.require(l.rail_min_m < l.rail_max_m, "rail_max_m",
            "must be greater than rail_min_m (" + text::number(l.rail_min_m, 9) + "), got " +
                text::number(l.rail_max_m, 9));
  s.require(l.cable_min_m < l.cable_max_m, "cable_max_m",
            "must be greater than cable_min_m (" + text::number(l.cable_min_m, 9) + "), got " +
                text::number(l.cable_max_m, 9));
  s.require(c.park_position_m >= l.rail_min_m && c.park_position_m <= l.rail_max_m, "park_position_m",
            "must lie on the rail [" + text::number(l.rail_min_m, 9) + ", " + text::number(l.rail_max_m, 9) +
                "], got " + text::number(c.park_position_m, 9));
  s.require(c.park_cable_m >= l.cable_min_m && c.park_cable_m <= l.cable_max_m, "park_cable_m",
            "must lie in the cable range [" + text::number(l.cable_min_m, 9) + ", " +
                text::number(l.cable_max_m, 9) + "], got " + text::number(c.park_cable_m, 9));
  if (plant_has_floor) {
    s.need("hoist_height_m",
           "missing: a plant with locations or blocked_regions needs the height of each crane's hoist above "
           "the floor");
  }
  s.positive("hoist_height_m", c.hoist_height_m, kMaxPositionM);
  s.require(!std::isfinite(l.cable_max_m) || c.hoist_height_m > l.cable_max_m, "hoist_height_m",
            "must be greater than cable_max_m (" + text::number(l.cable_max_m, 9) +
                "): the longest cable would drive the hook into the floor, got " +
                text::number(c.hoist_height_m, 9));
  s.number("load_height_m", c.load_height_m, 0.0, kMaxCableM);
  read_hook(s.child("hook"), c.hook);
  std::optional<Section> bridge_section;
  if (s.has("bridge")) {
    bridge_section.emplace(s.child("bridge"));
    BridgeConfig bridge;
    read_bridge(*bridge_section, bridge);
    c.bridge = bridge;
  }
  s.finish();
  return bridge_section;
}

/// A location's or region's name: it travels in IDL strings and reason texts (string<64>).
void read_name(Section& s, std::string& out, const char* what) {
  s.need("name", std::string("missing: every ") + what + " has a name");
  s.text("name", out);
  s.require(text::is_clean_text(out, bounds::kIdBytes, false), "name",
            "must be at most " + std::to_string(bounds::kIdBytes) +
                " bytes of UTF-8 without control characters, got '" + text::printable(out, 80) + "'");
}

/// locations: entries {name, x_m, y_m (default 0), cable_m}, names unique.
/// Returns the entries' sections, for check_floor.
std::vector<Section> read_locations(Section& top, std::vector<Location>& out) {
  std::vector<Section> entries = top.list("locations");
  for (Section& entry : entries) {
    Location l;
    read_name(entry, l.name, "location");
    for (const auto& other : out) {
      entry.require(other.name != l.name, "name", "location '" + l.name + "' is named twice");
    }
    for (const char* key : {"x_m", "cable_m"}) entry.need(key, "missing: a location has x_m and cable_m");
    entry.number("x_m", l.x_m, -kMaxPositionM, kMaxPositionM);
    entry.number("y_m", l.y_m, -kMaxPositionM, kMaxPositionM);
    entry.positive("cable_m", l.cable_m, kMaxCableM);
    entry.finish();
    out.push_back(l);
  }
  return entries;
}

/// blocked_regions: entries {name, x_m: [min, max], y_m: [min, max], top_m}, names unique. A
/// region without y_m spans ±kAcrossRunwayM (a wall across the whole runway).
void read_regions(Section& top, std::vector<plan::BlockedRegion>& out) {
  for (Section entry : top.list("blocked_regions")) {
    plan::BlockedRegion r;
    read_name(entry, r.name, "blocked region");
    for (const auto& other : out) {
      entry.require(other.name != r.name, "name", "blocked region '" + r.name + "' is named twice");
    }
    for (const char* key : {"x_m", "top_m"}) entry.need(key, "missing: a blocked region has x_m and top_m");
    entry.range("x_m", r.x_min_m, r.x_max_m, kMaxPositionM);
    r.y_min_m = -kAcrossRunwayM;
    r.y_max_m = kAcrossRunwayM;
    entry.range("y_m", r.y_min_m, r.y_max_m, kMaxPositionM);
    entry.positive("top_m", r.top_m, kMaxPositionM);
    entry.finish();
    out.push_back(r);
  }
}

/// "[0, 1] m"
std::string range_text(double lo, double hi) {
  return "[" + text::number(lo, 9) + ", " + text::number(hi, 9) + "] m";
}

bool within(const Location& l, const plan::BlockedRegion& r) {
  return l.x_m >= r.x_min_m && l.x_m <= r.x_max_m && l.y_m >= r.y_min_m && l.y_m <= r.y_max_m;
}

/// Every location is served by some crane and stands clear of every region; a failure stands at
/// the location's entry (`locations[i]`).
void check_floor(const std::vector<Section>& entries, const PlantConfig& config) {
  const FloorConfig& floor = config.floor;
  for (std::size_t i = 0; i < floor.locations.size(); ++i) {
    const Location& l = floor.locations[i];
    std::string why;
    bool reached = false;
    for (const auto& crane : config.cranes) {
      const auto reason = unreachable(l, crane);
      if (!reason) {
        reached = true;
        break;
      }
      why += (why.empty() ? "" : "; ") + crane.id + ": " + *reason;
    }
    if (!reached) entries[i].fail_here("no crane reaches location '" + l.name + "' (" + why + ")");
    for (const auto& r : floor.regions) {
      if (!within(l, r)) continue;
      entries[i].fail_here("location '" + l.name + "' (x " + text::number(l.x_m, 9) + " m, y " +
                           text::number(l.y_m, 9) + " m) lies within blocked region '" + r.name + "' (x " +
                           range_text(r.x_min_m, r.x_max_m) + ", y " + range_text(r.y_min_m, r.y_max_m) +
                           "): a load would be set down on it");
    }
  }
}

void read_orders(Section s, OrdersConfig& o) {
  std::string handling = to_string(o.load_handling);
  s.choice("load_handling", handling, {"confirm", "dwell"});
  o.load_handling = handling == "dwell" ? LoadHandling::kDwell : LoadHandling::kConfirm;
  s.positive("dwell_s", o.dwell_s, 86400.0);
  s.positive("confirm_timeout_s", o.confirm_timeout_s, 7.0 * 86400.0);
  s.finish();
}

void read_simulator(Section s, SimulatorConfig& c, BridgeOverrides& bridge, bool plant_has_bridge) {
  s.positive("trolley_mass_kg", c.crane.trolley_mass_kg);
  s.positive("payload_mass_kg", c.crane.payload_mass_kg);
  s.number("friction_static_n", c.crane.friction_static_n, 0.0, 1e9);
  s.positive("friction_epsilon_mps", c.crane.friction_epsilon_mps);
  s.number("friction_kr_ns2pm2", c.crane.friction_kr_ns2pm2, -1e9, 1e9);
  s.positive("gravity_mps2", c.crane.gravity_mps2, 100.0);
  s.number("pendulum_offset_m", c.crane.pendulum_offset_m, 0.0, kMaxCableM);
  s.positive("step_s", c.step_s, 0.01);
  s.positive("telemetry_rate_hz", c.telemetry_rate_hz, 10000.0);
  s.positive("command_timeout_s", c.command_timeout_s, 60.0);
  s.positive("monitor_rate_hz", c.monitor_rate_hz, 10000.0);
  s.require(c.monitor_rate_hz <= c.telemetry_rate_hz, "monitor_rate_hz",
            "must not exceed telemetry_rate_hz (" + text::number(c.telemetry_rate_hz, 9) + "), got " +
                text::number(c.monitor_rate_hz, 9));
  read_bridge_overrides(s, bridge, plant_has_bridge);
  s.finish();
}

void read_model(Section s, sim::CraneParams& m, BridgeOverrides& bridge, bool plant_has_bridge) {
  s.positive("trolley_mass_kg", m.trolley_mass_kg);
  s.positive("payload_mass_kg", m.payload_mass_kg);
  s.number("friction_static_n", m.friction_static_n, 0.0, 1e9);
  s.positive("friction_epsilon_mps", m.friction_epsilon_mps);
  s.number("friction_kr_ns2pm2", m.friction_kr_ns2pm2, -1e9, 1e9);
  s.number("pendulum_offset_m", m.pendulum_offset_m, 0.0, kMaxCableM);
  read_bridge_overrides(s, bridge, plant_has_bridge);
  s.finish();
}

/// What the plant file says about one crane's bridge, for settle_bridge.
struct BridgeSource {
  const Section& bridge;     // crane.bridge
  const Section& simulator;  // simulator: (bridge_* overrides: the truth)
  const Section& model;      // model: (bridge_* overrides: the belief)
};

/// A bridge's truth: its own values overridden by simulator.bridge_*; its belief: the truth
/// overridden by model.bridge_*. What moves along the runway carries the trolley, so it weighs at
/// least the trolley, in the truth and in the belief; a failure stands at the key that set the mass.
void settle_bridge(BridgeConfig& b, const BridgeSource& from, const BridgeOverrides& truth,
                   const BridgeOverrides& belief, const sim::CraneParams& true_crane,
                   const sim::CraneParams& believed_crane) {
  truth.apply(b.simulator);
  b.model = b.simulator;
  belief.apply(b.model);
  const auto check = [](const Section& at, const char* key, double bridge_kg, const char* trolley_key,
                        double trolley_kg) {
    at.require(bridge_kg >= trolley_kg, key,
               "must be at least " + std::string(trolley_key) + " (" + text::number(trolley_kg, 9) +
                   "): what moves along the runway is the bridge and the trolley, got " +
                   text::number(bridge_kg, 9));
  };
  const Section& true_at = truth.mass_kg ? from.simulator : from.bridge;
  const char* true_key = truth.mass_kg ? "bridge_mass_kg" : "mass_kg";
  check(true_at, true_key, b.simulator.mass_kg, "simulator.trolley_mass_kg", true_crane.trolley_mass_kg);
  check(belief.mass_kg ? from.model : true_at, belief.mass_kg ? "bridge_mass_kg" : true_key, b.model.mass_kg,
        "model.trolley_mass_kg", believed_crane.trolley_mass_kg);
}

void read_controller(Section s, ControllerConfig& c) {
  s.positive("kp_npm", c.gains.kp_npm);
  s.number("kd_nspm", c.gains.kd_nspm, 0.0, 1e12);
  std::string mode = control::to_string(c.mode);
  s.choice("mode", mode, {"pd", "pd-ff", "pd-ff-swing"});
  control::parse_control_mode(mode, c.mode);
  s.positive("swing_damping_ratio", c.swing.damping_ratio, 5.0);
  s.positive("swing_return_radps", c.swing.return_radps, 100.0);
  s.positive("swing_max_accel_mps2", c.swing.max_accel_mps2, 100.0);
  s.positive("swing_max_offset_m", c.swing.max_offset_m, 100.0);
  s.positive("rate_hz", c.rate_hz, 10000.0);
  s.number("settle_s", c.settle_s, 0.0, 3600.0);
  s.positive("telemetry_timeout_s", c.telemetry_timeout_s, 60.0);
  s.positive("supervision_timeout_s", c.supervision_timeout_s, 3600.0);
  std::string policy = c.on_supervision_loss == SupervisionLossPolicy::kFinishMove ? "finish" : "stop";
  s.choice("on_supervision_loss", policy, {"finish", "stop"});
  c.on_supervision_loss = policy == "finish" ? SupervisionLossPolicy::kFinishMove : SupervisionLossPolicy::kSwingFreeStop;
  s.finish();
}

void read_dispatcher(Section s, DispatcherConfig& d) {
  if (s.has("journal_file")) {
    s.fail_at("journal_file", "replaced by dispatcher.job_store (an SQLite file; see the README, \"Operating it\")");
  }
  s.text("job_store", d.job_store);
  if (d.job_store == "none") d.job_store.clear();
  s.positive("retention_days", d.retention_days, 36500.0);
  s.integer("queue_limit", d.queue_limit, 1, 1000000);
  s.positive("component_timeout_s", d.component_timeout_s, 3600.0);
  s.positive("position_tolerance_m", d.position_tolerance_m, 1e6);
  s.positive("rest_speed_mps", d.rest_speed_mps, 1e6);
  s.positive("rest_swing_rad", d.rest_swing_rad, 1.5);
  s.number("limit_slack_m", d.limit_slack_m, 0.0, 1e6);
  s.positive("max_move_s", d.max_move_s, 86400.0);
  s.finish();
}

void read_planner(Section s, plan::PlannerSettings& p, plan::RouteSettings& route) {
  s.positive("alpha_max", p.alpha_max, kMaxAlpha);
  s.positive("alpha", p.alpha, kMaxAlpha);
  s.require(p.alpha <= p.alpha_max, "alpha",
            "must not exceed planner.alpha_max (" + text::number(p.alpha_max, 9) + "), got " +
                text::number(p.alpha, 9));
  std::string method = p.method == plan::PlannerMethod::kPso ? "pso" : "boundary";
  s.choice("method", method, {"boundary", "pso"});
  p.method = method == "pso" ? plan::PlannerMethod::kPso : plan::PlannerMethod::kBoundary;
  s.boolean("finish", p.finish);
  s.boolean("blend_corners", route.blend_corners);
  s.integer("workers", p.workers, 0, 64);
  s.optional_positive("tf1_min_s", p.tf1_min_s);
  s.optional_positive("tf1_max_s", p.tf1_max_s);
  s.optional_positive("k0_max", p.k0_max);
  if (p.tf1_min_s && p.tf1_max_s) {
    s.require(*p.tf1_min_s < *p.tf1_max_s, "tf1_max_s",
              "must be greater than tf1_min_s (" + text::number(*p.tf1_min_s, 9) + "), got " +
                  text::number(*p.tf1_max_s, 9));
  }
  Section pso = s.child("pso");
  pso.integer("swarm_size", p.pso.swarm_size, 1, 10000);
  pso.integer("iterations", p.pso.iterations, 0, 100000);
  pso.number("inertia_w", p.pso.inertia_w, 0.0, 2.0);
  pso.number("c1", p.pso.c1, 0.0, 10.0);
  pso.number("c2", p.pso.c2, 0.0, 10.0);
  pso.integer("seed", p.pso.seed, 0, std::numeric_limits<long long>::max());
  pso.integer("max_redraws", p.pso.max_redraws, 1, 100000);
  pso.finish();
  s.finish();
}

void read_dds(Section s, DdsConfig& d) {
  s.integer("domain_id", d.domain_id, 0, 232);
  s.text("profile_file", d.profile_file, true);
  s.choice("security", d.security, {"auto", "on", "off"});
  s.text("security_dir", d.security_dir, true);
  s.require(d.security != "on" || !d.security_dir.empty(), "security",
            "'on' needs dds.security_dir (the directory deploy/security/make-plant-certs.sh filled)");
  s.finish();
}

}  // namespace

PlantConfig default_config() {
  PlantConfig c;
  c.source = "<built-in>";
  c.crane.id = "lab-crane";
  c.crane.limits = plan::CraneLimits{};
  c.crane.limits.trolley_speed_max_mps = 0.3;
  c.crane.limits.hoist_speed_max_mps = 2.0;
  c.controller.gains = {700.0, 200.0};
  c.planner.alpha = 5.0;
  c.model = c.simulator.crane;
  c.cranes = {c.crane};
  c.hosted = {c.crane};
  return c;
}

Expected<PlantConfig> parse_plant_config(const std::string& yaml_text, const std::string& source) {
  PlantConfig config = default_config();
  config.source = source;
  // dispatcher.job_store absent: the documented default, next to the plant file.
  config.dispatcher.job_store = std::filesystem::path(source).stem().string() + ".jobs.sqlite";
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    if (!root || root.IsNull()) return config;
    Section top(root, "", source);
    const bool single = top.has("crane"), several = top.has("cranes");
    if (single && several) top.fail_at("cranes", "give either crane (one) or cranes (a list), not both");
    const bool plant_has_floor = top.has("locations") || top.has("blocked_regions");
    std::vector<std::optional<Section>> bridge_sections;  // one per crane
    if (several) {
      config.cranes.clear();
      for (Section entry : top.list("cranes")) {
        CraneConfig c = default_config().crane;
        bridge_sections.push_back(read_crane(entry, c, plant_has_floor));
        for (const auto& other : config.cranes) {
          entry.require(other.id != c.id, "id", "crane id '" + c.id + "' is used twice");
        }
        config.cranes.push_back(c);
      }
    } else {
      bridge_sections.push_back(read_crane(top.child("crane"), config.crane, plant_has_floor));
      config.cranes = {config.crane};
    }
    const bool plant_has_bridge = std::any_of(config.cranes.begin(), config.cranes.end(),
                                              [](const CraneConfig& c) { return c.bridge.has_value(); });
    BridgeOverrides true_bridge, believed_bridge;
    const Section simulator = top.child("simulator");
    read_simulator(simulator, config.simulator, true_bridge, plant_has_bridge);
    config.model = config.simulator.crane;
    const Section model = top.child("model");
    read_model(model, config.model, believed_bridge, plant_has_bridge);
    for (std::size_t i = 0; i < config.cranes.size(); ++i) {
      if (!config.cranes[i].bridge) continue;
      settle_bridge(*config.cranes[i].bridge, BridgeSource{*bridge_sections[i], simulator, model}, true_bridge,
                    believed_bridge, config.simulator.crane, config.model);
    }
    config.crane = config.cranes.front();
    read_controller(top.child("controller"), config.controller);
    read_planner(top.child("planner"), config.planner, config.route);
    read_dispatcher(top.child("dispatcher"), config.dispatcher);
    read_dds(top.child("dds"), config.dds);
    top.number("clearance_m", config.floor.clearance_m, 0.0, kMaxPositionM);
    const std::vector<Section> locations = read_locations(top, config.floor.locations);
    read_regions(top, config.floor.regions);
    check_floor(locations, config);
    read_orders(top.child("orders"), config.orders);
    top.finish();
  } catch (const ConfigError& e) {
    return Error{"config", e.text};
  } catch (const YAML::Exception& e) {
    return Error{"config", source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg};
  }
  for (auto& c : config.cranes) c.limits.gravity_mps2 = config.simulator.crane.gravity_mps2;
  config.crane.limits.gravity_mps2 = config.simulator.crane.gravity_mps2;
  config.hosted = {config.crane};
  return config;
}

const Location* FloorConfig::find(const std::string& name) const {
  for (const auto& l : locations) {
    if (l.name == name) return &l;
  }
  return nullptr;
}

const char* to_string(LoadHandling handling) {
  return handling == LoadHandling::kDwell ? "dwell" : "confirm";
}

plan::Floor floor_of(const PlantConfig& config, const CraneConfig& crane) {
  plan::Floor floor;
  floor.hoist_height_m = crane.hoist_height_m;
  floor.clearance_m = config.floor.clearance_m;
  floor.regions = config.floor.regions;
  return floor;
}

std::optional<std::string> unreachable(const Location& location, const CraneConfig& crane) {
  const auto m = [](double v) { return text::number(v, 9) + " m"; };
  const plan::CraneLimits& l = crane.limits;
  if (location.x_m < l.rail_min_m || location.x_m > l.rail_max_m) {
    return "x " + m(location.x_m) + " is beyond the rail " + range_text(l.rail_min_m, l.rail_max_m);
  }
  if (!crane.bridge && location.y_m != 0.0) return "y " + m(location.y_m) + " on a crane without a bridge";
  if (crane.bridge) {
    const plan::RunwayLimits& r = crane.bridge->runway;
    if (location.y_m < r.runway_min_m || location.y_m > r.runway_max_m) {
      return "y " + m(location.y_m) + " is beyond the runway " + range_text(r.runway_min_m, r.runway_max_m);
    }
  }
  if (location.cable_m < l.cable_min_m) {
    return "cable " + m(location.cable_m) + " is shorter than the crane's shortest " + m(l.cable_min_m);
  }
  if (location.cable_m > l.cable_max_m) {
    return "cable " + m(location.cable_m) + " is longer than the crane's longest " + m(l.cable_max_m);
  }
  // Lowered empty to the pick, the hook itself must stay above the floor.
  const double hook_bottom_m = crane.hoist_height_m - location.cable_m - crane.hook.height_m;
  if (hook_bottom_m < 0.0) {
    return "cable " + m(location.cable_m) + " lowers the empty hook " + m(-hook_bottom_m) +
           " below the floor (hoist " + m(crane.hoist_height_m) + ", hook height " + m(crane.hook.height_m) +
           ")";
  }
  return std::nullopt;
}

std::vector<const CraneConfig*> cranes_reaching(const PlantConfig& config, const Location& location) {
  std::vector<const CraneConfig*> out;
  for (const auto& c : config.cranes) {
    if (!unreachable(location, c)) out.push_back(&c);
  }
  return out;
}

const CraneConfig* PlantConfig::find_crane(const std::string& id) const {
  for (const auto& c : cranes) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

Expected<PlantConfig> select_crane(PlantConfig config, const std::string& id) {
  const CraneConfig* c = config.find_crane(id);
  if (!c) {
    std::string known;
    for (const auto& k : config.cranes) known += (known.empty() ? "" : ", ") + k.id;
    return Error{"unknown_crane", config.source + ": no crane '" + id + "' (cranes: " + known + ")"};
  }
  config.crane = *c;
  config.hosted = {*c};
  return config;
}

std::string quoted_ids(const std::vector<CraneConfig>& cranes) {
  std::string out;
  for (const auto& c : cranes) out += (out.empty() ? "'" : ", '") + c.id + "'";
  return out;
}

Expected<PlantConfig> select_cranes(PlantConfig config, const std::string& ids) {
  std::vector<CraneConfig> hosted;
  if (ids == "all") {
    hosted = config.cranes;
  } else {
    std::size_t begin = 0;
    while (true) {
      const std::size_t end = std::min(ids.find(',', begin), ids.size());
      const std::string id = ids.substr(begin, end - begin);
      if (id.empty()) {
        return Error{"bad_crane_list", "'" + ids + "': an empty crane id (give ID,ID,... or all)"};
      }
      auto selected = select_crane(config, id);
      if (!selected) return selected.error();
      for (const auto& h : hosted) {
        if (h.id == id) return Error{"bad_crane_list", "'" + ids + "': crane '" + id + "' given twice"};
      }
      hosted.push_back(selected->crane);
      if (end == ids.size()) break;
      begin = end + 1;
    }
  }
  config.crane = hosted.front();
  config.hosted = std::move(hosted);
  return config;
}

int SimulatorConfig::monitor_every() const {
  return std::max(1, static_cast<int>(std::lround(telemetry_rate_hz / monitor_rate_hz)));
}

control::ControllerCoreSettings controller_core_settings(const PlantConfig& config) {
  control::ControllerCoreSettings s;
  s.pd.gains = config.controller.gains;
  s.pd.mode = config.controller.mode;
  s.pd.swing.damping_ratio = config.controller.swing.damping_ratio;
  s.pd.swing.return_radps = config.controller.swing.return_radps;
  s.pd.swing.max_accel_mps2 = config.controller.swing.max_accel_mps2;
  s.pd.swing.max_offset_m = config.controller.swing.max_offset_m;
  s.pd.model = config.model;
  s.limits = config.crane.limits;
  s.rate_hz = config.controller.rate_hz;
  s.settle_s = config.controller.settle_s;
  s.telemetry_timeout_s = config.controller.telemetry_timeout_s;
  s.supervision_timeout_s = config.controller.supervision_timeout_s;
  s.finish_on_supervision_loss = config.controller.on_supervision_loss == SupervisionLossPolicy::kFinishMove;
  s.emergency_decel_mps2 = config.crane.emergency_decel_mps2;
  s.payload_max_kg = config.crane.payload_max_kg;
  if (const auto& bridge = config.crane.bridge) {
    s.bridge = control::BridgeAxisSettings{bridge->runway, bridge->model, bridge->emergency_decel_mps2};
  }
  return s;
}

sim::CraneParams true_crane(const PlantConfig& config, const ModelError& error) {
  sim::CraneParams crane = config.simulator.crane;
  const sim::CraneParams& model = config.model;
  if (error.payload_scale) crane.payload_mass_kg = model.payload_mass_kg * *error.payload_scale;
  if (error.cable_scale) {
    crane.pendulum_offset_m = model.pendulum_offset_m;
    crane.pendulum_scale = *error.cable_scale;
  }
  if (error.friction_scale) {
    crane.friction_static_n = model.friction_static_n * *error.friction_scale;
    crane.friction_kr_ns2pm2 = model.friction_kr_ns2pm2 * *error.friction_scale;
    crane.friction_epsilon_mps = model.friction_epsilon_mps;
  }
  return crane;
}

std::optional<sim::BridgeParams> true_bridge(const CraneConfig& crane, const ModelError& error) {
  if (!crane.bridge) return std::nullopt;
  sim::BridgeParams bridge = crane.bridge->simulator;
  const sim::BridgeParams& model = crane.bridge->model;
  if (error.friction_scale) {
    bridge.friction_static_n = model.friction_static_n * *error.friction_scale;
    bridge.friction_kr_ns2pm2 = model.friction_kr_ns2pm2 * *error.friction_scale;
    bridge.friction_epsilon_mps = model.friction_epsilon_mps;
  }
  return bridge;
}

Expected<PlantConfig> load_plant_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{"config", path + ":0: cannot open file"};
  std::stringstream buffer;
  buffer << in.rdbuf();
  auto config = parse_plant_config(buffer.str(), path);
  if (config.ok()) {
    // Paths in the file are relative to the file.
    auto& store = config.value().dispatcher.job_store;
    if (!store.empty() && std::filesystem::path(store).is_relative()) {
      store = (std::filesystem::path(path).parent_path() / store).lexically_normal().string();
    }
  }
  return config;
}

}  // namespace crane::config
