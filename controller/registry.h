#pragma once
/// The one list where critic laws and controllers are registered: their names, parsing, help
/// text, scenario sections and factories come from it. Adding a critic law is its CriticLaw
/// value, its apply function and one entry in registry.cc (the "ac-<law>" controller follows);
/// adding a controller is its class and options (with Visit and IsValid) in files of its own
/// and one entry in registry.cc: the scenario reads and writes its section, and verify, certify
/// and the reports use it, with no other edit.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "controller/actor_critic.h"
#include "controller/baselines.h"
#include "controller/certified.h"
#include "controller/controller.h"
#include "controller/critic_law.h"
#include "controller/feedforward.h"
#include "controller/options.h"
#include "controller/spec.h"
#include "ur/model.h"

namespace lyapac::controller {

/// One registered critic update law.
struct CriticLawEntry {
  CriticLaw law;
  std::string_view name;         ///< configuration name, ToString(law) ("lyapunov")
  std::string_view description;  ///< one line for help texts
  /// Adds the law's increments to *step (already reset), M = W_coᵀ diag(σ') (eq. 39).
  /// Allocation-free: it runs inside the control step.
  void (*apply)(const CriticLawOptions& options, const CriticUpdateInputs& in,
                const JointsByHidden& M, CriticStep* step);
};

/// The registered critic laws, in the order names are listed.
std::span<const CriticLawEntry> CriticLaws();
/// The entry of a law, or nullptr for a value outside the enum. Allocation-free.
const CriticLawEntry* FindCriticLaw(CriticLaw law);
/// The entry named `name`, or nullptr.
const CriticLawEntry* FindCriticLaw(std::string_view name);

/// What a registered controller is built from. Referenced, not copied: it lives as long as the
/// call it is made for.
struct ControllerContext {
  const PlantSpec& plant;            ///< model, T, Q, R, speed limiting
  const ControllerOptions& options;  ///< every registered section
  std::uint64_t seed = 1;            ///< seeds the networks' initial weights
};

/// Builds a controller from the context and its feed-forward; throws std::invalid_argument
/// naming the field on invalid options.
using ControllerFactory =
    std::function<std::unique_ptr<KinematicController>(const ControllerContext&, FeedForward)>;

/// A scenario section of options that a controller reads: its YAML key and its defaults.
struct OptionsSectionEntry {
  std::string_view name;  ///< YAML key ("clik")
  std::unique_ptr<OptionsSection> (*make_default)();
};
/// The section `name` holding an O (O: Visit, IsValid; see controller/options.h).
template <typename O>
OptionsSectionEntry Section(std::string_view name) {
  return {name, [] { return std::unique_ptr<OptionsSection>(new OptionsSectionOf<O>()); }};
}

/// One registered controller: its name, the options sections it reads and its factory, and
/// what callers ask of it (verify, certify and the reports use these, never its name).
struct ControllerEntry {
  std::string name;         ///< CLI and scenario name ("ac-lyapunov")
  std::string description;  ///< one line for help texts
  bool learns = false;      ///< what KinematicController::learns() says of what it builds
  bool alias = false;       ///< builds what another entry builds ("ac": the scenario's law)
  /// What lyapunov_filter() != nullptr says of what it builds: a one-step Lyapunov filter whose
  /// decrease `lyapac certify` proves (ac-certified and its ablations).
  bool filtered = false;
  /// The sections it reads, in the order a scenario lists them (a section shared by several
  /// controllers is listed by each; the scenario holds it once).
  std::vector<OptionsSectionEntry> sections;
  ControllerFactory make;
};

/// The registered controllers: "ac", one "ac-<law>" per critic law in CriticLaws() order,
/// "ac-certified", "ac-certified-filter", "ac-certified-prior", "clik", "dls".
const std::vector<ControllerEntry>& Controllers();
/// The entry named `name`, or nullptr.
const ControllerEntry* FindController(std::string_view name);
/// True when `name` is registered and what it builds learns (has actor and critic networks).
bool ControllerLearns(std::string_view name);
/// The controller names joined by `separator` ("ac|ac-lyapunov|…|dls"), the aliases left out
/// when with_aliases is false.
std::string ControllerNameList(std::string_view separator, bool with_aliases = true);
/// The options sections of every registered controller, each once, in order of first listing.
const std::vector<OptionsSectionEntry>& OptionsSections();

/// Builds the controller `name` for the run (its feed-forward precomputed for the run's
/// duration from q(0)). Throws std::invalid_argument "controller: expected one of …" on an
/// unknown name, and naming the field on invalid options.
std::unique_ptr<KinematicController> MakeController(const RunSpec& run, std::string_view name);

}  // namespace lyapac::controller
