#include "verify/sampling.h"

#include <cmath>
#include <stdexcept>

#include "controller/registry.h"
#include "verify/constants.h"

namespace lyapac::verify {

std::string_view ToString(SamplerKind v) {
  return common::NameOf<SamplerKind>(kSamplerKindNames, v);
}

SamplerKind SamplerKindFromString(std::string_view name) {
  return common::ValueOf<SamplerKind>(kSamplerKindNames, name, "sampler");
}

bool SamplingOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (!(error_radius_m >= 0.0) || !std::isfinite(error_radius_m)) {
    return fail("error_radius_m: expected a finite value >= 0, got " +
                std::to_string(error_radius_m));
  }
  if (!(weight_half_width >= 0.0) || !std::isfinite(weight_half_width)) {
    return fail("weight_half_width: expected a finite value >= 0, got " +
                std::to_string(weight_half_width));
  }
  if (!std::isfinite(t_ref_max_s)) return fail("t_ref_max_s: expected a finite value");
  return true;
}

double RadicalInverse(std::uint64_t index, int base) {
  double f = 1.0, r = 0.0;
  while (index > 0) {
    f /= base;
    r += f * static_cast<double>(index % base);
    index /= base;
  }
  return r;
}

namespace {
constexpr int kPrimes[10] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29};
constexpr double kTwoPi = 6.283185307179586476925286766559;

std::uint64_t Mix(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  SplitMix64 a(seed ^ (stream * 0xd1b54a32d192ed03ULL));
  const std::uint64_t s = a.Next();
  SplitMix64 b(s ^ (index * 0x9e3779b97f4a7c15ULL + 0x632be59bd9b4e019ULL));
  return b.Next();
}
}  // namespace

StateSpace StateSpaceOf(const controller::RunSpec& run, const std::string& controller) {
  controller::RunSpec one_step = run;  // no feed-forward precomputation: the shape is all
  one_step.duration_s = run.common.sample_time_s;
  const auto ctl = MakeLearningController(one_step, controller, "controller");
  StateSpace space;
  space.q_min_rad = run.model.q_min_rad;
  space.q_max_rad = run.model.q_max_rad;
  space.duration_s = run.duration_s;
  space.hidden_units = ctl->critic_network()->hidden();
  space.activation = ctl->critic_network()->activation;
  return space;
}

void DrawState(const StateSpace& sc, const SamplingOptions& o, SamplerKind kind,
               std::uint64_t index, VerifyState* st) {
  // u[0..9]: the geometric coordinates in [0, 1).
  double u[10];
  SplitMix64 rng(Mix(o.seed, kind == SamplerKind::kUniform ? 1 : 2, index));
  if (kind == SamplerKind::kUniform) {
    for (double& v : u) v = rng.Uniform();
  } else {
    SplitMix64 shift(Mix(o.seed, 3, 0));  // one shift for the whole sequence
    for (int d = 0; d < 10; ++d) {
      const double x = RadicalInverse(index + 1, kPrimes[d]) + shift.Uniform();  // skip 0
      u[d] = x - std::floor(x);
    }
  }
  for (int j = 0; j < kNumJoints; ++j)
    st->q[j] = sc.q_min_rad[j] + u[j] * (sc.q_max_rad[j] - sc.q_min_rad[j]);
  // Uniform in the ball: radius R u^(1/3), direction uniform on the sphere (z = 1 − 2u, φ = 2πu).
  const double r = o.error_radius_m * std::cbrt(u[6]);
  const double z = 1.0 - 2.0 * u[7];
  const double phi = kTwoPi * u[8];
  const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
  st->e = r * Vector3d(rho * std::cos(phi), rho * std::sin(phi), z);
  const double tmax = o.t_ref_max_s > 0.0 ? o.t_ref_max_s : sc.duration_s;
  st->t_ref_s = u[9] * tmax;
  const int h = sc.hidden_units;
  const double w = o.weight_half_width;
  for (controller::Network* n : {&st->actor, &st->critic}) {
    n->activation = sc.activation;
    n->W_in.resize(kTaskDim, h);
    n->W_out.resize(h, kNumJoints);
    for (int j = 0; j < h; ++j)
      for (int i = 0; i < kTaskDim; ++i) n->W_in(i, j) = w * (2.0 * rng.Uniform() - 1.0);
    for (int j = 0; j < kNumJoints; ++j)
      for (int i = 0; i < h; ++i) n->W_out(i, j) = w * (2.0 * rng.Uniform() - 1.0);
  }
}

}  // namespace lyapac::verify
