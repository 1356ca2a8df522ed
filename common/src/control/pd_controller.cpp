#include "crane/control/pd_controller.h"

#include <cmath>

namespace crane::control {

double PdController::update(const plan::TrajectorySample& ref, double x_m, double xd_mps) const {
  const double force = settings_.gains.kp_npm * (ref.x_m - x_m) + settings_.gains.kd_nspm * (ref.xd_mps - xd_mps);
  return settings_.feedforward() ? force + feedforward(ref) : force;
}

double PdController::feedforward(const plan::TrajectorySample& ref) const {
  const auto& p = settings_.model;
  const double m = p.payload_mass_kg;
  const double s = std::sin(ref.theta_rad), c = std::cos(ref.theta_rad);
  const model::Cable l = sim::pendulum(p, {ref.cable_m, ref.cabled_mps, ref.cabledd_mps2});
  return (p.trolley_mass_kg + m) * ref.xdd_mps2 + m * l.length_m * c * ref.thetadd_radps2 +
         m * l.accel_mps2 * s + 2.0 * m * l.speed_mps * ref.thetad_radps * c -
         m * l.length_m * ref.thetad_radps * ref.thetad_radps * s + sim::rail_friction(p, ref.xd_mps);
}

PlanarPdController::PlanarPdController(const ControllerSettings& settings, const sim::BridgeParams& bridge)
    : settings_(settings),
      bridge_(bridge),
      bridge_gain_scale_((bridge.mass_kg + settings.model.payload_mass_kg) /
                         (settings.model.trolley_mass_kg + settings.model.payload_mass_kg)) {}

PlanarPdController::Forces PlanarPdController::update(const plan::TrajectorySample& trolley,
                                                      const plan::TrajectorySample& bridge, double x_m,
                                                      double xd_mps, double y_m, double yd_mps) const {
  const PdGains& k = settings_.gains;
  Forces f;
  f.trolley_n = k.kp_npm * (trolley.x_m - x_m) + k.kd_nspm * (trolley.xd_mps - xd_mps);
  f.bridge_n = bridge_gain_scale_ * (k.kp_npm * (bridge.x_m - y_m) + k.kd_nspm * (bridge.xd_mps - yd_mps));
  if (settings_.feedforward()) {
    const Forces ff = feedforward(trolley, bridge);
    f.trolley_n += ff.trolley_n;
    f.bridge_n += ff.bridge_n;
  }
  return f;
}

PlanarPdController::Forces PlanarPdController::feedforward(const plan::TrajectorySample& trolley,
                                                           const plan::TrajectorySample& bridge) const {
  const auto& p = settings_.model;
  const model::Cable l = sim::pendulum(p, {trolley.cable_m, trolley.cabled_mps, trolley.cabledd_mps2});
  const double sx = std::sin(trolley.theta_rad), cx = std::cos(trolley.theta_rad);
  const double sy = std::sin(bridge.theta_rad), cy = std::cos(bridge.theta_rad);
  const double wx = trolley.thetad_radps, wy = bridge.thetad_radps;
  const double tension =
      p.payload_mass_kg * (p.gravity_mps2 * cx * cy + l.length_m * (cy * cy * wx * wx + wy * wy) -
                           sx * cy * trolley.xdd_mps2 - sy * bridge.xdd_mps2 - l.accel_mps2);
  Forces f;
  f.trolley_n =
      p.trolley_mass_kg * trolley.xdd_mps2 + sim::rail_friction(p, trolley.xd_mps) - tension * sx * cy;
  f.bridge_n =
      bridge_.mass_kg * bridge.xdd_mps2 + sim::runway_friction(bridge_, bridge.xd_mps) - tension * sy;
  return f;
}

const char* to_string(ControlMode mode) {
  switch (mode) {
    case ControlMode::kPd: return "pd";
    case ControlMode::kPdFf: return "pd-ff";
    case ControlMode::kPdFfSwing: return "pd-ff-swing";
  }
  return "pd";
}

bool parse_control_mode(const std::string& text, ControlMode& mode) {
  for (const ControlMode m : {ControlMode::kPd, ControlMode::kPdFf, ControlMode::kPdFfSwing}) {
    if (text == to_string(m)) {
      mode = m;
      return true;
    }
  }
  return false;
}

}  // namespace crane::control
