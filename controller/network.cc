#include "controller/network.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace lyapac::controller {

std::string_view ToString(Activation v) { return common::NameOf<Activation>(kActivationNames, v); }

Activation ActivationFromString(std::string_view name) {
  return common::ValueOf<Activation>(kActivationNames, name, "activation");
}

void Network::Initialize(int h, double lo, double hi, std::mt19937_64* rng) {
  if (h < 1 || h > kMaxHidden) {
    throw std::invalid_argument("hidden_units: expected 1.." + std::to_string(kMaxHidden) +
                                ", got " + std::to_string(h));
  }
  std::uniform_real_distribution<double> u(lo, hi);
  W_in.resize(kTaskDim, h);
  W_out.resize(h, kNumJoints);
  for (int j = 0; j < h; ++j)
    for (int i = 0; i < kTaskDim; ++i) W_in(i, j) = u(*rng);
  for (int j = 0; j < kNumJoints; ++j)
    for (int i = 0; i < h; ++i) W_out(i, j) = u(*rng);
}

double Network::WeightNorm() const { return std::sqrt(W_in.squaredNorm() + W_out.squaredNorm()); }

void Evaluate(const Network& net, const Eigen::Ref<const Vector3d>& e, NetworkEval* eval) {
  const int h = net.hidden();
  eval->z.resize(h);
  eval->s.resize(h);
  eval->ds.resize(h);
  eval->z.noalias() = net.W_in.transpose() * e;
  if (net.activation == Activation::kSigmoid) {
    for (int i = 0; i < h; ++i) {
      const double s = 1.0 / (1.0 + std::exp(-eval->z[i]));
      eval->s[i] = s;
      eval->ds[i] = s * (1.0 - s);
    }
  } else {
    for (int i = 0; i < h; ++i) {
      const double t = std::tanh(eval->z[i]);
      eval->s[i] = t;
      eval->ds[i] = 1.0 - t * t;
    }
  }
  eval->out.noalias() = net.W_out.transpose() * eval->s;
}

}  // namespace lyapac::controller
