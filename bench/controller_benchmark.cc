// The whole actor-critic control step (KinematicController::Step: FK, Jacobian, feed-forward,
// actor, speed clamping, critic at k and k+1, the Lyapunov critic update and the actor update)
// for h = 6 and 15, closed loop along the paper's ellipse, with lyapac's fixed-size controller
// and a dynamic-size Eigen re-write of the same step (bench/dynamic_control_step.h) side by side.
// Configuration: the paper's simulation (T = 2 ms, Q = 10 I, R = 0.1 I, Ξ = 10, sigmoid, actor
// rate 0.01), the Lyapunov law realised jointly; feed-forward from the previous Jacobian, so
// that G − G_d ≠ 0 and the critic actually moves (with u_d = J(k)⁺G/T it would not, docs/design.md
// "Caveat"; the work per step is the same). Counter allocs_per_step counts malloc/calloc/realloc
// calls made by lyapac's code in the timed loop (the linker wraps them). After the loop both
// variants are run from the same start on the same inputs and must give the same command to 1e-10.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_util.h"
#include "bench/dynamic_control_step.h"
#include "bench/flops.h"
#include "controller/actor_critic.h"
#include "controller/certified.h"
#include "controller/lyapunov_filter.h"
#include "controller/trajectory.h"
#include "ur/barrier_measure.h"
#include "ur/kinematics.h"

namespace {
long g_heap_calls = 0;  // single-threaded benchmarks
}  // namespace

extern "C" {
void* __real_malloc(std::size_t);
void* __real_calloc(std::size_t, std::size_t);
void* __real_realloc(void*, std::size_t);
void* __wrap_malloc(std::size_t n) {
  ++g_heap_calls;
  return __real_malloc(n);
}
void* __wrap_calloc(std::size_t a, std::size_t b) {
  ++g_heap_calls;
  return __real_calloc(a, b);
}
void* __wrap_realloc(void* p, std::size_t n) {
  ++g_heap_calls;
  return __real_realloc(p, n);
}
}

