#include "controller/registry.h"

#include <array>
#include <stdexcept>
#include <utility>

#include "controller/jacobian_transpose.h"
#include "controller/simulation.h"

namespace lyapac::controller {

namespace {

// The critic laws. The listing order is the order of help texts and of the "ac-<law>"
// controllers.
constexpr std::array<CriticLawEntry, 3> kCriticLaws{{
    {CriticLaw::kLyapunov, common::NameOf<CriticLaw>(kCriticLawNames, CriticLaw::kLyapunov),
     "the paper's law (eq. 19, eq. 20, eq. 28) in its consistent reading", &ApplyLyapunovLaw},
    {CriticLaw::kGradient, common::NameOf<CriticLaw>(kCriticLawNames, CriticLaw::kGradient),
     "standard gradient (DHP/SNAC-style) W ← W − α ∇ᵀ e_c", &ApplyGradientLaw},
    {CriticLaw::kCombined, common::NameOf<CriticLaw>(kCriticLawNames, CriticLaw::kCombined),
     "the sum of the lyapunov and gradient steps", &ApplyCombinedLaw},
}};

// The scenario sections of the controllers below (YAML key and options type).
OptionsSectionEntry ActorCriticSection() { return Section<ActorCriticOptions>("actor_critic"); }
OptionsSectionEntry CertifiedSection() { return Section<CertifiedOptions>("ac_certified"); }

// The actor-critic options of the context, with the run's seed and, when given, another law.
ActorCriticOptions ActorCriticOf(const ControllerContext& c) {
  ActorCriticOptions a = c.options.Get<ActorCriticOptions>();
  a.seed = c.seed;
  return a;
}

std::unique_ptr<KinematicController> MakeActorCritic(const ControllerContext& c,
                                                     const ActorCriticOptions& options,
                                                     FeedForward ff) {
  return std::make_unique<ActorCriticController>(c.plant.model, c.plant.common, std::move(ff),
                                                 options);
}

// The row of a controller class C built from the plant, its feed-forward and its options O (the
// scenario section `section`), one that neither learns nor filters: a new baseline is its class
// and one such row.
template <typename C, typename O>
ControllerEntry Row(std::string name, std::string description, std::string_view section) {
  ControllerEntry e;
  e.name = std::move(name);
  e.description = std::move(description);
  e.sections = {Section<O>(section)};
  e.make = [](const ControllerContext& c, FeedForward ff) -> std::unique_ptr<KinematicController> {
    return std::make_unique<C>(c.plant.model, c.plant.common, std::move(ff), c.options.Get<O>());
  };
  return e;
}

// "ac" (the scenario's critic law) and one "ac-<law>" per registered law.
void AddActorCritics(std::vector<ControllerEntry>* list) {
  ControllerEntry ac;
  ac.name = "ac";
  ac.description = "actor-critic with the scenario's critic law (actor_critic.critic_law)";
  ac.learns = ac.alias = true;
  ac.sections = {ActorCriticSection()};
  ac.make = [](const ControllerContext& c, FeedForward ff) {
    return MakeActorCritic(c, ActorCriticOf(c), std::move(ff));
  };
  list->push_back(std::move(ac));
  for (const CriticLawEntry& law : kCriticLaws) {
    ControllerEntry e;
    e.name = "ac-" + std::string(law.name);
    e.description = "actor-critic with the " + std::string(law.name) + " critic law";
    e.learns = true;
    e.sections = {ActorCriticSection()};
    e.make = [l = law.law](const ControllerContext& c, FeedForward ff) {
      ActorCriticOptions a = ActorCriticOf(c);
      a.critic.law = l;
      return MakeActorCritic(c, a, std::move(ff));
    };
    list->push_back(std::move(e));
  }
}

// The verified controller and its ablations (controller/certified.h). Its critic uses the
// combined law whatever the scenario's: the Lyapunov step (eq. 28) where G − G_d ≠ 0 and the
// gradient step toward (eq. 13) always, so that the critic learns under u_d = J⁺G/T.
void AddCertified(std::vector<ControllerEntry>* list) {
  struct Variant {
    CertifiedActor kind;
    const char* name;
    const char* description;
  };
  static constexpr Variant kVariants[] = {
      {CertifiedActor::kLearning, "ac-certified",
       "actor-critic (prior + learned correction) through the one-step Lyapunov filter"},
      {CertifiedActor::kFeedForward, "ac-certified-filter",
       "the Lyapunov filter alone on u_d (no learning)"},
      {CertifiedActor::kPrior, "ac-certified-prior",
       "the Lyapunov filter on u_d + J⁺ K e (no networks, no learning)"},
  };
  for (const Variant& v : kVariants) {
    ControllerEntry e;
    e.name = v.name;
    e.description = v.description;
    e.learns = v.kind == CertifiedActor::kLearning;
    e.filtered = true;
    e.sections = {ActorCriticSection(), CertifiedSection()};
    e.make = [kind = v.kind](const ControllerContext& c, FeedForward ff) {
      ActorCriticOptions a = ActorCriticOf(c);
      a.critic.law = CriticLaw::kCombined;
      CertifiedOptions o = c.options.Get<CertifiedOptions>();
      o.filter.actuator = c.plant.actuator;  // the filter bounds what the run's actuator does
      return std::make_unique<CertifiedController>(c.plant.model, c.plant.common, std::move(ff), a,
                                                   o, kind);
    };
    list->push_back(std::move(e));
  }
}

std::vector<ControllerEntry> BuildControllers() {
  std::vector<ControllerEntry> list;
  AddActorCritics(&list);
  AddCertified(&list);
  list.push_back(
      Row<ClikController, ClikOptions>("clik", "resolved-rate CLIK u = J⁺(G/T + K e)", "clik"));
  list.push_back(Row<DlsController, DlsOptions>(
      "dls", "damped least squares u = Jᵀ(J Jᵀ + μ² I)⁻¹ (G/T + K e)", "dls"));
  list.push_back(Row<JacobianTransposeController, JacobianTransposeOptions>(
      "jt", "Jacobian transpose u = u_d + K Jᵀ e", "jt"));
  return list;
}

std::vector<OptionsSectionEntry> CollectSections() {
  std::vector<OptionsSectionEntry> out;
  for (const ControllerEntry& e : Controllers()) {
    for (const OptionsSectionEntry& s : e.sections) {
      bool seen = false;
      for (const OptionsSectionEntry& o : out) seen = seen || o.name == s.name;
      if (!seen) out.push_back(s);
    }
  }
  return out;
}

[[noreturn]] void UnknownController(std::string_view name) {
  throw std::invalid_argument("controller: expected one of " + ControllerNameList(", ") +
                              ", got '" + std::string(name) + "'");
}

}  // namespace

std::span<const CriticLawEntry> CriticLaws() { return kCriticLaws; }

const CriticLawEntry* FindCriticLaw(CriticLaw law) {
  for (const CriticLawEntry& e : kCriticLaws) {
    if (e.law == law) return &e;
  }
  return nullptr;
}

const CriticLawEntry* FindCriticLaw(std::string_view name) {
  for (const CriticLawEntry& e : kCriticLaws) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

const std::vector<ControllerEntry>& Controllers() {
  static const std::vector<ControllerEntry> list = BuildControllers();
  return list;
}

const ControllerEntry* FindController(std::string_view name) {
  for (const ControllerEntry& e : Controllers()) {
    if (e.name == name) return &e;
  }
  return nullptr;
}

bool ControllerLearns(std::string_view name) {
  const ControllerEntry* entry = FindController(name);
  return entry && entry->learns;
}

const std::vector<OptionsSectionEntry>& OptionsSections() {
  static const std::vector<OptionsSectionEntry> sections = CollectSections();
  return sections;
}

std::unique_ptr<KinematicController> MakeController(const RunSpec& run, std::string_view name) {
  const ControllerEntry* entry = FindController(name);
  if (!entry) UnknownController(name);
  const auto reference = MakeTrajectory(run.reference);
  FeedForward ff(run.feedforward, run.model, *reference, run.common.sample_time_s, run.num_steps(),
                 run.q0, run.common.pinv_rel_tol);
  const ControllerContext context{run, run.options, run.seed};
  return entry->make(context, std::move(ff));
}

// ---- ControllerOptions (controller/options.h) ----

ControllerOptions::ControllerOptions() {
  for (const OptionsSectionEntry& s : OptionsSections())
    sections_.emplace_back(std::string(s.name), s.make_default());
}

ControllerOptions::ControllerOptions(const ControllerOptions& other) { *this = other; }

ControllerOptions& ControllerOptions::operator=(const ControllerOptions& other) {
  if (this == &other) return *this;
  sections_.clear();
  for (const auto& [name, section] : other.sections_)
    sections_.emplace_back(name, section->Clone());
  return *this;
}

ControllerOptions::~ControllerOptions() = default;

OptionsSection* ControllerOptions::Find(std::string_view name) {
  for (auto& [n, section] : sections_) {
    if (n == name) return section.get();
  }
  return nullptr;
}

const OptionsSection& ControllerOptions::FindByType(const void* tag) const {
  for (const auto& [n, section] : sections_) {
    if (section->type_tag() == tag) return *section;
  }
  throw std::logic_error("ControllerOptions: no registered section holds the options asked for");
}

OptionsSection& ControllerOptions::FindByType(const void* tag) {
  const ControllerOptions& self = *this;
  return const_cast<OptionsSection&>(self.FindByType(tag));
}

void ControllerOptions::Validate() const {
  std::string why;
  for (const auto& [n, section] : sections_) {
    if (!section->IsValid(&why)) throw std::invalid_argument(why);
  }
}

std::string ControllerNameList(std::string_view separator, bool with_aliases) {
  std::string s;
  for (const ControllerEntry& e : Controllers()) {
    if (e.alias && !with_aliases) continue;
    if (!s.empty()) s += separator;
    s += e.name;
  }
  return s;
}

}  // namespace lyapac::controller
