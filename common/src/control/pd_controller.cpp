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
