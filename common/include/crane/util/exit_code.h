#pragma once
// The exit codes of cranectl and of the client commands built on crane_client (the same
// subcommands over DDS), and of the tools that report like them (the benches). Scripts and
// plant programs test these values: they never change meaning.

namespace crane {

/// What a cranectl-style process returns from main().
enum ExitCode : int {
  kOk = 0,
  kJobFailed = 1,    ///< the job ran and did not succeed (failed or cancelled), or no such job
  kJobRejected = 2,  ///< invalid or infeasible job
  kConfigError = 3,  ///< the plant configuration could not be loaded
  kUsageError = 4,   ///< a bad command line, or a file that cannot be written
  kNoSystem = 5,     ///< DDS: the services could not be reached in time
};

}  // namespace crane
