#include "crane/plan/ramp.h"

#include "crane/util/numeric.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace crane::plan {
namespace {

// Over [a, b]: the speed gain Δv = ∫ ẍ ds (`once`) and the displacement gain
// Δx − v(a)(b − a) = ∫ (b − s) ẍ(s) ds (`twice`); on_node(s, ẍ) at each quadrature node.
template <typename OnNode>
numeric::PanelIntegral integrate_panel(const RampShape& shape, double a, double b, OnNode&& on_node) {
  return numeric::integrate_twice(
      [&](double s) {
        const double acc = shape.trolley_accel(s);
        on_node(s, acc);
        return acc;
      },
      a, b);
}

// ẍ_ref(τ) = 6 k T² L̄ τ (T − τ): the shape ẍ has near both ends of the ramp; dividing by it
// makes the sign margin finite at the ends and independent of k to first order.
double sign_reference(const RampShape& shape, double tau) {
  const double mean_cable = 0.5 * (shape.cable_from_m + shape.cable_to_m);
  const double t = shape.duration_s;
  return 6.0 * shape.k * t * t * mean_cable * tau * (t - tau);
}

double normalized_sign(const RampShape& shape, double tau, double accel) {
  const double ref = sign_reference(shape, tau);
  return ref > 0.0 ? shape.direction * accel / ref : std::numeric_limits<double>::infinity();
}

}  // namespace

double RampShape::peak_swing_rad() const {
  const double t3 = duration_s * duration_s * duration_s;
  return k * t3 * t3 / 64.0;
}

double RampShape::peak_hoist_speed_mps() const {
  return duration_s > 0.0 ? 1.875 * std::abs(cable_to_m - cable_from_m) / duration_s : 0.0;
}

model::Swing RampShape::swing(double tau) const {
  // θ = −d k τ³ (T − τ)³ = −d k (T³τ³ − 3T²τ⁴ + 3Tτ⁵ − τ⁶)
  const double t = duration_s;
  const double u = t - tau;
  const double c = -direction * k;
  const double tau2 = tau * tau, u2 = u * u;
  model::Swing out;
  out.theta_rad = c * tau2 * tau * u2 * u;
  // θ̇ = c · 3τ²u²(u − τ)
  out.rate_radps = c * 3.0 * tau2 * u2 * (u - tau);
  // θ̈ = c · 6τu((u − τ)² − τu)
  const double diff = u - tau;
  out.accel_radps2 = c * 6.0 * tau * u * (diff * diff - tau * u);
  return out;
}

model::Cable RampShape::cable(double tau) const {
  model::Cable out;
  const double delta = cable_to_m - cable_from_m;
  if (duration_s <= 0.0 || delta == 0.0) {
    out.length_m = duration_s <= 0.0 ? cable_to_m : cable_from_m;
    return out;
  }
  const double s = std::clamp(tau / duration_s, 0.0, 1.0);
  const double s2 = s * s, s3 = s2 * s;
  out.length_m = cable_from_m + delta * s3 * (10.0 - 15.0 * s + 6.0 * s2);
  out.speed_mps = delta / duration_s * 30.0 * s2 * (1.0 - 2.0 * s + s2);
  out.accel_mps2 = delta / (duration_s * duration_s) * 60.0 * s * (1.0 - 3.0 * s + 2.0 * s2);
  return out;
}

double RampShape::trolley_accel(double tau) const {
  return model::trolley_acceleration(swing(tau), cable(tau), gravity_mps2);
}

RampSummary summarize_ramp(const RampShape& shape, int panels) {
  RampSummary out;
  out.sign_margin = std::numeric_limits<double>::infinity();
  if (shape.duration_s <= 0.0) return out;
  const double h = shape.duration_s / panels;
  double speed = 0.0, displacement = 0.0;
  for (int p = 0; p < panels; ++p) {
    const double a = p * h;
    const auto panel = integrate_panel(shape, a, a + h, [&](double s, double acc) {
      out.sign_margin = std::min(out.sign_margin, normalized_sign(shape, s, acc));
    });
    displacement += speed * h + panel.twice;
    speed += panel.once;
  }
  out.end_speed_mps = speed;
  out.displacement_m = displacement;
  return out;
}

double sign_margin(const RampShape& shape) {
  if (shape.duration_s <= 0.0 || shape.k <= 0.0) return std::numeric_limits<double>::infinity();
  const double t = shape.duration_s;
  auto q = [&](double tau) { return normalized_sign(shape, tau, shape.trolley_accel(tau)); };
  // Dense sampling of the open interval, then golden-section refinement around the smallest.
  constexpr int kSamples = 32, kRefineSteps = 25;
  int best = 1;
  double best_value = std::numeric_limits<double>::infinity();
  for (int i = 1; i < kSamples; ++i) {
    const double value = q(t * i / kSamples);
    if (value < best_value) {
      best_value = value;
      best = i;
    }
  }
  double lo = t * (best - 1) / kSamples, hi = t * (best + 1) / kSamples;
  lo = std::max(lo, t * 1e-6);
  hi = std::min(hi, t * (1.0 - 1e-6));
  return std::min(best_value, numeric::golden_section_minimize(q, lo, hi, kRefineSteps).value);
}

Ramp::Ramp(const RampShape& shape, int panels) : shape_(shape) {
  node_speed_.assign(panels + 1, 0.0);
  node_displacement_.assign(panels + 1, 0.0);
  if (shape.duration_s <= 0.0) return;
  panel_s_ = shape.duration_s / panels;
  for (int p = 0; p < panels; ++p) {
    const double a = p * panel_s_;
    const auto panel = integrate_panel(shape, a, a + panel_s_, [](double, double) {});
    node_displacement_[p + 1] = node_displacement_[p] + node_speed_[p] * panel_s_ + panel.twice;
    node_speed_[p + 1] = node_speed_[p] + panel.once;
  }
  end_speed_ = node_speed_.back();
  end_displacement_ = node_displacement_.back();
}

Ramp::Trolley Ramp::trolley(double tau) const {
  Trolley out;
  if (shape_.duration_s <= 0.0) return out;
  tau = std::clamp(tau, 0.0, shape_.duration_s);
  const int panels = static_cast<int>(node_speed_.size()) - 1;
  const int p = std::min(static_cast<int>(tau / panel_s_), panels - 1);
  const double a = p * panel_s_;
  out.accel_mps2 = shape_.trolley_accel(tau);
  if (tau == a) {
    out.speed_mps = node_speed_[p];
    out.displacement_m = node_displacement_[p];
    return out;
  }
  const auto part = integrate_panel(shape_, a, tau, [](double, double) {});
  out.speed_mps = node_speed_[p] + part.once;
  out.displacement_m = node_displacement_[p] + node_speed_[p] * (tau - a) + part.twice;
  return out;
}

}  // namespace crane::plan
