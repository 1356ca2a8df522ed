#pragma once
// The DDS client side of the crane system, for `cranectl` and for plant (MES) programs:
// submit jobs, read their status, watch telemetry, cancel jobs and emergency-stop cranes.
//
// CraneClient is the building block (one participant, the MES-facing topics); the cmd_*
// functions are complete `cranectl` subcommands on top of it. They print JSON on `out`, people's
// messages and the live progress line on `err`, and return cranectl's exit codes
// (crane::ExitCode, crane/util/exit_code.h).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "crane/config/plant_config.h"
#include "crane/util/exit_code.h"
#include "crane/util/expected.h"
#include "crane_dds/cranePubSubTypes.h"
#include "crane/dds/participant.h"

namespace crane::client {

/// The exit codes the cmd_* functions return (client::kOk, ...): crane::ExitCode.
using crane::ExitCode;
using enum crane::ExitCode;

/// The identity a plant system (MES) and cranectl take on a secured bus.
inline constexpr const char* kMesIdentity = "mes";
/// The identity of a person at the plant (cranectl reset, the web view's operator actions): the
/// only one whose permissions grant crane/reset_command.
inline constexpr const char* kOperatorIdentity = "operator";

/// What a one-shot command saw confirmed, and when.
struct Confirmation {
  bool controller = false;  ///< the crane's controller reported what was asked
  bool dispatcher = false;  ///< the dispatcher reported it
  double controller_s = -1.0, dispatcher_s = -1.0;  ///< seconds from the call to each report (-1: none)
  double elapsed_s = 0.0;   ///< from the call to both (or to the timeout) [s]
  bool confirmed() const { return controller && dispatcher; }
  /// "the controller", "the dispatcher", "the controller and the dispatcher" (what did not
  /// confirm), or "" when both did.
  std::string missing() const;
};

/// What a reset saw (CraneClient::reset_confirmed).
struct ResetAnswer {
  bool refused = false;              ///< the controller refused it (refusal_code reset_refused)
  std::string refusal_text;          ///< the controller's reason, when refused
  bool controller_released = false;  ///< the controller is out of CONTROLLER_EMERGENCY_STOP
  bool dispatcher_released = false;  ///< the dispatcher's heartbeat no longer lists the crane
  bool done() const { return controller_released && dispatcher_released; }
};

/// Whether the dispatcher's heartbeat lists crane `crane_id` as emergency-stopped.
bool lists_crane(const crane_dds::DispatcherStatus& heartbeat, const std::string& crane_id);

/// One MES-side participant: writes job requests and stop commands, reads job status and
/// telemetry. Thread-safe; status and telemetry arrive on Fast DDS threads.
class CraneClient {
 public:
  /// `identity` is the security role the client takes on a secured bus (crane/dds/security.h).
  static Expected<std::unique_ptr<CraneClient>> create(const config::PlantConfig& config,
                                                       const std::string& identity = kMesIdentity);
  ~CraneClient();

  /// Waits until we read a dispatcher's job status (a dispatcher is on the bus) [s]. True when so.
  bool wait_for_dispatcher(double timeout_s);
  /// Waits until a controller and a dispatcher read our stop commands.
  bool wait_for_stop_readers(int readers, double timeout_s);
  /// Waits until a controller and a dispatcher read our resets (after open_resets()).
  bool wait_for_reset_readers(int readers, double timeout_s);
  /// Waits until some crane's telemetry arrives.
  bool wait_for_telemetry(double timeout_s);

