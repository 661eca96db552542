#pragma once
/// Scenario files (YAML): every parameter of a run, validated with messages that name the
/// field, with `--set key.path=value` overrides applied before validation.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "controller/spec.h"
#include "lyapunov/certificate.h"
#include "ur/model.h"

namespace lyapac::scenarios {

/// A scenario file, read and resolved: the run it describes as the typed spec every algorithm
/// takes (controller::RunSpec: plant, start, reference, seed, every registered controller's
/// section), plus what only the file and the commands that read it know (names, the controllers
/// a report runs, the certificate's region, the report's sweep size, the path). Commands turn
/// it into specs once, at the edge: nothing below cli/ and reports/ includes this header.
struct Scenario : controller::RunSpec {
  std::string name;
  std::string description;
  std::string controller = "ac";                              ///< default controller for `simulate`
  std::vector<std::string> controllers{"ac", "clik", "dls"};  ///< controllers a report runs
  lyapunov::RegionSpec certificate;                           ///< what `lyapac certify` proves over
  int verify_samples = 100000;  ///< verification sweep size for reports
  std::string source_path;      ///< file it was read from ("" if from text)

  /// The run (the spec algorithms take).
  const controller::RunSpec& run() const { return *this; }
  /// Throws std::invalid_argument naming the first invalid field.
  void Validate() const;
};

/// Parses a `key.path=value` override list element; value is YAML (so `[1,2,3]` works).
struct Override {
  std::vector<std::string> path;
  std::string value;
};
/// Parses "a.b.c=value"; throws std::invalid_argument on a malformed spec.
Override ParseOverride(const std::string& spec);

/// The places a scenario path is looked for, in order: the path as given; for a relative path,
/// also under the directory of the environment variable LYAPAC_SCENARIO_DIR (when set) and
/// under the installed scenario directory (`cmake --install`: <datadir>/lyapac/scenarios), each
/// as the path itself and as its file name ("scenarios/paper-sim.yaml" finds
/// <datadir>/lyapac/scenarios/paper-sim.yaml from any directory). No duplicates.
std::vector<std::string> ScenarioSearchPaths(const std::string& path);
/// The first of ScenarioSearchPaths(path) that is a regular file. Throws std::invalid_argument
/// "scenario: cannot read '<path>' (looked in: …)" naming every place looked when none is.
std::string ResolveScenarioPath(const std::string& path);

/// Reads and validates a scenario file (found by ResolveScenarioPath) with overrides. Throws
/// std::invalid_argument with the field name (or "cannot read '<path>'" and where it looked) on
/// any problem.
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});
/// Same from YAML text; relative CSV paths resolve against base_dir.
Scenario ParseScenario(const std::string& yaml_text, const std::vector<std::string>& overrides = {},
                       const std::string& base_dir = ".");

/// The resolved scenario as YAML (every field, defaults filled), parseable by ParseScenario.
std::string ToYaml(const Scenario& scenario);

/// Names of the controllers the CLI accepts, in registry order (controller/registry.h).
const std::vector<std::string>& ControllerNames();

}  // namespace lyapac::scenarios
