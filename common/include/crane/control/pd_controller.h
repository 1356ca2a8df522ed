#pragma once
// Trolley tracking controller: PD on the trolley position error plus, optionally, a model-based
// feedforward of the force the crane dynamics need along the planned trajectory.
//
//   F = kp·e + kd·ė + F_ff,   e = x_ref − x,  ė = ẋ_ref − ẋ
//   F_ff = (M + m) ẍ_ref + m L cos θ_ref θ̈_ref + m L̈ sin θ_ref + 2 m L̇ θ̇_ref cos θ_ref
//          − m L θ̇_ref² sin θ_ref + f_r(ẋ_ref)
// with L the model's pendulum length (cable + model.pendulum_offset_m).
//
// Input: the reference sample and the measured trolley state. Output: trolley force [N].
// Stateless between calls (PD on the reference derivative needs no filter state).
// A crane with a bridge: PlanarPdController below, the same law on both travel axes with the 3-D
// model's feedforward.

#include <string>

#include "crane/plan/trajectory.h"
#include "crane/sim/crane_dynamics.h"
#include "crane/sim/crane_dynamics_3d.h"

namespace crane::control {

struct PdGains {
  double kp_npm = 700.0;   ///< N/m
  double kd_nspm = 200.0;  ///< N·s/m
};

/// Swing feedback (controller mode pd-ff-swing), see ControllerCore: the trolley reference is
/// corrected by δẍ = c·(θ̇ − θ̇_ref) − ω_r²·δx − 2·ω_r·δẋ with c = 2·ζ·√(g·L), L the model's
/// pendulum length at the measured cable, so that the swing error obeys
/// L·ë + c·ė + g·e ≈ 0 (damping ratio ζ at every cable length) while the correction δx returns
/// to the plan at ω_r.
struct SwingFeedback {
  double damping_ratio = 1.0;   ///< ζ (controller.swing_damping_ratio)
  double return_radps = 0.5;    ///< ω_r (controller.swing_return_radps)
  double max_accel_mps2 = 1.0;  ///< |δẍ| bound (controller.swing_max_accel_mps2)
  double max_offset_m = 0.1;    ///< beyond this |δx| the correction only returns (controller.swing_max_offset_m)
};

/// The controller's three modes, as plant files and `cranectl simulate --controller` name them.
enum class ControlMode { kPd, kPdFf, kPdFfSwing };
const char* to_string(ControlMode mode);  ///< "pd", "pd-ff", "pd-ff-swing"
bool parse_control_mode(const std::string& text, ControlMode& mode);

struct ControllerSettings {
  PdGains gains;
  ControlMode mode = ControlMode::kPd;
  SwingFeedback swing;     ///< its gains (used in mode pd-ff-swing)
  sim::CraneParams model;  ///< the crane model the feedforward and the swing feedback assume

  bool feedforward() const { return mode != ControlMode::kPd; }
  bool swing_feedback() const { return mode == ControlMode::kPdFfSwing; }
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

/// The tracking law of a crane with a bridge: PD on each travel axis plus, in modes pd-ff and
/// pd-ff-swing, the force each axis needs along the reference by the 3-D model
/// (sim/crane_dynamics_3d.h), with the reference's ẍ, ÿ, θx, θy, θ̇x, θ̇y and pendulum L:
///
///   F_x = kp·e_x + kd·ė_x + M_x·ẍ + f_x(ẋ) − T·sin θx·cos θy      (trolley)
///   F_y = kp_y·e_y + kd_y·ė_y + M_y·ÿ + f_y(ẏ) − T·sin θy          (bridge)
///   T = m·(g·cos θx·cos θy + L·(cos²θy·θ̇x² + θ̇y²) − sin θx·cos θy·ẍ − sin θy·ÿ − L̈)
///
/// f_x the rail's friction law (sim::travel_friction, settings.model), f_y the runway's
/// (sim::runway_friction, `bridge`). The bridge's gains are the trolley's scaled by
/// (M_y + m)/(M_x + m) from the model's masses (settings.model's payload: ControllerCore passes the
/// job's load when the job names one): each axis, with the payload it carries, then has the same
/// closed-loop poles (the same tracking stiffness and damping per kilogram).
/// Input: the reference of each axis and the measured axes. Output: both forces [N]. Stateless.
class PlanarPdController {
 public:
  PlanarPdController(const ControllerSettings& settings, const sim::BridgeParams& bridge);

  struct Forces {
    double trolley_n = 0.0, bridge_n = 0.0;
  };

  /// `trolley`: the trolley's reference (x, ẋ, ẍ; θ is θx); `bridge`: the bridge's, in the same
  /// fields (x_m is y, θ is θy); both carry the cable. Measured: x, ẋ, y, ẏ.
  Forces update(const plan::TrajectorySample& trolley, const plan::TrajectorySample& bridge, double x_m,
                double xd_mps, double y_m, double yd_mps) const;
  /// The feedforward forces alone [N].
  Forces feedforward(const plan::TrajectorySample& trolley, const plan::TrajectorySample& bridge) const;
  /// kp_y / kp = kd_y / kd = (M_y + m) / (M_x + m).
  double bridge_gain_scale() const { return bridge_gain_scale_; }

 private:
  ControllerSettings settings_;
  sim::BridgeParams bridge_;
  double bridge_gain_scale_ = 1.0;
};

}  // namespace crane::control
