// Robustness bench (issue "swing-free when the model is wrong"): the residual and the max swing of
// the paper's two tasks under pd-ff and pd-ff-swing, for the nominal crane, each single model
// error and the worst combinations, plus a swing at the start, sensor noise and a telemetry delay;
// then the closed-loop poles of the swing feedback over each plant's cable range. Run by hand:
//
//   build/tests/bench/crane_robustness_bench [--markdown]
//
// Prints a table (plain text, or Markdown with --markdown). Not a test: nothing here is timed.

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/control/closed_loop.h"
#include "crane/control/stability.h"
#include "crane/plan/planner.h"
#include "crane/util/text.h"

namespace {

using namespace crane;

struct Case {
  std::string name;
  double payload = 1.0, cable = 1.0, friction = 1.0;
  double initial_swing_deg = 0.0, noise_rad = 0.0, delay_s = 0.0;
};

struct TaskSpec {
  std::string name, config;
  plan::Task task;
};

config::PlantConfig load(const std::string& name) {
  auto c = config::load_plant_config(std::string(CRANE_CONFIG_DIR) + "/" + name);
  if (!c) {
    std::fprintf(stderr, "%s\n", c.error().message.c_str());
    std::exit(1);
  }
  return c.value();
}

}  // namespace

int main(int argc, char** argv) {
  const bool markdown = argc > 1 && std::strcmp(argv[1], "--markdown") == 0;
  const std::vector<TaskSpec> tasks{
      {"experiment 0 -> 0.6 m, cable 0.4 m (lab crane)", "lab-crane.yaml", {0.0, 0.6, 0.4, 0.4, 0.4}},
      {"simulation 0 -> 10 m, cable 3 -> 1.5 -> 3 m (industrial)", "industrial-10m.yaml", {0.0, 10.0, 3.0, 1.5, 3.0}}};
  const std::vector<Case> cases{{"nominal"},
                                {"payload x0.8", 0.8},
                                {"payload x1.2", 1.2},
                                {"cable x0.95", 1.0, 0.95},
                                {"cable x1.05", 1.0, 1.05},
                                {"friction x0.5", 1.0, 1.0, 0.5},
                                {"friction x1.5", 1.0, 1.0, 1.5},
                                {"payload x1.2, cable x1.05, friction x1.5", 1.2, 1.05, 1.5},
                                {"payload x0.8, cable x0.95, friction x0.5", 0.8, 0.95, 0.5},
                                {"payload x1.2, cable x0.95, friction x1.5", 1.2, 0.95, 1.5},
                                {"payload x0.8, cable x1.05, friction x0.5", 0.8, 1.05, 0.5},
                                {"2 deg swing at the start", 1.0, 1.0, 1.0, 2.0},
                                {"-2 deg swing at the start", 1.0, 1.0, 1.0, -2.0},
                                {"sensor noise 0.001 rad", 1.0, 1.0, 1.0, 0.0, 0.001},
                                {"telemetry delay 20 ms", 1.0, 1.0, 1.0, 0.0, 0.0, 0.02}};
  constexpr double kDeg = 180.0 / std::numbers::pi;
  for (const TaskSpec& spec : tasks) {
    const config::PlantConfig plant = load(spec.config);
    plan::CraneLimits limits = plant.crane.limits;
    auto planned = plan::plan_move(spec.task, limits, plant.planner);
    if (!planned) {
      std::fprintf(stderr, "%s: %s\n", spec.name.c_str(), planned.error().message.c_str());
      return 1;
    }
    const plan::Trajectory trajectory = plan::make_trajectory(spec.task, planned.value());
    const double theta_max_deg = planned->peak_swing_rad * kDeg;
    std::printf(markdown ? "\n**%s**: planned θmax %.3f°, settle %.1f s\n\n" : "\n%s: planned theta_max %.3f deg, settle %.1f s\n",
                spec.name.c_str(), theta_max_deg, plant.controller.settle_s);
    std::printf(markdown ? "| case | pd-ff residual [°] | pd-ff-swing residual [°] | pd-ff max [°] | pd-ff-swing max [°] | "
                           "pd-ff-swing end amplitude [°] | pd-ff-swing position error [mm] |\n|---|---|---|---|---|---|---|\n"
                         : "%-44s %10s %10s %10s %10s %10s %10s\n",
                "case", "ff resid", "swing res", "ff max", "swing max", "swing amp", "swing mm");
    for (const Case& c : cases) {
      const sim::CraneParams crane = config::true_crane(plant, {c.payload, c.cable, c.friction});
      control::ClosedLoopSettings loop;
      loop.control_rate_hz = plant.controller.rate_hz;
      loop.sim_step_s = plant.simulator.step_s;
      loop.settle_s = plant.controller.settle_s;
      loop.initial_swing_rad = c.initial_swing_deg / kDeg;
      loop.sensor_noise_rad = c.noise_rad;
      loop.telemetry_delay_s = c.delay_s;
      control::ControllerCoreSettings core = config::controller_core_settings(plant);
      core.pd.mode = control::ControlMode::kPdFf;
      const auto ff = control::run_closed_loop(trajectory, core, crane, loop);
      core.pd.mode = control::ControlMode::kPdFfSwing;
      const auto sw = control::run_closed_loop(trajectory, core, crane, loop);
      std::printf(markdown ? "| %s | %.4f | %.4f | %.3f | %.3f | %.4f | %.2f |\n" : "%-44s %10.4f %10.4f %10.3f %10.3f %10.4f %10.2f\n",
                  c.name.c_str(), ff.residual_swing_deg, sw.residual_swing_deg, ff.max_swing_deg, sw.max_swing_deg,
                  sw.end_swing_amplitude_deg, sw.final_position_error_mm);
    }
  }
  // The poles of the swing feedback over each plant's cable range (linearised, model = crane).
  for (const char* name : {"lab-crane.yaml", "industrial-10m.yaml"}) {
    const config::PlantConfig plant = load(name);
    const control::ControllerSettings s = config::controller_core_settings(plant).pd;
    std::printf(markdown ? "\n**%s** (ζ %.2f, ω_r %.2f rad/s): closed-loop poles [1/s]\n\n| cable [m] | poles |\n|---|---|\n"
                         : "\n%s (zeta %.2f, w_r %.2f rad/s): closed-loop poles [1/s]\n",
                name, s.swing.damping_ratio, s.swing.return_radps);
    const auto& limits = plant.crane.limits;
    for (int i = 0; i <= 4; ++i) {
      const double cable = limits.cable_min_m + (limits.cable_max_m - limits.cable_min_m) * i / 4.0;
      std::string poles;
      for (const auto& p : control::closed_loop_poles(s, sim::pendulum(plant.model, {cable, 0.0, 0.0}).length_m)) {
        if (p.imag() < -1e-9) continue;  // one of each conjugate pair
        constexpr auto kFixed = text::Notation::kFixed;
        std::string pole = text::number(p.real(), 2, kFixed);
        if (std::abs(p.imag()) > 1e-9) pole += " ± " + text::number(p.imag(), 2, kFixed) + "j";
        poles += (poles.empty() ? "" : ", ") + pole;
      }
      std::printf(markdown ? "| %.2f | %s |\n" : "  cable %5.2f m: %s\n", cable, poles.c_str());
    }
  }
  return 0;
}
