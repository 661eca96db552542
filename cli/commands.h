#pragma once
// Subcommand groups of the lyapac CLI; each registers itself on the app from its own file.

#include <CLI/CLI.hpp>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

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
/// train (ac-certified's trained correction)
void RegisterTrainCommands(CLI::App& app);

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

/// `--weights FILE`: ac-certified's trained correction (`lyapac train`), the scenario key
/// ac_certified.weights with FILE made absolute. Register it after `--set` on the same vector:
/// CLI11 runs option callbacks in the order options were added, after --set has filled it.
inline void AddWeightsOption(CLI::App* cmd, std::vector<std::string>* overrides) {
  cmd->add_option_function<std::string>(
      "--weights",
      [overrides](const std::string& file) {
        if (file.empty()) {  // no weights (std::filesystem::absolute("") throws)
          overrides->push_back("ac_certified.weights=''");
          return;
        }
        std::string path = std::filesystem::absolute(file).lexically_normal().string();
        std::string quoted = "'";
        for (char ch : path) quoted += ch == '\'' ? std::string("''") : std::string(1, ch);
        overrides->push_back("ac_certified.weights=" + quoted + "'");
      },
      "weights.json of `lyapac train` for ac-certified (as --set ac_certified.weights=FILE)");
}

}  // namespace lyapac::cli