  /// Sends a job request (the first one creates the request writer, and when a dispatcher is on
  /// the bus waits up to kRequestMatchS for it to read that writer, so that requests arrive in
  /// submission order; false when this identity may not publish job requests). The request
  /// stays on the (transient-local) request topic until the job's final status arrives, then its
  /// instance is unregistered.
  bool submit(const crane_dds::JobRequest& request);
  /// Writes one cancel / emergency stop. One sample can be lost (a reader that has not matched
  /// this writer yet drops it): use the *_confirmed calls where it matters.
  bool cancel(const std::string& job_id, const std::string& submitter);
  bool emergency_stop(const std::string& crane_id, const std::string& submitter);
  /// How often the *_confirmed calls write their command again while it is not confirmed [s].
  static constexpr double kResendPeriodS = 0.05;
  /// The first submit() waits at most this long for the dispatcher to read the new writer [s].
  static constexpr double kRequestMatchS = 2.0;
  /// Emergency-stops crane `crane_id` ("" = every crane of the plant) and keeps the command in
  /// force, writing it again every kResendPeriodS, until the controller of each crane reports
  /// CONTROLLER_EMERGENCY_STOP and the dispatcher's heartbeat lists each as latched, or
  /// `timeout_s`. Needs no discovery beforehand: the writes start at once and reach each reader
  /// as soon as it has matched.
  Confirmation emergency_stop_confirmed(const std::string& crane_id, const std::string& submitter,
                                        double timeout_s);
  /// Cancels job `job_id` and keeps the cancel in force until the dispatcher's status of the job
  /// shows it (reason "stopping", or a final state), or `timeout_s`. That status, or nullopt.
  std::optional<crane_dds::JobStatus> cancel_confirmed(const std::string& job_id, const std::string& submitter,
                                                       double timeout_s);
  /// Creates the writer of crane/reset_command. On a secured bus only the operator identity's
  /// permissions grant it: for any other the writer cannot be created, and the error says that
  /// resets belong to operators.
  std::optional<Error> open_resets();
  /// Asks crane `crane_id` to release its emergency-stop latch (crane/reset_command), naming
  /// `person` and this client's identity. False before open_resets() succeeded.
  bool reset(const std::string& crane_id, const std::string& person);
  /// A reset kept in force: waits up to 2 s for the crane's controller status and a dispatcher
  /// heartbeat (the controller's refusal count before the reset: a new refusal is the answer to
  /// it), then writes the reset every 4 kResendPeriodS until the controller refuses it or both the
  /// controller and the dispatcher have released, or `timeout_s`. One sample can be lost to a
  /// reader that has not matched yet, and a dispatcher that judged the trolley still moving judges
  /// a later copy again (a released controller ignores the copies). After open_resets().
  ResetAnswer reset_confirmed(const std::string& crane_id, const std::string& person, double timeout_s);
  /// Confirms that the load of order `job_id` on crane `crane_id` was attached (or released)
  /// (crane/load_handling), naming `who`, and keeps it in force until the order's status shows
  /// the step taken (the next step, or a final state), or `timeout_s`. That status, or nullopt.
  std::optional<crane_dds::JobStatus> confirm_load_confirmed(const std::string& crane_id, const std::string& job_id,
                                                             bool attached, const std::string& who, double timeout_s);
  /// The security identity this client took (or would take on a secured bus).
  const std::string& identity() const { return identity_; }
  /// The bus in force: domain (and whether $CRANE_DOMAIN_ID set it), profile, transports,
  /// security and identity, for messages.
  std::string bus() const;
  /// The bus is secured (DDS Security).
  bool secured() const;

  /// The newest status of a crane's controller, if one was received.
  std::optional<crane_dds::ControllerStatus> controller_status(const std::string& crane_id) const;
  /// The newest dispatcher heartbeat, if one was received.
  std::optional<crane_dds::DispatcherStatus> dispatcher_status() const;
  /// Waits until `done` holds for the crane's newest controller status and the newest dispatcher
  /// heartbeat (either may be absent), or the timeout. True when it held.
  bool wait_crane(const std::string& crane_id,
                  const std::function<bool(const std::optional<crane_dds::ControllerStatus>&,
                                           const std::optional<crane_dds::DispatcherStatus>&)>& done,
                  double timeout_s) const;

  /// The newest status of a job, if one was received.
  std::optional<crane_dds::JobStatus> status(const std::string& job_id) const;
  /// The newest status of every job seen.
  std::map<std::string, crane_dds::JobStatus> statuses() const;
  /// Every status sample received for a job, in arrival order.
  std::vector<crane_dds::JobStatus> history(const std::string& job_id) const;
  /// Waits until the job's newest status satisfies `done` (or the timeout); returns that status.
  std::optional<crane_dds::JobStatus> wait_status(
      const std::string& job_id, const std::function<bool(const crane_dds::JobStatus&)>& done,
      double timeout_s) const;
  /// Waits until the job is in a final state.
  std::optional<crane_dds::JobStatus> wait_final(const std::string& job_id, double timeout_s) const;
  /// Waits until `quiet_s` passes without a status of a job not seen before (or `timeout_s`):
  /// collects the dispatcher's stored (transient-local) statuses after matching.
  void wait_status_quiet(double quiet_s, double timeout_s) const;

  std::optional<crane_dds::Telemetry> latest_telemetry(const std::string& crane_id) const;
  std::uint64_t telemetry_count() const;
  /// Called for every telemetry sample / status sample, on a Fast DDS thread. Setting a new
  /// callback (or an empty one) waits for a running call to return. A callback must not call
  /// on_telemetry / on_status of another thread's client.
  void on_telemetry(std::function<void(const crane_dds::Telemetry&)> callback);
  void on_status(std::function<void(const crane_dds::JobStatus&)> callback);

  const config::PlantConfig& config() const { return config_; }

