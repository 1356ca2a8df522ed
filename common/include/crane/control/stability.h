#pragma once
// Closed-loop poles of one crane under its controller, linearised about a payload hanging at
// rest (small swing, fixed cable, friction cancelled by the feedforward), for one pendulum length.
//
//   plant       M·ẍ = F + m·g·θ,   L·θ̈ = −ẍ − g·θ
//   controller  F = kp·(δx − x) + kd·(δẋ − ẋ) + (M + m)·δẍ            (pd-ff; pd: no δẍ term)
//   swing loop  δẍ = c·θ̇ − ω_r²·δx − 2·ω_r·δẋ,  c = 2ζ·√(g·L)           (pd-ff-swing only)
//
// State [x, ẋ, θ, θ̇, δx, δẋ]. Used by the unit tests (every pole in the left half-plane over the
// plant's whole cable range) and by the robustness bench, which prints them for the README.

#include <complex>
#include <vector>

#include "crane/control/pd_controller.h"

namespace crane::control {

/// The six closed-loop poles [1/s] for pendulum length `pendulum_length_m` (model = crane).
std::vector<std::complex<double>> closed_loop_poles(const ControllerSettings& settings, double pendulum_length_m);

/// The largest real part of those poles (negative: asymptotically stable).
double slowest_decay(const ControllerSettings& settings, double pendulum_length_m);

}  // namespace crane::control
