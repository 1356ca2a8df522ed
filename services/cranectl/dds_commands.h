#pragma once
// The DDS subcommands of cranectl (submit, status, watch, cancel), on the crane_client library.

#include <CLI/CLI.hpp>
#include <functional>

namespace cranectl {

/// Adds the subcommands to `app`; returns a function that runs the parsed one (or -1 when none of
/// them was given).
std::function<int()> add_dds_commands(CLI::App& app);

}  // namespace cranectl
