// The critic update law's Kronecker math: the appendix's dense forms (explicit or Eigen
// Kronecker products, 𝔖 = 2∇ᵀ∇ formed, dense pseudo-inverses; controller/critic_law_literal.h)
// against lyapac's structured closed forms (controller/critic_law.h), h ∈ {6, 15, 32, 64, 128},
// m = 6, n = 3. Each timed call maps (σ or the critic evaluation, Δe_c) to the weight increment;
// Δe_c comes from (eq. 28) outside the loop (it is O(m) and common to every variant). After the
// loop each benchmark checks its increment against the other form to 1e-10 (relative).
#include <benchmark/benchmark.h>

#include <random>
#include <string>

#include "bench/bench_util.h"
#include "bench/flops.h"
#include "controller/critic_law.h"
#include "controller/critic_law_literal.h"
#include "controller/network.h"

namespace lyapac::bench {
namespace {

using controller::CriticStep;
using controller::CriticTolerances;
using controller::literal::KronMethod;
using controller::literal::PinvMethod;

constexpr double kTol = 1e-10;  // structured vs literal, relative (the criterion)

/// A critic with weights in [−1, 1] (as tests/controller/critic_law_test.cc), e(k) in the ±0.5 m
/// box, its evaluation, and Δe_c from (eq. 28) for random e_c, e(k+1), G − G_d.
struct Case {
  controller::Network critic;
  controller::NetworkEval eval;
  Vector3d e;
  Vector6d delta_ec;
};

Case MakeCase(int h) {
  std::mt19937_64 rng(1000 + h);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  Case c;
  c.critic.Initialize(h, -1.0, 1.0, &rng);
  for (int i = 0; i < kTaskDim; ++i) c.e[i] = u(rng);
  Vector3d e_next, g_minus_gd;
  Vector6d e_c;
  for (int i = 0; i < kTaskDim; ++i) e_next[i] = u(rng);
  for (int i = 0; i < kTaskDim; ++i) g_minus_gd[i] = 0.01 * u(rng);
  for (int i = 0; i < kNumJoints; ++i) e_c[i] = u(rng);
  controller::Evaluate(c.critic, c.e, &c.eval);
  std::uint32_t flags = 0;
  c.delta_ec = controller::LyapunovCriticErrorChange(10.0, g_minus_gd, e_next, e_c,
                                                     CriticTolerances{}, &flags);
  return c;
}

Eigen::Map<const Eigen::VectorXd> Vec(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  return {m.data(), m.size()};
}

// ---- reference results (outside the timed loops) --------------------------------------------

OutputWeights StructuredOutput(const Case& c) {
  CriticStep s;
  s.Reset(c.critic.hidden());
  controller::RealizeOutputLayer(c.eval.s, c.delta_ec, CriticTolerances{}, &s);
  return s.dW_out;
}

InputWeights StructuredInput(const Case& c) {
  JointsByHidden M;
  controller::ComputeCriticM(c.critic, c.eval, &M);
  CriticStep s;
  s.Reset(c.critic.hidden());
  controller::RealizeInputLayer(c.e, M, c.delta_ec, CriticTolerances{}, &s);
  return s.dW_in;
}

Eigen::VectorXd LiteralOutput(const Case& c) {
  const Eigen::MatrixXd grad = controller::literal::OutputGradient(c.eval.s, KronMethod::kExplicit);
  return controller::literal::SFormStep(grad, c.delta_ec, 2.0, PinvMethod::kCompleteOrthogonal);
}

Eigen::VectorXd LiteralInput(const Case& c) {
  const Eigen::MatrixXd grad =
      controller::literal::InputGradient(c.critic, c.eval, c.e, KronMethod::kExplicit);
  return controller::literal::SFormStep(grad, c.delta_ec, 2.0, PinvMethod::kCompleteOrthogonal);
}

// ---- output layer ----------------------------------------------------------------------------

enum class DenseForm { kSForm, kMinNorm };

// Dense forms: ∇_o = I_m ⊗ σᵀ formed, then 2·𝔖⁺∇ᵀΔe_c with 𝔖 = 2∇ᵀ∇ formed (the appendix's
// (eq. 37) with the consistent factor, docs/design.md "Factor 4"), or ∇⁺Δe_c; the result unstacked
// into ΔW_co.
void OutputDense(benchmark::State& state, KronMethod kron, PinvMethod pinv, DenseForm form) {
  const int h = static_cast<int>(state.range(0));
  const Case c = MakeCase(h);
  OutputWeights dW(h, kNumJoints);
  for (auto _ : state) {
    const Eigen::MatrixXd grad = controller::literal::OutputGradient(c.eval.s, kron);
    const Eigen::VectorXd step = form == DenseForm::kSForm
                                     ? controller::literal::SFormStep(grad, c.delta_ec, 2.0, pinv)
                                     : controller::literal::MinNormStep(grad, c.delta_ec, pinv);
    dW = Eigen::Map<const Eigen::MatrixXd>(step.data(), h, kNumJoints);
    benchmark::DoNotOptimize(dW.data());
    benchmark::ClobberMemory();
  }
  const OutputWeights ref = StructuredOutput(c);
  CheckAtMost(state, "ΔW_co vs structured, h=" + std::to_string(h),
              RelativeError(Vec(dW), Vec(ref)), kTol);
  SetFlops(state, form == DenseForm::kSForm
                      ? flops::OutputLiteralSForm(h, kNumJoints, pinv == PinvMethod::kSvd)
                      : flops::OutputLiteralMinNorm(h, kNumJoints));
}

void BM_CriticOutputUpdateLiteral(benchmark::State& state) {
  OutputDense(state, KronMethod::kExplicit, PinvMethod::kCompleteOrthogonal, DenseForm::kSForm);
}
void BM_CriticOutputUpdateLiteralSvd(benchmark::State& state) {
  OutputDense(state, KronMethod::kExplicit, PinvMethod::kSvd, DenseForm::kSForm);
}
void BM_CriticOutputUpdateEigenKron(benchmark::State& state) {
  OutputDense(state, KronMethod::kEigenUnsupported, PinvMethod::kCompleteOrthogonal,
              DenseForm::kSForm);
}
void BM_CriticOutputUpdateLiteralMinNorm(benchmark::State& state) {
  OutputDense(state, KronMethod::kExplicit, PinvMethod::kCompleteOrthogonal, DenseForm::kMinNorm);
}

// ΔW_co = σ Δe_cᵀ/‖σ‖², written from zero.
void BM_CriticOutputUpdateStructured(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  const Case c = MakeCase(h);
  const CriticTolerances tol;
  CriticStep step;
  step.Reset(h);
  for (auto _ : state) {
    step.dW_out.setZero();
    controller::RealizeOutputLayer(c.eval.s, c.delta_ec, tol, &step);
    benchmark::DoNotOptimize(step.dW_out.data());
    benchmark::ClobberMemory();
  }
  CheckAtMost(state, "ΔW_co vs literal, h=" + std::to_string(h),
              RelativeError(Vec(step.dW_out), LiteralOutput(c)), kTol);
  SetFlops(state, flops::OutputStructured(h, kNumJoints));
}

// ---- input layer -----------------------------------------------------------------------------

// ∇_i = W_coᵀ diag(σ')(I_h ⊗ eᵀ) formed, then 2·𝔖_i⁺∇_iᵀΔe_c (𝔖_i = 2∇_iᵀ∇_i formed) or ∇_i⁺Δe_c.
void InputDense(benchmark::State& state, KronMethod kron, PinvMethod pinv, DenseForm form) {
  const int h = static_cast<int>(state.range(0));
  const Case c = MakeCase(h);
  InputWeights dW(kTaskDim, h);
  for (auto _ : state) {
    const Eigen::MatrixXd grad = controller::literal::InputGradient(c.critic, c.eval, c.e, kron);
    const Eigen::VectorXd step = form == DenseForm::kSForm
                                     ? controller::literal::SFormStep(grad, c.delta_ec, 2.0, pinv)
                                     : controller::literal::MinNormStep(grad, c.delta_ec, pinv);
    dW = Eigen::Map<const Eigen::MatrixXd>(step.data(), kTaskDim, h);
    benchmark::DoNotOptimize(dW.data());
    benchmark::ClobberMemory();
  }
  const InputWeights ref = StructuredInput(c);
  CheckAtMost(state, "ΔW_ci vs structured, h=" + std::to_string(h),
              RelativeError(Vec(dW), Vec(ref)), kTol);
  SetFlops(state, form == DenseForm::kSForm
                      ? flops::InputLiteralSForm(h, kNumJoints, kTaskDim, pinv == PinvMethod::kSvd)
                      : flops::InputLiteralMinNorm(h, kNumJoints, kTaskDim));
}

void BM_CriticInputUpdateLiteral(benchmark::State& state) {
  InputDense(state, KronMethod::kExplicit, PinvMethod::kCompleteOrthogonal, DenseForm::kSForm);
}
void BM_CriticInputUpdateLiteralSvd(benchmark::State& state) {
  InputDense(state, KronMethod::kExplicit, PinvMethod::kSvd, DenseForm::kSForm);
}
void BM_CriticInputUpdateEigenKron(benchmark::State& state) {
  InputDense(state, KronMethod::kEigenUnsupported, PinvMethod::kCompleteOrthogonal,
             DenseForm::kSForm);
}
void BM_CriticInputUpdateLiteralMinNorm(benchmark::State& state) {
  InputDense(state, KronMethod::kExplicit, PinvMethod::kCompleteOrthogonal, DenseForm::kMinNorm);
}

// M = W_coᵀ diag(σ') from the critic evaluation, then ΔW_ci = e (M⁺Δe_c)ᵀ/‖e‖² from zero.
void BM_CriticInputUpdateStructured(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  const Case c = MakeCase(h);
  const CriticTolerances tol;
  CriticStep step;
  step.Reset(h);
  JointsByHidden M(kNumJoints, h);
  for (auto _ : state) {
    controller::ComputeCriticM(c.critic, c.eval, &M);
    step.dW_in.setZero();
    controller::RealizeInputLayer(c.e, M, c.delta_ec, tol, &step);
    benchmark::DoNotOptimize(step.dW_in.data());
    benchmark::ClobberMemory();
  }
  CheckAtMost(state, "ΔW_ci vs literal, h=" + std::to_string(h),
              RelativeError(Vec(step.dW_in), LiteralInput(c)), kTol);
  if (step.flags != controller::kCriticOk) FailCheck(state, "unexpected critic flags");
  SetFlops(state, flops::InputStructured(h, kNumJoints, kTaskDim));
}

void HiddenSizes(benchmark::internal::Benchmark* b) { b->ArgsProduct({{6, 15, 32, 64, 128}}); }

BENCHMARK(BM_CriticOutputUpdateLiteral)->Apply(HiddenSizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CriticOutputUpdateLiteralSvd)->Apply(HiddenSizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CriticOutputUpdateEigenKron)->Apply(HiddenSizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CriticOutputUpdateLiteralMinNorm)->Apply(HiddenSizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CriticOutputUpdateStructured)->Apply(HiddenSizes);
BENCHMARK(BM_CriticInputUpdateLiteral)->Apply(HiddenSizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CriticInputUpdateLiteralSvd)->Apply(HiddenSizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CriticInputUpdateEigenKron)->Apply(HiddenSizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CriticInputUpdateLiteralMinNorm)->Apply(HiddenSizes)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CriticInputUpdateStructured)->Apply(HiddenSizes);

}  // namespace
}  // namespace lyapac::bench

int main(int argc, char** argv) { return lyapac::bench::Main(argc, argv); }
