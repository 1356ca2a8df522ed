#pragma once
// Small rules the dispatcher core's files share (not part of its interface).

#include <algorithm>
#include <cmath>
#include <string>

#include "crane/config/plant_config.h"
#include "crane/dispatch/types.h"
#include "crane/util/interface_bounds.h"
#include "crane/util/text.h"

namespace crane::dispatch::rules {

using bounds::kIdBytes;
using bounds::kTextBytes;

inline std::string num(double v) { return text::number(v); }

/// External text (from the bus or the job store) made printable; our own texts are valid UTF-8.
inline std::string safe(const std::string& s, std::size_t max_bytes = kTextBytes) {
  return text::is_clean_text(s, max_bytes) ? s : text::printable(s, max_bytes);
}

/// A requested number as a status echoes it: a status holds finite numbers only (a rejected
/// request's NaN target is published as 0).
inline double echo(double v) { return std::isfinite(v) ? v : 0.0; }

/// At rest: trolley and hoist still, and the swing amplitude (from angle and rate, with the
/// pendulum frequency sqrt(g / L)) small, so that a payload swinging through zero is not.
/// On a crane with a bridge the bridge is still too and the amplitude is that of both planes.
inline bool at_rest(const TelemetrySummary& t, double gravity_mps2, const config::DispatcherConfig& d) {
  const double omega = std::sqrt(gravity_mps2 / std::max(t.cable_length_m, 1e-3));
  const double amplitude_x = std::hypot(t.swing_rad, t.swing_rate_radps / omega);
  const double amplitude_y = std::hypot(t.swing_y_rad, t.swing_y_rate_radps / omega);
  const double amplitude = std::hypot(amplitude_x, amplitude_y);  // amplitude_x itself when θy = 0
  return std::abs(t.trolley_speed_mps) < d.rest_speed_mps && std::abs(t.bridge_speed_mps) < d.rest_speed_mps &&
         std::abs(t.cable_speed_mps) < d.rest_speed_mps && amplitude < d.rest_swing_rad;
}

/// The controller takes a new plan in this state.
inline bool controller_free(ControllerState s) {
  return s == ControllerState::kIdle || s == ControllerState::kDone || s == ControllerState::kStopped;
}

/// The controller drives a move in this state.
inline bool controller_busy(ControllerState s) {
  return s == ControllerState::kTracking || s == ControllerState::kSettling || s == ControllerState::kStopping;
}

inline bool finite(const TelemetrySummary& t) {
  return std::isfinite(t.trolley_position_m) && std::isfinite(t.trolley_speed_mps) &&
         std::isfinite(t.cable_length_m) && std::isfinite(t.cable_speed_mps) && std::isfinite(t.swing_rad) &&
         std::isfinite(t.swing_rate_radps) && std::isfinite(t.bridge_position_m) && std::isfinite(t.bridge_speed_mps) &&
         std::isfinite(t.swing_y_rad) && std::isfinite(t.swing_y_rate_radps);
}

inline bool finite(const ControllerReport& r) {
  return std::isfinite(r.move_time_s) && std::isfinite(r.move_duration_s) && std::isfinite(r.max_swing_rad) &&
         std::isfinite(r.residual_swing_rad) && std::isfinite(r.last_job_end_position_m) &&
         std::isfinite(r.last_job_end_bridge_position_m);
}

inline bool finite(const PlanSummary& p) {
  return std::isfinite(p.duration_s) && std::isfinite(p.peak_swing_rad) && std::isfinite(p.cruise_speed_mps) &&
         std::isfinite(p.objective) && std::isfinite(p.tf1_s) && std::isfinite(p.tf2_s);
}

}  // namespace crane::dispatch::rules
