#pragma once
// Subcommand groups of the lyapac CLI; each registers itself on the app from its own file.

#include <CLI/CLI.hpp>

namespace lyapac::cli {

/// simulate
void RegisterSimulateCommands(CLI::App& app);
/// fk, jacobian
void RegisterKinematicsCommands(CLI::App& app);
/// report
void RegisterReportCommands(CLI::App& app);
/// run-ur, ur-sim
void RegisterUrCommands(CLI::App& app);
/// gap (optimality gap against the Ipopt ground truth)
void RegisterGapCommands(CLI::App& app);
/// verify, verify-merge, verify-replay
void RegisterVerifyCommands(CLI::App& app);

/// Error that the CLI reports as bad input (exit status 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace lyapac::cli
