#pragma once
/// One-hidden-layer networks of the actor (eq. 11) and critic (eq. 10):
/// y = W_oᵀ act(W_iᵀ e), W_i ∈ R^{n×h}, W_o ∈ R^{h×m}. Fixed-capacity storage (h ≤ kMaxHidden).

#include <cstdint>
#include <random>
#include <string_view>

#include "common/enum_names.h"
#include "ur/types.h"

namespace lyapac::controller {

/// Hidden-layer activation.
enum class Activation { kSigmoid, kTanh };
/// The names of Activation values (common/enum_names.h).
inline constexpr common::EnumName<Activation> kActivationNames[] = {
    {Activation::kSigmoid, "sigmoid"},
    {Activation::kTanh, "tanh"},
};
std::string_view ToString(Activation a);
/// Parses "sigmoid" / "tanh"; throws std::invalid_argument naming the value.
Activation ActivationFromString(std::string_view name);

/// Weights of one network. hidden() = h.
struct Network {
  Activation activation = Activation::kSigmoid;
  InputWeights W_in;    ///< n × h
  OutputWeights W_out;  ///< h × m

  int hidden() const { return static_cast<int>(W_in.cols()); }
  /// Sets h and draws every weight uniformly from [lo, hi] with the given engine.
  void Initialize(int h, double lo, double hi, std::mt19937_64* rng);
  /// Frobenius norm of both layers together, sqrt(‖W_i‖² + ‖W_o‖²).
  double WeightNorm() const;
};

/// Activations of one evaluation: Z = W_iᵀ e, s = act(Z), ds = act'(Z), out = W_oᵀ s.
struct NetworkEval {
  HiddenVector z, s, ds;
  Vector6d out = Vector6d::Zero();
};

/// Evaluates the network at input e (3). Allocation-free (eval's storage is fixed-capacity).
void Evaluate(const Network& net, const Eigen::Ref<const Vector3d>& e, NetworkEval* eval);

}  // namespace lyapac::controller
