#pragma once
// Subcommand groups of the lyapac CLI; each registers itself on the app from its own file.

#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>

namespace lyapac::cli {

/// simulate
void RegisterSimulateCommands(CLI::App& app);
/// fk, jacobian
void RegisterKinematicsCommands(CLI::App& app);
/// report
void RegisterReportCommands(CLI::App& app);
/// run-ur, ur-sim
void RegisterUrCommands(CLI::App& app);
/// gap, gap-merge (optimality gap against the best known optimum; sharded multi-start)
void RegisterGapCommands(CLI::App& app);
/// verify, verify-merge, verify-replay
void RegisterVerifyCommands(CLI::App& app);

/// certify, certify --check, certify-merge
void RegisterCertifyCommands(CLI::App& app);

/// Error that the CLI reports as bad input (exit status 2).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A finished command's exit status other than 0, without an error message (e.g. certify: 1
/// when the certificate does not hold; its files are written).
struct ExitStatus {
  int code = 1;
};

/// Parses `--shard i/M` (verify, certify, gap) into *i and *m; throws std::invalid_argument naming
/// --shard unless it is two integers with 0 <= i < M.
inline void ParseShard(const std::string& s, int* i, int* m) {
  const auto slash = s.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    *i = std::stoi(s.substr(0, slash));
    *m = std::stoi(s.substr(slash + 1));
  } catch (const std::exception&) {
    throw std::invalid_argument("--shard: expected i/M, got '" + s + "'");
  }
  if (*m < 1 || *i < 0 || *i >= *m)
    throw std::invalid_argument("--shard: expected 0 <= i < M, got '" + s + "'");
}

}  // namespace lyapac::cli
