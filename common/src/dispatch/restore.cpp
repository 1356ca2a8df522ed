// The dispatcher core at start-up: the jobs and latches the job store holds, restored.

#include "core_rules.h"
#include "crane/dispatch/dispatcher_core.h"

namespace crane::dispatch {

using namespace rules;

Effects DispatcherCore::restore(const StoredState& stored, Now now) {
  Effects out;
  for (const StoredLatch& latch : stored.latches) {
    if (Lane* lane = lane_of(latch.crane_id)) lane->latch = Latch{latch.since_ns, latch.by, now.mono_s};
  }
  std::size_t finals = 0, requeued = 0, aborted = 0, cancelled = 0, jobs = 0;
  for (const StoredJob& s : stored.jobs) {
    if (jobs_.count(s.request.job_id)) continue;  // (one row per job id: never twice)
    ++jobs;
    if (s.final) {
      ++finals;
      const Job& job = take_final(s);
      publish(job, out);
      remember_final(s.request.job_id, out);
      continue;
    }
    Job& job = new_job(s.request, s.submitted_ns);
    Lane* lane = lane_of(job.request.crane_id);
    if (s.started_ns != 0 || lane == nullptr) {
      // Its move may have run (all or part): never run it again.
      ++aborted;
      if (s.started_ns != 0) {
        job.status.started_ns = s.started_ns;
        job.phase = Phase::kExecuting;  // it was, when the dispatcher stopped
      }
      finish(lane, job, Phase::kFailed, "dispatcher_restarted",
             lane == nullptr ? "crane '" + job.request.crane_id + "' is no longer in the plant"
                             : job.request.is_order()
                                 ? "the dispatcher restarted while the transport order was under way; it is not "
                                   "run again, and whether the load is on the hook is unknown: look at the crane"
                                 : "the dispatcher restarted while the job was executing; it is not run again",
             now, out);
      continue;
    }
    if (lane->latch) {
      ++cancelled;
      finish(lane, job, Phase::kCancelled, "emergency_stop",
             "crane '" + lane->id() + "' was emergency-stopped when the dispatcher restarted", now, out);
      continue;
    }
    auto resolved = resolve(job.request, lane->crane(), config_);
    if (!resolved) {
      // The plant changed since the job was accepted (a lower speed limit, a smaller rated load).
      finish(lane, job, Phase::kRejected, resolved.error().code, resolved.error().message, now, out);
      continue;
    }
    ++requeued;
    job.resolved = resolved.value();
    job.phase_start_s = now.mono_s;
    lane->enqueue(job.request.job_id, job.request.priority, job.order);
  }
  std::string latched;
  for (auto& [id, lane] : lanes_) {
    publish_queue_positions(lane, out);
    if (lane.latch) latched += (latched.empty() ? "" : ", ") + id;
  }
  log("", aborted || cancelled ? Severity::kWarn : Severity::kInfo,
      "job store: " + std::to_string(jobs) + " jobs (" + std::to_string(finals) + " final, " +
          std::to_string(requeued) + " queued again, " + std::to_string(aborted) + " failed dispatcher_restarted" +
          (cancelled ? ", " + std::to_string(cancelled) + " cancelled emergency_stop" : "") + ")" +
          (latched.empty() ? "" : "; emergency-stopped: " + latched),
      out);
  return out;
}

}  // namespace crane::dispatch