namespace lyapac::bench {
namespace {

using controller::ActorCriticController;

constexpr double kT = 0.002;
// One period of the ellipse (2π/ω = 31.4159 s) in samples: the index wraps almost seamlessly.
constexpr int kSamples = 15708;
constexpr int kCheckSteps = 2000;
constexpr double kTol = 1e-10;

const ur::UrModel& Model() {
  static const ur::UrModel model = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  return model;
}

const std::vector<Vector3d>& Reference() {
  static const std::vector<Vector3d> x_d = [] {
    const auto ref = controller::MakeTrajectory(controller::TrajectoryOptions{});
    std::vector<Vector3d> v(kSamples + 1);
    for (int k = 0; k <= kSamples; ++k) v[k] = ref->Position(k * kT);
    return v;
  }();
  return x_d;
}

Vector6d StartQ() {
  Vector6d q;
  q << 0.1, -1.0, 1.2, -0.3, 1.2, 0.0;  // as tests/controller/alloc_test.cc
  return q;
}

std::unique_ptr<ActorCriticController> MakeController(int h) {
  controller::ActorCriticOptions opt;
  opt.hidden_units = h;
  controller::CommonOptions common;
  common.sample_time_s = kT;
  const auto ref = controller::MakeTrajectory(controller::TrajectoryOptions{});
  controller::FeedForward ff(controller::FeedForwardRule::kPreviousJacobian, Model(), *ref, kT,
                             kSamples, StartQ(), common.pinv_rel_tol);
  return std::make_unique<ActorCriticController>(Model(), common, std::move(ff), opt);
}

// Runs a fresh fixed-size controller closed loop and a fresh dynamic-size one on the same
// inputs (the fixed loop's q); compares the commands step by step and the weights at the end.
void CheckFixedEqualsDynamic(benchmark::State& state, int h) {
  auto fixed = MakeController(h);
  DynamicSizeActorCritic dyn(*fixed);
  const auto& x_d = Reference();
  controller::StepOutput out;
  Vector6d q = StartQ();
  double worst_u = 0.0, u_scale = 0.0;
  for (int k = 0; k < kCheckSteps; ++k) {
    const Eigen::VectorXd qd = q, xd = x_d[k], xdn = x_d[k + 1];
    if (fixed->Step(k, q, x_d[k], x_d[k + 1], &out) != controller::StepStatus::kOk) {
      FailCheck(state, "fixed-size step failed at k = " + std::to_string(k));
      return;
    }
    dyn.Step(qd, xd, xdn);
    worst_u = std::max(worst_u, (dyn.u() - out.u).cwiseAbs().maxCoeff());
    u_scale = std::max(u_scale, out.u.cwiseAbs().maxCoeff());
    q += kT * out.u;
  }
  const std::string at =
      " (h=" + std::to_string(h) + ", " + std::to_string(kCheckSteps) + " steps)";
  CheckAtMost(state, "command u, dynamic vs fixed" + at, worst_u / std::max(1.0, u_scale), kTol);
  CheckAtMost(state, "critic W_out, dynamic vs fixed" + at,
              RelativeError(dyn.critic_W_out(), fixed->critic().W_out), kTol);
  CheckAtMost(state, "critic W_in, dynamic vs fixed" + at,
              RelativeError(dyn.critic_W_in(), fixed->critic().W_in), kTol);
  CheckAtMost(state, "actor W_out, dynamic vs fixed" + at,
              RelativeError(dyn.actor_W_out(), fixed->actor().W_out), kTol);
  CheckAtMost(state, "actor W_in, dynamic vs fixed" + at,
              RelativeError(dyn.actor_W_in(), fixed->actor().W_in), kTol);
  // The weights above are dominated by their initial values; the critic's own increments over
  // the run (≈ 5e-6 of the weights here) are compared too. Each W += ΔW rounds at the scale of
  // W, so after N steps the two runs differ by about √N·ε·‖W‖ ≈ 1e-14‖W‖, i.e. ≈ 2e-9 of the
  // increment (measured: ≈ 1e-11): tolerance 1e-7.
  const auto fresh = MakeController(h);
  const OutputWeights dWo_fixed = fixed->critic().W_out - fresh->critic().W_out;
  const Eigen::MatrixXd dWo_dyn = dyn.critic_W_out() - fresh->critic().W_out;
  const double moved = dWo_fixed.norm() / fresh->critic().W_out.norm();
  if (!(moved > 1e-9)) {
    FailCheck(state, "the critic barely moved in the check run" + at +
                         ", so it would not test the update law");
  }
  CheckAtMost(state, "critic increment ΔW_co over the run, dynamic vs fixed" + at,
              RelativeError(dWo_dyn, dWo_fixed), 1e-7);
}

void BM_ControlStepFixed(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  auto ctl = MakeController(h);
  const auto& x_d = Reference();
  controller::StepOutput out;
  Vector6d q = StartQ();
  int k = 0;
  long not_ok = 0;
  const long heap_before = g_heap_calls;
  for (auto _ : state) {
    const controller::StepStatus st = ctl->Step(k, q, x_d[k], x_d[k + 1], &out);
    not_ok += st != controller::StepStatus::kOk;
    q += kT * out.u;
    benchmark::DoNotOptimize(q.data());
    if (++k == kSamples) k = 0;
  }
  const long heap_calls = g_heap_calls - heap_before;
  state.counters["allocs_per_step"] =
      benchmark::Counter(double(heap_calls), benchmark::Counter::kAvgIterations);
  if (not_ok > 0) FailCheck(state, std::to_string(not_ok) + " steps did not return kOk");
  if (heap_calls > 0) FailCheck(state, "the fixed-size step allocated on the heap");
  CheckFixedEqualsDynamic(state, h);
  SetFlops(state, flops::ControlStep(h));
}

void BM_ControlStepDynamic(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  auto fixed = MakeController(h);
  DynamicSizeActorCritic dyn(*fixed);
  const auto& x_d = Reference();
  Eigen::VectorXd q = StartQ();
  std::vector<Eigen::VectorXd> xd(x_d.begin(), x_d.end());
  int k = 0;
  const long heap_before = g_heap_calls;
  for (auto _ : state) {
    dyn.Step(q, xd[k], xd[k + 1]);
    q += kT * dyn.u();
    benchmark::DoNotOptimize(q.data());
    if (++k == kSamples) k = 0;
  }
  state.counters["allocs_per_step"] =
      benchmark::Counter(double(g_heap_calls - heap_before), benchmark::Counter::kAvgIterations);
  if (!dyn.u().allFinite()) FailCheck(state, "the dynamic-size step produced a non-finite command");
  CheckFixedEqualsDynamic(state, h);
  SetFlops(state, flops::ControlStep(h));
}

// The verified controller's whole step (ac-certified: FK, J, feed-forward, prior J⁺Ke, actor,
// the Lyapunov filter, critic at k and k+1 with the combined law, actor update), closed loop
// from the same start: the transient's first steps then tracking. Counters: the fraction of
// steps where the filter changed the actor's command and where its constraint bound. The second
// argument is the null-space term's gain k_σ (0: none; 2: README's hardware set-ups), whose
// eigen-solver and FK Hessian contraction the step then adds. The third (1) adds a trained
// correction (controller/trained_correction.h) whose gate is open on every step (the worst
// case: φ's 55 features and a 6 × 55 product each step), seeded weights of 1e-7 rad/s scale
// (small enough that the filter binds as often as without them: the cost is the correction's).
void BM_CertifiedStep(benchmark::State& state) {
  const int h = static_cast<int>(state.range(0));
  controller::ActorCriticOptions opt;
  opt.hidden_units = h;
  opt.critic.law = controller::CriticLaw::kCombined;
  controller::CommonOptions common;
  common.sample_time_s = kT;
  const auto ref = controller::MakeTrajectory(controller::TrajectoryOptions{});
  controller::FeedForward ff(controller::FeedForwardRule::kJacobianPinv, Model(), *ref, kT,
                             kSamples, StartQ(), common.pinv_rel_tol);
  controller::CertifiedOptions copt;
  copt.feedback_gain_1_s = 3.0;
  copt.nullspace_sigma_gain = static_cast<double>(state.range(1));
  if (state.range(2) != 0) {
    auto c = std::make_shared<controller::TrainedCorrection>();
    c->gate_low_m = 0.0;
    c->gate_high_m = 1e-12;
    c->phase_rate_rad_s = 0.2;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(-1e-7, 1e-7);
    for (int i = 0; i < c->A.size(); ++i) c->A.data()[i] = U(rng);
    copt.correction = c;
  }
  controller::CertifiedController ctl(Model(), common, std::move(ff), opt, copt,
                                      controller::CertifiedActor::kLearning);
  const auto& x_d = Reference();
  controller::StepOutput out;
  Vector6d q = StartQ();
  int k = 0;
  long not_ok = 0, active = 0, binding = 0, steps = 0;
  const long heap_before = g_heap_calls;
  for (auto _ : state) {
    not_ok += ctl.Step(k, q, x_d[k], x_d[k + 1], &out) != controller::StepStatus::kOk;
    active += (out.filter_flags & controller::kFilterActive) != 0;
    binding += (out.filter_flags & controller::kFilterConstraint) != 0;
    ++steps;
    q += kT * out.u;
    benchmark::DoNotOptimize(q.data());
    if (++k == kSamples) k = 0;
  }
  const long heap_calls = g_heap_calls - heap_before;
  state.counters["allocs_per_step"] =
      benchmark::Counter(double(heap_calls), benchmark::Counter::kAvgIterations);
  state.counters["filter_active_fraction"] = double(active) / double(std::max(1L, steps));
  state.counters["filter_binding_fraction"] = double(binding) / double(std::max(1L, steps));
  if (not_ok > 0) FailCheck(state, std::to_string(not_ok) + " steps did not return kOk");
  if (heap_calls > 0) FailCheck(state, "the certified step allocated on the heap");
}

// The filter alone where its decrease constraint binds (the root search on μ): 64 states
// of a fast actor far from the reference, cycled.
void BM_LyapunovFilterBinding(benchmark::State& state) {
  const controller::LyapunovFilter filter(Model(), kT, 10.0 * Matrix3d::Identity(),
                                          0.1 * Matrix6d::Identity(), {});
  struct Case {
    Vector6d u_hat;
    Vector3d e, G;
    Matrix36d J;
  };
  std::vector<Case> cases;
  ur::Ur10Data d(Model());
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  while (cases.size() < 64) {
    Vector6d q;
    for (int i = 0; i < 6; ++i) q[i] = 2.5 * U(rng);
    ur::ComputeKinematics(Model(), q, &d);
    Case c{Vector6d::Zero(), Vector3d(U(rng), U(rng), U(rng)) * 0.05,
           Vector3d(U(rng), U(rng), U(rng)) * 1e-4, d.J_position};
    for (int i = 0; i < 6; ++i) c.u_hat[i] = 1.5 * U(rng);
    controller::LyapunovFilterResult r;
    filter.Filter(c.u_hat, c.e, c.G, c.J, &r);
    if (r.flags & controller::kFilterConstraint) cases.push_back(c);
  }
  controller::LyapunovFilterResult r;
  size_t i = 0;
  long qp = 0;
  const long heap_before = g_heap_calls;
  for (auto _ : state) {
    const Case& c = cases[i];
    filter.Filter(c.u_hat, c.e, c.G, c.J, &r);
    qp += r.qp_solves;
    benchmark::DoNotOptimize(r.u.data());
    if (++i == cases.size()) i = 0;
  }
  state.counters["box_qps_per_call"] =
      benchmark::Counter(double(qp), benchmark::Counter::kAvgIterations);
  if (g_heap_calls - heap_before > 0) FailCheck(state, "the filter allocated on the heap");
}

// The filter where its singularity barrier binds (the search on λ around the decrease's solve,
// issue 27 S2): 64 states with h 1 % above h_min and an actor driving h down at the limits,
// cycled (the states where the barrier conflicts or is out of reach are left out).
void BM_LyapunovFilterBarrier(benchmark::State& state) {
  struct Case {
    Vector6d u_hat;
    Vector3d e;
    Matrix36d J;
    controller::BarrierState b;
    std::shared_ptr<const controller::LyapunovFilter> filter;
  };
  std::vector<Case> cases;
  ur::Ur10Data d(Model());
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  while (cases.size() < 64) {
    Vector6d q;
    for (int i = 0; i < 6; ++i) q[i] = 2.5 * U(rng);
    ur::ComputeKinematics(Model(), q, &d);
    Case c;
    c.b.h = ur::BarrierMeasure(d, &c.b.grad);
    if (c.b.h < 0.005) continue;
    controller::LyapunovFilterOptions o;
    o.barrier.enabled = true;
    o.barrier.h_min = 0.99 * c.b.h;
    o.barrier.hessian_bound = 20.0;
    c.filter = std::make_shared<controller::LyapunovFilter>(Model(), kT, Matrix3d::Identity(),
                                                            Matrix6d::Identity(), o);
    c.u_hat = -Model().qd_max_rad_s.cwiseProduct(c.b.grad.cwiseSign());
    c.e = Vector3d(U(rng), U(rng), U(rng)) * 0.05;
    c.J = d.J_position;
    controller::LyapunovFilterResult r;
    c.filter->Filter(c.u_hat, c.e, Vector3d::Zero(), c.J, &r, nullptr, &c.b);
    const auto bad = controller::kFilterBarrierConflict | controller::kFilterBarrierInfeasible;
    if ((r.flags & controller::kFilterBarrierActive) && !(r.flags & bad)) cases.push_back(c);
  }
  controller::LyapunovFilterResult r;
  size_t i = 0;
  long qp = 0;
  const long heap_before = g_heap_calls;
  for (auto _ : state) {
    const Case& c = cases[i];
    c.filter->Filter(c.u_hat, c.e, Vector3d::Zero(), c.J, &r, nullptr, &c.b);
    qp += r.qp_solves;
    benchmark::DoNotOptimize(r.u.data());
    if (++i == cases.size()) i = 0;
  }
  state.counters["box_qps_per_call"] =
      benchmark::Counter(double(qp), benchmark::Counter::kAvgIterations);
  if (g_heap_calls - heap_before > 0) FailCheck(state, "the barrier allocated on the heap");
}

BENCHMARK(BM_ControlStepFixed)->ArgsProduct({{6, 15}});
BENCHMARK(BM_CertifiedStep)->ArgsProduct({{6, 15}, {0, 2}, {0, 1}});
BENCHMARK(BM_LyapunovFilterBinding);
BENCHMARK(BM_LyapunovFilterBarrier);
BENCHMARK(BM_ControlStepDynamic)->ArgsProduct({{6, 15}});

}  // namespace
}  // namespace lyapac::bench

int main(int argc, char** argv) { return lyapac::bench::Main(argc, argv); }
