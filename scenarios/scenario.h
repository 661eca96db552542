#pragma once
/// Scenario files (YAML): every parameter of a run, validated with messages that name the
/// field, with `--set key.path=value` overrides applied before validation.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "controller/actor_critic.h"
#include "controller/baselines.h"
#include "controller/certified.h"
#include "controller/controller.h"
#include "controller/feedforward.h"
#include "controller/trajectory.h"
#include "ur/model.h"

namespace lyapac::scenarios {

/// The region `lyapac certify` proves the certified controller's one-step decrease over
/// (certify/certify.h): a joint box, where σ_min(J_pos(q)) ≥ s is proved, and an error bound.
/// The reference's speed bound comes from `reference`.
struct CertificateRegion {
  Vector6d q_min_rad = Vector6d::Constant(-2.0 * 3.14159265358979323846);  ///< joint box
  Vector6d q_max_rad = Vector6d::Constant(2.0 * 3.14159265358979323846);
  double sigma_min_m = 0.05;  ///< s [m/rad]: proved lower bound of σ_min(J_pos) on the box
  double error_max_m = 2.0;   ///< E [m]: the shell's outer radius
  /// Checks the box (lo < hi, inside the model's limits), s > 0 and E > 0 (fields named).
  bool IsValid(const ur::UrModel& model, std::string* why) const;
};

/// A fully resolved scenario.
struct Scenario {
  std::string name;
  std::string description;
  std::uint64_t seed = 1;
  double duration_s = 20.0;
  ur::UrModel model;
  Vector6d q0 = Vector6d::Zero();
  controller::TrajectoryOptions reference;
  controller::CommonOptions common;
  controller::FeedForwardRule feedforward = controller::FeedForwardRule::kJacobianPinv;
  std::string controller = "ac";                              ///< default controller for `simulate`
  std::vector<std::string> controllers{"ac", "clik", "dls"};  ///< controllers a report runs
  controller::ActorCriticOptions actor_critic;
  controller::ClikOptions clik;
  controller::DlsOptions dls;
  controller::CertifiedOptions ac_certified;  ///< "ac-certified" and its variants
  CertificateRegion certificate;              ///< what `lyapac certify` proves over
  int verify_samples = 100000;                ///< verification sweep size for reports
  std::string source_path;                    ///< file it was read from ("" if from text)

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

/// Reads and validates a scenario file with overrides. Throws std::invalid_argument with the
/// field name (or "cannot read '<path>'") on any problem.
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});
/// Same from YAML text; relative CSV paths resolve against base_dir.
Scenario ParseScenario(const std::string& yaml_text, const std::vector<std::string>& overrides = {},
                       const std::string& base_dir = ".");

/// The resolved scenario as YAML (every field, defaults filled), parseable by ParseScenario.
std::string ToYaml(const Scenario& scenario);

/// Names of the controllers the CLI accepts, in registry order (controller/registry.h): ac,
/// ac-lyapunov, ac-gradient, ac-combined, clik, dls.
const std::vector<std::string>& ControllerNames();

/// Builds a controller by name for the scenario (its feed-forward precomputed for the
/// scenario's duration). Throws std::invalid_argument on an unknown name.
std::unique_ptr<controller::KinematicController> MakeController(const Scenario& scenario,
                                                                const std::string& name);

}  // namespace lyapac::scenarios
