// lyapac: command-line front end. Exit status: 0 ok, 1 run-time failure, 2 bad input.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "cli/commands.h"
#include "reports/provenance.h"

namespace {

// `lyapac --version`: the version, the git revision, the build and the libraries it was built
// with (reports::Provenance, as every run's summary records them).
std::string VersionText() {
  const nlohmann::json p = lyapac::reports::Provenance();
  std::string s = "lyapac " + p["lyapac_version"].get<std::string>() + "\ngit revision " +
                  p["git_revision"].get<std::string>() + "\nbuild " +
                  p["build_type"].get<std::string>() + ", " + p["compiler"].get<std::string>() +
                  "\nlibraries:";
  for (const auto& [name, version] : p["libraries"].items()) {
    if (name == "ipopt_linear_solver") continue;  // a sentence, not a version
    s += " " + name + " " + version.get<std::string>() + ";";
  }
  s.pop_back();
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lyapac: Lyapunov-based actor-critic kinematic control, verified"};
  app.require_subcommand(1);
  app.set_version_flag("-V,--version", VersionText);
  lyapac::cli::RegisterSimulateCommands(app);
  lyapac::cli::RegisterKinematicsCommands(app);
  lyapac::cli::RegisterReportCommands(app);
  lyapac::cli::RegisterUrCommands(app);
  lyapac::cli::RegisterGapCommands(app);
  lyapac::cli::RegisterVerifyCommands(app);
  lyapac::cli::RegisterCertifyCommands(app);
  lyapac::cli::RegisterTrainCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own status (run-ur: 1 for a failed run)
  } catch (const CLI::ParseError& e) {
    // CLI11 prints the message; --help and --version are successes, every other parse error
    // (a missing or unknown argument, a wrong count) is bad input: 2, as for bad values.
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const lyapac::cli::ExitStatus& e) {
    return e.code;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "lyapac: error: %s\n", e.what());
    return 2;
  } catch (const lyapac::cli::UsageError& e) {
    std::fprintf(stderr, "lyapac: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lyapac: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
