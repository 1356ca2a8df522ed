#pragma once
// Trolley tracking controller: PD on the trolley position error plus, optionally, a model-based
// feedforward of the force the crane dynamics need along the planned trajectory.
//
//   F = kp·e + kd·ė + F_ff,   e = x_ref − x,  ė = ẋ_ref − ẋ
//   F_ff = (M + m) ẍ_ref + m L cos θ_ref θ̈_ref + m L̈ sin θ_ref + 2 m L̇ θ̇_ref cos θ_ref
//          − m L θ̇_ref² sin θ_ref + f_r(ẋ_ref)
//
// Input: the reference sample and the measured trolley state. Output: trolley force [N].
// Stateless between calls (PD on the reference derivative needs no filter state).

#include "crane/plan/trajectory.h"
#include "crane/sim/crane_dynamics.h"

namespace crane::control {

struct PdGains {
  double kp_npm = 700.0;   ///< N/m
  double kd_nspm = 200.0;  ///< N·s/m
};

struct ControllerSettings {
  PdGains gains;
  bool feedforward = false;
  sim::CraneParams model;  ///< the crane model the feedforward assumes
};

class PdController {
 public:
  explicit PdController(const ControllerSettings& settings) : settings_(settings) {}

  /// Trolley force [N] for the reference `ref` given the measured position and speed.
  double update(const plan::TrajectorySample& ref, double x_m, double xd_mps) const;

  /// The feedforward force alone [N].
  double feedforward(const plan::TrajectorySample& ref) const;

  const ControllerSettings& settings() const { return settings_; }

 private:
  ControllerSettings settings_;
};

}  // namespace crane::control
