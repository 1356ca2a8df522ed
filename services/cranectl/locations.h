#pragma once
// cranectl locations: the floor of a plant file, for people and for scripts (offline, no DDS).
//
//   cranectl locations --config PLANT [--json]
//
// Lists each location (its place x, y, its cable length, the hook's height there: the crane's
// hoist height − the cable, and the cranes that reach it; for a crane that does not, why), the
// blocked regions (x and y ranges, top) and the clearance. A table for people, or with --json one
// JSON object. Exit 0, or 3 (kConfigError) when the plant file does not load: with --json the
// error object of every cranectl subcommand on stdout, else the message on stderr.

#include <CLI/CLI.hpp>
#include <functional>

namespace cranectl {

/// Adds the `locations` subcommand to `app`; returns a function that runs it when it was given on
/// the command line (its exit code), or returns -1 when it was not.
std::function<int()> add_locations_command(CLI::App& app);

}  // namespace cranectl
