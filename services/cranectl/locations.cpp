#include "locations.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/util/exit_code.h"
#include "crane/util/text.h"

namespace cranectl {
namespace {

using crane::config::CraneConfig;
using crane::config::Location;
using crane::config::PlantConfig;
using nlohmann::json;

struct LocationsOptions {
  std::string config_file;
  bool json = false;
};

/// A value for JSON: a finite number, or null for "none" (an infinite limit or height).
json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json range_json(double lo, double hi) { return json::array({finite_or_null(lo), finite_or_null(hi)}); }

/// The hook's height above the floor when it hangs at the location's cable from `crane`'s hoist.
double hook_height_m(const Location& l, const CraneConfig& crane) { return crane.hoist_height_m - l.cable_m; }

/// The hook height every crane in `reaching` gives at `l`, when they all agree (one hoist height).
std::optional<double> common_hook_height_m(const Location& l,
                                           const std::vector<const CraneConfig*>& reaching) {
  if (reaching.empty()) return std::nullopt;
  const double h = hook_height_m(l, *reaching.front());
  for (const CraneConfig* c : reaching) {
    if (hook_height_m(l, *c) != h) return std::nullopt;
  }
  return h;
}

json to_json(const PlantConfig& plant) {
  json cranes = json::array();
  for (const auto& c : plant.cranes) {
    cranes.push_back(
        {{"crane_id", c.id},
         {"hoist_height_m", finite_or_null(c.hoist_height_m)},
         {"load_height_m", c.load_height_m},
         {"hook",
          {{"mass_kg", c.hook.mass_kg},
           {"pendulum_offset_m", c.hook.pendulum_offset_m},
           {"height_m", c.hook.height_m}}},
         {"rail_m", range_json(c.limits.rail_min_m, c.limits.rail_max_m)},
         {"runway_m", c.bridge ? range_json(c.bridge->runway.runway_min_m, c.bridge->runway.runway_max_m)
                               : json(nullptr)},
         {"cable_m", range_json(c.limits.cable_min_m, c.limits.cable_max_m)}});
  }
  json locations = json::array();
  for (const auto& l : plant.floor.locations) {
    const auto reaching = crane::config::cranes_reaching(plant, l);
    json by = json::array(), not_by = json::array();
    for (const CraneConfig* c : reaching) {
      by.push_back({{"crane_id", c->id}, {"hook_height_m", finite_or_null(hook_height_m(l, *c))}});
    }
    for (const auto& c : plant.cranes) {
      if (auto why = crane::config::unreachable(l, c))
        not_by.push_back({{"crane_id", c.id}, {"reason", *why}});
    }
    json j{{"name", l.name},       {"x_m", l.x_m}, {"y_m", l.y_m},
           {"cable_m", l.cable_m}, {"cranes", by}, {"unreachable", not_by}};
    // One hoist height for every crane that reaches it (the usual hall): the hook height there.
    if (const auto h = common_hook_height_m(l, reaching)) j["hook_height_m"] = finite_or_null(*h);
    locations.push_back(j);
  }
  json regions = json::array();
  for (const auto& r : plant.floor.regions) {
    regions.push_back({{"name", r.name},
                       {"x_m", range_json(r.x_min_m, r.x_max_m)},
                       {"y_m", range_json(r.y_min_m, r.y_max_m)},
                       {"top_m", r.top_m}});
  }
  return json{{"plant", plant.source},
              {"clearance_m", plant.floor.clearance_m},
              {"cranes", cranes},
              {"locations", locations},
              {"blocked_regions", regions}};
}

std::string fixed(double v) { return crane::text::number(v, 3, crane::text::Notation::kFixed); }

void print_table(const PlantConfig& plant) {
  const auto& floor = plant.floor;
  std::printf("plant %s: %zu location%s, %zu blocked region%s, clearance %s m\n", plant.source.c_str(),
              floor.locations.size(), floor.locations.size() == 1 ? "" : "s", floor.regions.size(),
              floor.regions.size() == 1 ? "" : "s", fixed(floor.clearance_m).c_str());
  int width = 8;
  for (const auto& l : floor.locations) width = std::max(width, static_cast<int>(l.name.size()));
  for (const auto& r : floor.regions) width = std::max(width, static_cast<int>(r.name.size()));
  if (!floor.locations.empty()) {
    std::printf("\n%-*s  %8s  %8s  %8s  %8s  %s\n", width, "LOCATION", "X_M", "Y_M", "CABLE_M", "HOOK_M",
                "CRANES");
    for (const auto& l : floor.locations) {
      const auto reaching = crane::config::cranes_reaching(plant, l);
      const auto common = common_hook_height_m(l, reaching);
      std::string cranes;
      for (const CraneConfig* c : reaching) {
        cranes += (cranes.empty() ? "" : ", ") + c->id;
        // Cranes of different hoist heights: each its own hook height.
        if (!common) cranes += " (hook " + fixed(hook_height_m(l, *c)) + " m)";
      }
      std::printf("%-*s  %8s  %8s  %8s  %8s  %s\n", width, l.name.c_str(), fixed(l.x_m).c_str(),
                  fixed(l.y_m).c_str(), fixed(l.cable_m).c_str(),
                  common && std::isfinite(*common) ? fixed(*common).c_str() : "-", cranes.c_str());
      for (const auto& c : plant.cranes) {
        if (auto why = crane::config::unreachable(l, c)) {
          std::printf("%-*s  not %s: %s\n", width, "", c.id.c_str(), why->c_str());
        }
      }
    }
  }
  if (!floor.regions.empty()) {
    std::printf("\n%-*s  %18s  %18s  %8s\n", width, "REGION", "X_M", "Y_M", "TOP_M");
    for (const auto& r : floor.regions) {
      // A region without y_m in the plant file: across the whole runway.
      const bool across =
          r.y_min_m <= -crane::config::kAcrossRunwayM && r.y_max_m >= crane::config::kAcrossRunwayM;
      const std::string x = fixed(r.x_min_m) + ".." + fixed(r.x_max_m),
                        y = across ? "all" : fixed(r.y_min_m) + ".." + fixed(r.y_max_m);
      std::printf("%-*s  %18s  %18s  %8s\n", width, r.name.c_str(), x.c_str(), y.c_str(),
                  fixed(r.top_m).c_str());
    }
  }
}

int run_locations(const LocationsOptions& o) {
  auto plant = crane::config::load_plant_config(o.config_file);
  if (!plant) {
    if (o.json) {
      std::cout << json{{"error", {{"code", plant.error().code}, {"message", plant.error().message}}}}.dump(2)
                << std::endl;
    } else {
      std::cerr << "locations: " << plant.error().message << "\n";
    }
    return crane::kConfigError;
  }
  if (o.json) {
    std::cout << to_json(*plant).dump(2, ' ', false, json::error_handler_t::replace) << std::endl;
  } else {
    print_table(*plant);
  }
  return crane::kOk;
}

}  // namespace

std::function<int()> add_locations_command(CLI::App& app) {
  auto options = std::make_shared<LocationsOptions>();
  auto* cmd = app.add_subcommand(
      "locations", "List the plant's locations, which cranes reach them, and its blocked regions");
  cmd->add_option("--config", options->config_file, "Plant YAML file")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--json", options->json, "One JSON object instead of a table");
  return [cmd, options] { return *cmd ? run_locations(*options) : -1; };
}

}  // namespace cranectl
