#include "dds_commands.h"

#include <iostream>
#include <memory>

#include "crane_client/client.h"

namespace cranectl {

std::function<int()> add_dds_commands(CLI::App& app) {
  using namespace crane::client;
  struct Flags {
    SubmitOptions submit;
    StatusOptions status;
    WatchOptions watch;
    CancelOptions cancel;
    ResetOptions reset;
    LoadOptions load;
    std::optional<double> target_m;
    std::string load_action;
  };
  auto flags = std::make_shared<Flags>();

  auto* submit = app.add_subcommand("submit", "Submit a job to the dispatcher over DDS");
  submit->add_option("--config", flags->submit.config_file, "Plant YAML file")->check(CLI::ExistingFile);
  submit->add_option("--identity", flags->submit.identity, "Security identity on a secured bus (default: mes)");
  auto* to = submit->add_option("--to", flags->target_m,
                                "Target trolley position [m] (the move starts where the crane is)");
  auto* from_location = submit->add_option("--from-location", flags->submit.from_location,
                                           "A transport order: pick the load at this location of the plant file");
  auto* to_location = submit->add_option("--to-location", flags->submit.to_location,
                                         "A transport order: set it down at this location");
  from_location->needs(to_location);
  to_location->needs(from_location);
  to->excludes(from_location);
  to->excludes(to_location);
  submit->add_option("--load-height", flags->submit.load_height_m,
                     "From the hook to the load's lowest point [m] (default: the crane's load_height_m)");
  submit->add_option("--to-y", flags->submit.target_y_m,
                     "Target bridge position on the runway [m] (a crane with a bridge; default: where it stands)");
  submit->add_option("--cable-travel", flags->submit.cable_travel_m,
                     "Cable length while travelling [m] (default: the current cable length)");
  submit->add_option("--cable-end", flags->submit.cable_drop_m,
                     "Cable length at set-down [m] (default: the current cable length)");
  submit->add_option("--vmax", flags->submit.vmax_mps, "Trolley speed limit for this job [m/s]");
  submit->add_option("--alpha", flags->submit.alpha, "Weight of the peak swing in the objective [s/rad]");
  submit->add_option("--payload-mass", flags->submit.payload_mass_kg, "Mass of the load [kg] (default: the plant model's payload)");
  submit->add_option("--job", flags->submit.job_id, "Job id (default: generated)");
  submit->add_option("--crane", flags->submit.crane_id, "Crane id (default: the plant's crane)");
  submit->add_option("--priority", flags->submit.priority, "Higher runs first among queued jobs");
  submit->add_option("--submitter", flags->submit.submitter, "Who submits (default: $USER)");
  submit->add_flag("--wait", flags->submit.wait, "Show progress and wait for the final status");
  submit->add_option("--timeout", flags->submit.timeout_s, "--wait gives up after this long [s]");

  auto* status = app.add_subcommand("status", "Show the status of one job, or of all jobs");
  status->add_option("--config", flags->status.config_file, "Plant YAML file")->check(CLI::ExistingFile);
  status->add_option("--identity", flags->status.identity, "Security identity on a secured bus (default: mes)");
  status->add_option("job", flags->status.job_id, "Job id (default: all jobs)");

  auto* watch = app.add_subcommand("watch", "Stream crane telemetry until interrupted");
  watch->add_option("--config", flags->watch.config_file, "Plant YAML file")->check(CLI::ExistingFile);
  watch->add_option("--identity", flags->watch.identity, "Security identity on a secured bus (default: mes)");
  watch->add_option("--crane", flags->watch.crane_id, "Only this crane");
  watch->add_option("--csv", flags->watch.csv_file, "Write every telemetry sample to this CSV file");
  watch->add_option("--duration", flags->watch.duration_s, "Stop after this long [s] (default: until Ctrl-C)");

  auto* cancel = app.add_subcommand("cancel", "Cancel a job (or --emergency: stop a crane now)");
  cancel->add_option("--config", flags->cancel.config_file, "Plant YAML file")->check(CLI::ExistingFile);
  cancel->add_option("--identity", flags->cancel.identity, "Security identity on a secured bus (default: mes)");
  cancel->add_option("job", flags->cancel.job_id, "Job id");
  cancel->add_flag("--emergency", flags->cancel.emergency, "Emergency-stop the crane instead");
  cancel->add_option("--crane", flags->cancel.crane_id, "Crane to stop (with --emergency)");
  cancel->add_option("--submitter", flags->cancel.submitter, "Who stops (default: $USER)");
  cancel->add_option("--confirm-timeout", flags->cancel.confirm_timeout_s,
                     "The cancel or emergency stop must be confirmed within this long [s] (default 1, secured bus 3)")
      ->check(CLI::PositiveNumber);
  cancel->add_option("--wait", flags->cancel.wait_s, "A cancel waits this long for the job's final state [s]");

  auto* reset = app.add_subcommand("reset", "Release a crane's emergency-stop latch (refused while its trolley moves)");
  reset->add_option("--config", flags->reset.config_file, "Plant YAML file")->check(CLI::ExistingFile);
  reset->add_option("--identity", flags->reset.identity,
                    "Security identity on a secured bus (default: operator; only operators may reset)");
  reset->add_option("--crane", flags->reset.crane_id, "Crane to reset (default: the plant's crane)");
  reset->add_option("--submitter,--person", flags->reset.submitter, "The person who resets (default: $USER)");
  reset->add_option("--wait", flags->reset.wait_s, "Wait this long for the reset to take effect [s]");

  auto* load = app.add_subcommand("load", "Confirm that a transport order's load is attached to the hook, or released");
  load->add_option("action", flags->load_action, "attached or released")
      ->required()
      ->check(CLI::IsMember({"attached", "released"}));
  load->add_option("--config", flags->load.config_file, "Plant YAML file")->check(CLI::ExistingFile);
  load->add_option("--identity", flags->load.identity, "Security identity on a secured bus (default: operator)");
  load->add_option("--job", flags->load.job_id, "The order's job id")->required();
  load->add_option("--crane", flags->load.crane_id, "Crane of the order (default: the plant's crane)");
  load->add_option("--who", flags->load.who, "Who saw it happen (default: $USER)");
  load->add_option("--wait", flags->load.wait_s, "Wait this long for the order to take it [s]");

  return [=]() -> int {
    if (*reset) return cmd_reset(flags->reset);
    if (*load) {
      flags->load.attached = flags->load_action == "attached";
      return cmd_load(flags->load);
    }
    if (*submit) {
      if (!flags->target_m && flags->submit.to_location.empty()) {
        std::cerr << "submit: give a target (--to), or a transport order (--from-location and --to-location)\n";
        return kUsageError;
      }
      if (flags->target_m) flags->submit.target_m = *flags->target_m;
      return cmd_submit(flags->submit);
    }
    if (*status) return cmd_status(flags->status);
    if (*watch) return cmd_watch(flags->watch);
    if (*cancel) {
      if (flags->cancel.job_id.empty() && !flags->cancel.emergency) {
        std::cerr << "cancel: give a job id, or --emergency\n";
        return kUsageError;
      }
      return cmd_cancel(flags->cancel);
    }
    return -1;
  };
}

}  // namespace cranectl
