// Fuzzes the plant-configuration loader with arbitrary YAML text: it must return a config or a
// `file:line: key: reason` error, never crash, hang or accept a non-finite value.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "crane/config/plant_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto config = crane::config::parse_plant_config(text, "fuzz.yaml");
  if (config.ok()) {
    const auto& c = config.value();
    const double values[] = {c.simulator.crane.trolley_mass_kg, c.simulator.crane.payload_mass_kg,
                             c.simulator.step_s, c.controller.gains.kp_npm, c.controller.rate_hz,
                             c.planner.alpha, c.crane.limits.trolley_speed_max_mps};
    for (double v : values) {
      if (!std::isfinite(v) || !(v > 0.0)) std::abort();  // the loader let a bad value through
    }
  } else if (config.error().message.rfind("fuzz.yaml:", 0) != 0) {
    std::abort();  // every error names the file and line
  }
  return 0;
}
