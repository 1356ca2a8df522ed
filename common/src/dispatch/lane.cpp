#include "crane/dispatch/lane.h"

#include <algorithm>
#include <cmath>

#include "crane/sim/crane_dynamics_3d.h"

namespace crane::dispatch {

Lane::Lane(config::CraneConfig crane, double silent_after_s)
    : crane_(std::move(crane)), silent_after_s_(silent_after_s) {}

// ------------------------------------------------------------------------------ queue

void Lane::enqueue(const std::string& job_id, std::int32_t priority, std::uint64_t order) {
  const Waiting job{job_id, priority, order};
  const auto runs_before = [](const Waiting& a, const Waiting& b) {
    return a.priority != b.priority ? a.priority > b.priority : a.order < b.order;
  };
  queue_.insert(std::upper_bound(queue_.begin(), queue_.end(), job, runs_before), job);
}

std::string Lane::dequeue() {
  if (queue_.empty()) return "";
  std::string id = std::move(queue_.front().job_id);
  queue_.erase(queue_.begin());
  return id;
}

void Lane::remove(const std::string& job_id) {
  std::erase_if(queue_, [&](const Waiting& w) { return w.job_id == job_id; });
}

std::vector<std::string> Lane::queued() const {
  std::vector<std::string> ids;
  ids.reserve(queue_.size());
  for (const Waiting& w : queue_) ids.push_back(w.job_id);
  return ids;
}

// ------------------------------------------------------------------------------ health

bool Lane::note_telemetry(const TelemetrySummary& t, double now_s, double timeout_s) {
  const bool back = !latest_ || simulator_lost_ || now_s - latest_s_ > timeout_s;
  // After a loss (liveliness, or silence) the stream resumes with this sample: fresh once its
  // samples have kept arriving for kResumeS (a late sample of the dead simulator does not).
  const bool flowing = latest_ && !simulator_lost_ && now_s - latest_s_ <= silent_after_s_;
  if (latest_ && !flowing) resumed_s_ = now_s;
  simulator_lost_ = false;
  latest_ = t;
  latest_s_ = std::max(latest_s_, now_s);
  return back;
}

bool Lane::note_controller(const ControllerReport& r, double now_s) {
  const bool back = !controller_seen_ || controller_lost_;
  controller_seen_ = true;
  controller_lost_ = false;
  controller_s_ = std::max(controller_s_, now_s);
  controller_ = r;
  return back;
}

bool Lane::lose(Component component) {
  if (component == Component::kSimulator) {
    if (simulator_lost_) return false;
    simulator_lost_ = true;
    return true;
  }
  if (!controller_seen_ || controller_lost_) return false;
  controller_lost_ = true;
  return true;
}

bool Lane::telemetry_fresh(double now_s) const {
  return latest_ && !simulator_lost_ && now_s - latest_s_ <= silent_after_s_ &&
         latest_s_ - resumed_s_ >= kResumeS;
}

bool Lane::controller_fresh(double now_s) const {
  return controller_seen_ && !controller_lost_ && now_s - controller_s_ <= silent_after_s_;
}

std::string Lane::missing_component(double now_s) const {
  if (!telemetry_fresh(now_s)) return "simulator";
  if (!controller_fresh(now_s) || controller_.state == ControllerState::kFault) return "controller";
  return "";
}

bool Lane::unreachable(double now_s) const {
  constexpr double kQuietS = 0.15;
  const bool telemetry_quiet = !latest_ || simulator_lost_ || now_s - latest_s_ > kQuietS;
  const bool controller_quiet = controller_lost_ || now_s - controller_s_ > kQuietS;
  return telemetry_quiet && controller_quiet;
}

// ------------------------------------------------------------------------------ measurements

void Lane::measure(const TelemetrySummary& t, double now_s) {
  MoveMetrics& m = metrics;
  if (m.samples > 0) m.max_gap_s = std::max(m.max_gap_s, now_s - m.last_sample_s);
  m.last_sample_s = now_s;
  ++m.samples;
  // The total swing; on a crane without a bridge (θy = 0) |θ| itself.
  const double swing = t.swing_y_rad == 0.0 ? std::abs(t.swing_rad) : sim::total_swing(t.swing_rad, t.swing_y_rad);
  m.max_swing = std::max(m.max_swing, swing);
  m.max_speed = std::max(m.max_speed, std::abs(t.trolley_speed_mps));
  m.max_bridge_speed = std::max(m.max_bridge_speed, std::abs(t.bridge_speed_mps));
  if (m.settling) m.residual_swing = std::max(m.residual_swing, swing);
}

}  // namespace crane::dispatch
