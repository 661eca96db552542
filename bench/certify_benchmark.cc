// Throughput of the certificate (certify/certify.h): (P1) boxes/s of the branch and bound over a
// joint box of the paper-sim trajectory (the per-box interval kinematics, Weyl bound and interval
// Cholesky), and leaves/s of the independent MPFI re-check (certify/certify_check.h). The problem
// is built outside the timed loop; after it, the certificate must hold and the re-check pass
// (else the benchmark reports an error). Linked against lyapac::verify like verify_benchmark.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "certify/certify.h"
#include "certify/certify_check.h"

namespace {

using namespace lyapac;

// The filter's constants by the formulas of controller/lyapunov_filter.h (paper-sim: T = 2 ms,
// Q = 10 I, α = 1e-4, ρ_b = 5e-5 m), so the benchmark needs no controller implementation.
controller::LyapunovFilterConstants FilterConstants(const ur::UrModel& m) {
  controller::LyapunovFilterConstants k;
  k.sample_time_s = 0.002;
  k.Q = 10.0 * Matrix3d::Identity();
  k.L = k.Q.llt().matrixL();
  k.lambda_min_Q = 10.0 * (1.0 - 1e-12);
  k.lambda_max_Q = 10.0 * (1.0 + 1e-12);
  double L[6], acc = m.T_flange_tool.topRightCorner<3, 1>().norm(), H = 0.0;
  for (int j = 5; j >= 0; --j) L[j] = acc += std::fabs(m.dh[j].a_m) + std::fabs(m.dh[j].d_m);
  for (int i = 0; i < 6; ++i) {
    double row = 0.0;
    for (int j = 0; j < 6; ++j) row += L[std::max(i, j)];
    H = std::max(H, row);
  }
  k.H_m = H;
  k.c = 0.5 * k.sample_time_s * k.sample_time_s * H * std::sqrt(k.lambda_max_Q);
  k.alpha = 1e-4;
  k.ball_radius_m = 5e-5;
  k.b_floor = std::sqrt(k.lambda_min_Q) * k.ball_radius_m * (1.0 - 1e-6);
  k.margin_rel = 1e-9;
  k.margin_abs = 1e-13;
  k.qd_max_rad_s = m.qd_max_rad_s;
  return k;
}

// Args: half-width of the joint box around q = (·, −1.675, 1.1, 0.7, −0.9, ·) in units of 0.05 rad.
certify::CertifyProblem Problem(int half_width) {
  certify::CertifyProblem p;
  p.model = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  p.filter = FilterConstants(p.model);
  const double w = 0.05 * half_width;
  p.q_min_rad << 0, -1.675 - w, 1.1 - w, 0.7 - w, -0.9 - w, 0;
  p.q_max_rad << 0, -1.675 + w, 1.1 + w, 0.7 + w, -0.9 + w, 0;
  p.sigma_min_m = 0.1;
  p.error_max_m = 0.05;
  return p;
}

void BM_CertifyJointBoxes(benchmark::State& state) {
  const certify::CertifyProblem p = Problem(static_cast<int>(state.range(0)));
  certify::CertifyOptions o;
  o.joints.threads = static_cast<int>(state.range(1));
  lyapunov::Certificate c;
  long long boxes = 0;
  for (auto _ : state) {
    c = certify::Certify(p, o);
    boxes += c.joint_counts.explored;
    benchmark::DoNotOptimize(c.joint_counts.explored);
  }
  state.counters["boxes/s"] =
      benchmark::Counter(static_cast<double>(boxes), benchmark::Counter::kIsRate);
  state.counters["boxes"] = static_cast<double>(c.joint_counts.explored);
  if (!c.holds) state.SkipWithError(("the certificate does not hold: " + c.statement).c_str());
}
BENCHMARK(BM_CertifyJointBoxes)
    ->ArgsProduct({{2, 4}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_CheckLeaves(benchmark::State& state) {
  const lyapunov::Certificate c = certify::Certify(Problem(static_cast<int>(state.range(0))), {});
  certify::CheckSummary s;
  long long leaves = 0;
  for (auto _ : state) {
    s = certify::CheckCertificate(c);
    leaves += s.joint_leaves_checked + s.error_leaves_checked;
    benchmark::DoNotOptimize(s.passed);
  }
  state.counters["leaves/s"] =
      benchmark::Counter(static_cast<double>(leaves), benchmark::Counter::kIsRate);
  state.counters["leaves"] = static_cast<double>(s.joint_leaves_checked + s.error_leaves_checked);
  if (!s.passed) state.SkipWithError(("the MPFI re-check fails: " + s.FullReport()).c_str());
}
BENCHMARK(BM_CheckLeaves)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
