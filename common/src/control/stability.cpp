#include "crane/control/stability.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace crane::control {

std::vector<std::complex<double>> closed_loop_poles(const ControllerSettings& settings, double pendulum_length_m) {
  const sim::CraneParams& p = settings.model;
  const double big_m = p.trolley_mass_kg, m = p.payload_mass_kg, g = p.gravity_mps2, l = pendulum_length_m;
  const double kp = settings.gains.kp_npm, kd = settings.gains.kd_nspm;
  const bool swing = settings.swing_feedback();
  const double c = swing ? 2.0 * settings.swing.damping_ratio * std::sqrt(g * l) : 0.0;
  const double w = settings.swing.return_radps;
  const double ff = settings.feedforward() ? big_m + m : 0.0;
  // δẍ = c·θ̇ − w²·δx − 2w·δẋ as a row over the state [x, ẋ, θ, θ̇, δx, δẋ].
  Eigen::Matrix<double, 1, 6> a_corr = Eigen::Matrix<double, 1, 6>::Zero();
  if (swing) a_corr << 0.0, 0.0, 0.0, c, -w * w, -2.0 * w;
  // F = kp·(δx − x) + kd·(δẋ − ẋ) + ff·δẍ
  Eigen::Matrix<double, 1, 6> force;
  force << -kp, -kd, 0.0, 0.0, kp, kd;
  force += ff * a_corr;
  // ẍ = (F + m·g·θ)/M
  Eigen::Matrix<double, 1, 6> xdd = force / big_m;
  xdd(2) += m * g / big_m;
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  a(0, 1) = 1.0;
  a.row(1) = xdd;
  a(2, 3) = 1.0;
  a.row(3) = -xdd / l;  // θ̈ = −(ẍ + g·θ)/L
  a(3, 2) -= g / l;
  a(4, 5) = 1.0;
  a.row(5) = a_corr;
  Eigen::EigenSolver<Eigen::Matrix<double, 6, 6>> solver(a, false);
  std::vector<std::complex<double>> poles(solver.eigenvalues().data(), solver.eigenvalues().data() + 6);
  std::sort(poles.begin(), poles.end(), [](const auto& x, const auto& y) { return x.real() > y.real(); });
  return poles;
}

double slowest_decay(const ControllerSettings& settings, double pendulum_length_m) {
  return closed_loop_poles(settings, pendulum_length_m).front().real();
}

}  // namespace crane::control
