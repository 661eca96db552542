#pragma once
/// Verification states drawn from the joint box × an error ball × a weight box, by index:
/// state i depends only on (seed, sampler, i), so a sweep is the same whatever the thread count
/// or sharding.

#include <cstdint>
#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "controller/network.h"
#include "controller/spec.h"
#include "verify/lyapunov.h"

namespace lyapac::verify {

/// How sample points are generated.
enum class SamplerKind {
  kUniform,  ///< pseudo-random (SplitMix64 stream seeded from (seed, index))
  /// Halton sequence in the 10 geometric dimensions (q: 6, e: 3, t_ref: 1), bases the first
  /// ten primes, with a Cranley–Patterson random shift fixed by the seed. The 2h(n+m) weights
  /// (108 for h = 6, 270 for h = 15) are pseudo-random as in kUniform: a Halton sequence in
  /// hundreds of dimensions has strongly correlated high dimensions.
  kHalton,
};
/// The names of SamplerKind values (common/enum_names.h).
inline constexpr common::EnumName<SamplerKind> kSamplerKindNames[] = {
    {SamplerKind::kUniform, "uniform"},
    {SamplerKind::kHalton, "halton"},
};
std::string_view ToString(SamplerKind k);
SamplerKind SamplerKindFromString(std::string_view name);

/// The sampled region.
struct SamplingOptions {
  std::uint64_t seed = 1;
  /// Radius of the error ball [m]. Default 1.5 m covers the paper's initial errors (≈ 1.3 m
  /// for paper-sim: tool at [1.18, 0.16, 0.05] m, reference start [0, −0.3, 0.75] m).
  double error_radius_m = 1.5;
  /// Each actor and critic weight uniform in [−w, w]. Default 1: ten times the paper-scenario
  /// initialisation range ±0.1, to cover weights a run can reach.
  double weight_half_width = 1.0;
  /// Reference time uniform in [0, t_ref_max_s]; ≤ 0 → the scenario's duration.
  double t_ref_max_s = 0.0;
  bool IsValid(std::string* why) const;
};

/// Where verification states are drawn from: the joint box (the model's joint limits), reference
/// times up to the run's duration, and the networks of the controller under test (h and the
/// activation of its actor and critic).
struct StateSpace {
  Vector6d q_min_rad = Vector6d::Zero();
  Vector6d q_max_rad = Vector6d::Zero();
  double duration_s = 0.0;
  int hidden_units = 1;
  controller::Activation activation = controller::Activation::kSigmoid;
};
/// The state space of the run's controller `controller` (built once for its networks' shape).
/// Throws std::invalid_argument naming the field when the controller does not learn.
StateSpace StateSpaceOf(const controller::RunSpec& run, const std::string& controller);

/// Draws state `index` of `kind`.
void DrawState(const StateSpace& space, const SamplingOptions& options, SamplerKind kind,
               std::uint64_t index, VerifyState* state);

/// SplitMix64 (Steele, Lea, Flood 2014): the per-sample generator.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : x_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (x_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

 private:
  std::uint64_t x_;
};

/// Radical inverse of `index` in base `base` (the Halton coordinate).
double RadicalInverse(std::uint64_t index, int base);

}  // namespace lyapac::verify
