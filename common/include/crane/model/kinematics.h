#pragma once
// The exact kinematic model of a 2-D overhead crane (Wang, Fang, Jiang 2014, eq. 1):
//
//     cos θ · ẍ + L · θ̈ + 2 · L̇ · θ̇ + g · sin θ = 0
//
// x: trolley position [m], L: cable length [m], θ: swing angle [rad], positive when the payload
// hangs on the +x side of the trolley (so a forward acceleration swings it negative),
// g: gravity [m/s²].
// No small-angle approximation; the 2·L̇·θ̇ (hoisting) term is kept.

#include <cmath>

namespace crane::model {

/// Swing angle and its first two time derivatives.
struct Swing {
  double theta_rad = 0.0;
  double rate_radps = 0.0;
  double accel_radps2 = 0.0;
};

/// Cable length and its first two time derivatives.
struct Cable {
  double length_m = 0.0;
  double speed_mps = 0.0;
  double accel_mps2 = 0.0;
};

/// The trolley acceleration [m/s²] that eq. (1) requires for the given swing and cable motion.
/// Valid for |θ| < π/2.
inline double trolley_acceleration(const Swing& swing, const Cable& cable, double gravity_mps2) {
  const double s = std::sin(swing.theta_rad);
  const double c = std::cos(swing.theta_rad);
  return -(cable.length_m * swing.accel_radps2 + 2.0 * cable.speed_mps * swing.rate_radps +
           gravity_mps2 * s) /
         c;
}

/// Residual of eq. (1) [m/s²]: zero when (ẍ, swing, cable) are consistent with the model.
inline double kinematic_residual(double trolley_accel_mps2, const Swing& swing, const Cable& cable,
                                 double gravity_mps2) {
  return std::cos(swing.theta_rad) * trolley_accel_mps2 + cable.length_m * swing.accel_radps2 +
         2.0 * cable.speed_mps * swing.rate_radps + gravity_mps2 * std::sin(swing.theta_rad);
}

}  // namespace crane::model