 private:
  CraneClient(const config::PlantConfig& config, std::string identity)
      : config_(config), identity_(std::move(identity)) {}
  /// Calls `send` now and every `period_s` until `done` (called under mutex_ on every change)
  /// holds, or `timeout_s`. True when it held.
  bool keep_until(const std::function<bool()>& send, const std::function<bool()>& done, double period_s,
                  double timeout_s);
  void handle_status(const crane_dds::JobStatus& s);
  void handle_telemetry(const crane_dds::Telemetry& t);

  config::PlantConfig config_;
  std::string identity_;
  std::unique_ptr<dds::Participant> participant_;
  std::mutex requests_mutex_;  ///< guards the creation of requests_ (first submit())
  std::unique_ptr<dds::Writer<crane_dds::JobRequestPubSubType>> requests_;
  std::atomic<dds::Writer<crane_dds::JobRequestPubSubType>*> requests_writer_{nullptr};  ///< requests_, once made
  std::unique_ptr<dds::Writer<crane_dds::StopCommandPubSubType>> stops_;
  std::unique_ptr<dds::Writer<crane_dds::ResetCommandPubSubType>> resets_;  ///< open_resets()
  std::unique_ptr<dds::Writer<crane_dds::LoadHandlingPubSubType>> loads_;   ///< the first confirm_load_confirmed()
  std::unique_ptr<dds::Reader<crane_dds::JobStatusPubSubType>> status_reader_;
  std::unique_ptr<dds::Reader<crane_dds::TelemetryPubSubType>> telemetry_reader_;
  std::unique_ptr<dds::Reader<crane_dds::ControllerStatusPubSubType>> controller_reader_;
  std::unique_ptr<dds::Reader<crane_dds::DispatcherStatusPubSubType>> dispatcher_reader_;

  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  /// Statuses per job, at most kHistoryPerJob each (the newest), for at most kHistoryJobs jobs
  /// (the oldest final ones are forgotten first): a client that runs for months stays bounded.
  static constexpr std::size_t kHistoryPerJob = 64;
  static constexpr std::size_t kHistoryJobs = 20000;
  std::map<std::string, std::vector<crane_dds::JobStatus>> history_;
  std::deque<std::string> final_jobs_;  // jobs whose final status arrived, oldest first
  std::map<std::string, crane_dds::ControllerStatus> controllers_;
  std::optional<crane_dds::DispatcherStatus> dispatcher_;
  std::map<std::string, crane_dds::JobRequest> pending_;  // submitted, not final yet
  std::map<std::string, crane_dds::Telemetry> telemetry_;
  std::uint64_t telemetry_count_ = 0;
  std::chrono::steady_clock::time_point last_status_at_{};
  std::recursive_mutex callback_mutex_;  // serialises the callbacks with their replacement
  std::function<void(const crane_dds::Telemetry&)> telemetry_callback_;
  std::function<void(const crane_dds::JobStatus&)> status_callback_;
};

/// JSON forms (SI values; swing also in degrees for people).
nlohmann::json to_json(const crane_dds::JobStatus& status);
nlohmann::json to_json(const crane_dds::Telemetry& telemetry);

/// Loads the plant file, or the built-in defaults when `config_file` is empty.
Expected<config::PlantConfig> load_config(const std::string& config_file);

// ------------------------------------------------------------------ cranectl subcommands

/// `cranectl submit`: send one job. Without --wait prints the job's status as soon as the
/// dispatcher has answered (queued, planning, ... or rejected) as JSON; with --wait shows a live one-line
/// progress display on `err` and ends with the final status as JSON. Returns kOk only when the job was
/// accepted (no wait) or succeeded (wait).
struct SubmitOptions {
  std::string config_file;               ///< empty: built-in defaults
  std::string identity = kMesIdentity;   ///< security role on a secured bus
  std::string job_id;                    ///< empty: generated ("job-<host>-<pid>-<ms>")
  std::string crane_id;                  ///< empty: the plant's crane
  double target_m = 0.0;                 ///< trolley target position [m] (required unless an order)
  /// A transport order between two of the plant's locations (both, or neither; then no target
  /// or cable options).
  std::string from_location, to_location;
  std::optional<double> load_height_m;   ///< the load below the hook [m]; default crane.load_height_m
  /// Bridge target position on the runway [m]; default: where the bridge stands (0 on a crane
  /// without a bridge, which rejects any other value).
  std::optional<double> target_y_m;
  std::optional<double> cable_travel_m;  ///< default: the crane's current cable length
  std::optional<double> cable_drop_m;    ///< default: the crane's current cable length (L0)
  std::optional<double> vmax_mps;        ///< default: plant limit
  std::optional<double> alpha;           ///< default: plant default
  std::optional<double> payload_mass_kg; ///< default: the plant model's payload
  int priority = 0;
  std::string submitter;  ///< default: $USER
  bool wait = false;
  double timeout_s = 300.0;           ///< --wait: give up after this long (exit kNoSystem)
  double discovery_timeout_s = 10.0;  ///< time to find the dispatcher
  std::ostream* out = nullptr;        ///< JSON (default std::cout)
  std::ostream* err = nullptr;        ///< messages, progress line (default std::cerr)
};
int cmd_submit(const SubmitOptions& options);

/// `cranectl status [JOB]`: the current status of one job (a JSON object) or of every job the
/// dispatcher knows (a JSON array, in submission order). kJobFailed when JOB is unknown.
struct StatusOptions {
  std::string config_file;
  std::string identity = kMesIdentity;   ///< security role on a secured bus
  std::string job_id;  ///< empty: all jobs
  double discovery_timeout_s = 10.0;
  std::ostream* out = nullptr;
  std::ostream* err = nullptr;
};
int cmd_status(const StatusOptions& options);

/// `cranectl watch [--crane ID] [--csv OUT]`: telemetry live (one line a second per crane on
/// `out`, job status changes as they come) until SIGINT/SIGTERM or `duration_s`; with a CSV
/// file, every telemetry sample goes there.
struct WatchOptions {
  std::string config_file;
  std::string identity = kMesIdentity;   ///< security role on a secured bus
  std::string crane_id;   ///< empty: all cranes
  std::string csv_file;   ///< empty: no CSV
  double duration_s = 0;  ///< 0: until a signal
  std::ostream* out = nullptr;
  std::ostream* err = nullptr;
};
int cmd_watch(const WatchOptions& options);

/// `cranectl cancel JOB`: sends the cancel and keeps it in force until the dispatcher's status of
/// the job shows it (within the confirmation timeout, else kNoSystem naming the dispatcher), then
/// waits up to `wait_s` for the job to reach a final state and prints its status as JSON; kOk
/// only when the job ended cancelled.
/// `cranectl cancel --emergency [--crane ID]`: an emergency stop kept in force until the crane's
/// controller reports CONTROLLER_EMERGENCY_STOP and the dispatcher lists the crane as latched,
/// at most the confirmation timeout: kOk only then (JSON with the confirmation times), otherwise
/// kNoSystem naming what did not confirm (the controller, the dispatcher, or both).
struct CancelOptions {
  std::string config_file;
  std::string identity = kMesIdentity;   ///< security role on a secured bus
  std::string job_id;  ///< job to cancel (not with emergency)
  bool emergency = false;
  std::string crane_id;   ///< emergency: crane to stop (empty: the plant's crane)
  std::string submitter;  ///< default: $USER
  double wait_s = 20.0;
  /// The command must be confirmed within this [s]; default 1 s, 3 s on a secured bus (a new
  /// participant's authentication handshakes come first).
  std::optional<double> confirm_timeout_s;
  double discovery_timeout_s = 10.0;
  std::ostream* out = nullptr;
  std::ostream* err = nullptr;
};
int cmd_cancel(const CancelOptions& options);

/// `cranectl reset --crane ID`: asks the crane to release its emergency-stop latch
/// (crane/reset_command, as the operator identity by default), writing it again until the
/// controller answers, for up to `wait_s` until its controller has left
/// CONTROLLER_EMERGENCY_STOP and the dispatcher no longer lists it. kOk when the reset took
/// effect; kJobFailed when it was refused (the controller's reason, e.g. the trolley still moves,
/// is printed); kNoSystem when nothing answered in time; kConfigError when the identity may not
/// publish resets (on a secured bus, anything but the operator).
struct ResetOptions {
  std::string config_file;
  std::string identity = kOperatorIdentity;  ///< security role on a secured bus
  std::string crane_id;   ///< empty: the plant's crane
  std::string submitter;  ///< default: $USER
  double wait_s = 10.0;
  double discovery_timeout_s = 10.0;
  std::ostream* out = nullptr;
  std::ostream* err = nullptr;
};
int cmd_reset(const ResetOptions& options);

/// `cranectl load attached|released --job JOB [--crane ID]`: an operator (or the MES) confirms that
/// the load of a transport order is on the hook, or off it (crane/load_handling), kept in force
/// until the order's status shows it taken (`wait_s`). kOk then, with the status as JSON;
/// kJobFailed when the order does not wait for it (its step is another, or it is final);
/// kNoSystem when nothing answered.
struct LoadOptions {
  std::string config_file;
  std::string identity = kOperatorIdentity;  ///< security role on a secured bus
  std::string crane_id;   ///< empty: the plant's crane
  std::string job_id;
  bool attached = true;   ///< false: released
  std::string who;        ///< default: $USER
  double wait_s = 5.0;
  double discovery_timeout_s = 10.0;
  std::ostream* out = nullptr;
  std::ostream* err = nullptr;
};
int cmd_load(const LoadOptions& options);

}  // namespace crane::client
