// The singularity barrier of the Lyapunov filter (controller/lyapunov_filter.h BarrierOptions,
// issue 27 item 3, docs/studies/issue-27-barrier §2): bit-identical where it does not bind, the
// true plant's h kept at (1 − γ)h + γh_min where it does, the R-nearest such command, and the
// infeasible, conflict and bad-option cases.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

#include "controller/lyapunov_filter.h"
#include "ur/actuator.h"
#include "ur/barrier_measure.h"
#include "ur/kinematics.h"
#include "ur/model.h"

namespace lyapac::controller {
namespace {

constexpr double kT = 0.002;

struct At {
  Vector6d q;
  Matrix36d J;
  BarrierState b;
};

At Evaluate(const ur::UrModel& m, const Vector6d& q) {
  ur::Ur10Data d(m);
  ur::ComputeKinematics(m, q, &d);
  At a;
  a.q = q;
  a.J = d.J_position;
  a.b.h = ur::BarrierMeasure(d, &a.b.grad);
  return a;
}

// ‖D²h(q)‖₂ by central differences of the analytic gradient (step 1e-5 rad).
double HessianNorm(const ur::UrModel& m, const Vector6d& q) {
  Matrix6d H;
  for (int i = 0; i < 6; ++i) {
    Vector6d dq = Vector6d::Zero();
    dq[i] = 1e-5;
    H.col(i) = (Evaluate(m, q + dq).b.grad - Evaluate(m, q - dq).b.grad) / 2e-5;
  }
  const Matrix6d S = 0.5 * (H + H.transpose());
  return Eigen::SelfAdjointEigenSolver<Matrix6d>(S).eigenvalues().cwiseAbs().maxCoeff();
}

// A configuration away from the singularities (h ≥ 0.005, σ_min ≥ 0.07).
Vector6d RegularQ(const ur::UrModel& m, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  for (;;) {
    Vector6d q;
    for (int i = 0; i < 6; ++i) q[i] = u(*rng);
    if (Evaluate(m, q).b.h >= 0.005) return q;
  }
}

LyapunovFilterOptions Options(double h_min, double gamma, double K) {
  LyapunovFilterOptions o;
  o.barrier.enabled = true;
  o.barrier.h_min = h_min;
  o.barrier.gamma = gamma;
  o.barrier.hessian_bound = K;
  return o;
}

double Objective(const Vector6d& v, const Vector6d& u_hat) {
  return 0.5 * (v - u_hat).squaredNorm();  // R = I
}

// Where b ≥ 0 already holds at the command without the barrier, the command is that one, bit
// for bit (u, u_plant, flags, g, μ); where it does not, the barrier binds and says so. (At
// h ≈ 0.002 an actor at the speed limits can lower h by more than γ(h − h_min) in one step, so
// the barrier binds far above h_min too: γ bounds the approach rate.)
TEST(BarrierFilter, WhereItDoesNotBindTheCommandIsTheFiltersBitForBit) {
  const ur::UrModel m = ur::MakeUr10();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const LyapunovFilter plain(m, kT, Matrix3d::Identity(), Matrix6d::Identity(), {});
  const LyapunovFilter barred(m, kT, Matrix3d::Identity(), Matrix6d::Identity(),
                              Options(1e-5, 0.2, 20.0));
  int compared = 0, binding = 0;
  for (int n = 0; n < 300; ++n) {
    const At a = Evaluate(m, RegularQ(m, &rng));
    Vector6d u_hat;
    for (int i = 0; i < 6; ++i) u_hat[i] = 1.5 * m.qd_max_rad_s[i] * u(rng);
    const Vector3d e(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng));
    const Vector3d G(1e-4 * u(rng), 1e-4 * u(rng), 0.0);
    LyapunovFilterResult p, b;
    plain.Filter(u_hat, e, G, a.J, &p);
    barred.Filter(u_hat, e, G, a.J, &b, nullptr, &a.b);
    if (barred.BarrierConstraint(p.u_plant, a.b) < 0.0) {
      EXPECT_TRUE(b.flags & (kFilterBarrierActive | kFilterBarrierConflict)) << n;
      ++binding;
      continue;
    }
    EXPECT_EQ(b.barrier, barred.BarrierConstraint(p.u_plant, a.b));
    EXPECT_EQ(b.u, p.u);
    EXPECT_EQ(b.u_plant, p.u_plant);
    EXPECT_EQ(b.flags, p.flags);
    EXPECT_EQ(b.g, p.g);
    EXPECT_EQ(b.mu, p.mu);
    EXPECT_EQ(b.lambda, 0.0);
    ++compared;
  }
  EXPECT_GE(compared, 100);
  EXPECT_GE(binding, 3);
}

// h 1 % above h_min and an actor that drives h down at the speed limits: without the barrier
// the true plant's h falls below h_min on many states; with it, the command meets g ≤ 0 and b ≥ 0
// (b written out in the test) and
// h(q + T u) ≥ (1 − γ)h + γh_min on every state where the test's K bounds ‖D²h‖ (checked at
// both ends of the step, with a factor 2 to spare), and no feasible perturbation of it is nearer
// to û (the barrier's solution is the R-nearest point of B ∩ {g ≤ 0} ∩ {b ≥ 0}, locally).
TEST(BarrierFilter, TheTruePlantsHStaysAboveTheThreshold) {
  const ur::UrModel m = ur::MakeUr10();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double K = 20.0, gamma = 0.2;
  int active = 0, below_without = 0, states = 0;
  for (int n = 0; n < 200; ++n) {
    const At a = Evaluate(m, RegularQ(m, &rng));
    const double h_min = a.b.h * (1.0 - 1e-2);
    const LyapunovFilter plain(m, kT, Matrix3d::Identity(), Matrix6d::Identity(), {});
    const LyapunovFilter barred(m, kT, Matrix3d::Identity(), Matrix6d::Identity(),
                                Options(h_min, gamma, K));
    Vector6d u_hat = -m.qd_max_rad_s.cwiseProduct(a.b.grad.cwiseSign());
    const Vector3d e(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
    const Vector3d G = Vector3d::Zero();
    LyapunovFilterResult p, b;
    plain.Filter(u_hat, e, G, a.J, &p);
    barred.Filter(u_hat, e, G, a.J, &b, nullptr, &a.b);
    if (b.flags & (kFilterBarrierConflict | kFilterBarrierInfeasible)) continue;
    ASSERT_LE(HessianNorm(m, a.q), 0.5 * K) << "the test's K does not bound D²h here";
    ASSERT_LE(HessianNorm(m, a.q + kT * b.u_plant), 0.5 * K);
    ++states;
    if (Evaluate(m, a.q + kT * p.u_plant).b.h < h_min) ++below_without;
    if (b.flags & kFilterBarrierActive) ++active;
    EXPECT_LE(b.g, 0.0) << n;
    EXPECT_GE(b.barrier, 0.0) << n;
    // b written out here (exact actuator: w̄ = 0, no grid; m_h = 1e-13 + 1e-9 h).
    const double b_here = kT * a.b.grad.dot(b.u_plant) -
                          0.5 * K * kT * kT * b.u_plant.squaredNorm() + gamma * (a.b.h - h_min) -
                          (1e-13 + 1e-9 * a.b.h);
    EXPECT_GE(b_here, 0.0) << n;
    const double h_next = Evaluate(m, a.q + kT * b.u_plant).b.h;
    EXPECT_GE(h_next, (1.0 - gamma) * a.b.h + gamma * h_min) << n;
    // Local optimality: 200 feasible perturbations are no nearer to û.
    const double best = Objective(b.u_plant, u_hat);
    for (int t = 0; t < 200; ++t) {
      Vector6d v = b.u_plant;
      for (int i = 0; i < 6; ++i) v[i] += 1e-3 * u(rng);
      if ((v.cwiseAbs().array() > m.qd_max_rad_s.array()).any()) continue;
      if (barred.Constraint(v, e, G, a.J) > 0.0 || barred.BarrierConstraint(v, a.b) < 0.0) continue;
      EXPECT_GE(Objective(v, u_hat), best * (1.0 - 1e-9)) << n << ", perturbation " << t;
    }
  }
  EXPECT_GE(states, 150);
  EXPECT_GE(active, states / 2) << "the actor was meant to push h down";
  EXPECT_GE(below_without, states / 4) << "without the barrier h was meant to fall below h_min";
}

// Behind ur-e-series' actuator (speedj's ramp, a latency of one period, the grid, W): the command
// as sent, its ramp's average v and every corner of the residual box |w_j| ≤ w̄ keep
// h(q + T v + w) ≥ (1 − γ)h + γh_min (the w̄ and grid terms of r at work).
TEST(BarrierFilter, BehindARampingActuatorEveryResidualCornerKeepsTheBarrier) {
  const ur::UrModel m = ur::MakeUr10e();
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double gamma = 0.2;
  int active = 0, checked = 0;
  for (int n = 0; n < 100; ++n) {
    const At a = Evaluate(m, RegularQ(m, &rng));
    // h − h_min = 2e-4 ‖∇h‖₁ and the last command drifting h down by 1.5 γ of it per step: the
    // rate box (±a_c T = ±0.03 rad/s) leaves room to turn h back, 0.03 T ‖∇h‖₁ > 0.5 γ (h − h_min).
    const double g1 = a.b.grad.lpNorm<1>();
    // K just above ‖D²h‖ here (checked at the step's end too), so that the w̄ and grid terms of r
    // are what the corners rest on, not a loose K.
    const double K = 1.2 * HessianNorm(m, a.q);
    LyapunovFilterOptions o = Options(a.b.h - 2e-4 * g1, gamma, K);
    o.actuator = ur::ActuatorPreset("ur-e-series");
    o.command_accel_rad_s2 = 15.0;
    const LyapunovFilter f(m, kT, Matrix3d::Identity(), Matrix6d::Identity(), o);
    ASSERT_TRUE(f.RampAware());
    const double w = f.constants().residual_bound_rad;
    ASSERT_GT(w, 0.0);
    const Vector6d u_prev = -(1.5 * gamma * 2e-4 / kT) * a.b.grad.cwiseSign();
    const Vector6d u_hat = u_prev - 2.0 * a.b.grad.cwiseSign();
    const Vector3d e(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng));
    LyapunovFilterResult r;
    f.Filter(u_hat, e, Vector3d::Zero(), a.J, &r, &u_prev, &a.b);
    if (r.flags & (kFilterBarrierConflict | kFilterBarrierInfeasible)) continue;
    if (r.flags & kFilterBarrierActive) ++active;
    ASSERT_LE(HessianNorm(m, a.q + kT * r.u_plant), K);
    EXPECT_GE(r.barrier, 0.0) << n;
    const double floor = (1.0 - gamma) * a.b.h + gamma * o.barrier.h_min;
    for (int corner = 0; corner < 64; ++corner) {
      Vector6d dq = kT * r.u_plant;
      for (int j = 0; j < 6; ++j) dq[j] += ((corner >> j) & 1) ? w : -w;
      EXPECT_GE(Evaluate(m, a.q + dq).b.h, floor) << n << ", corner " << corner;
    }
    ++checked;
  }
  EXPECT_GE(checked, 50);
  EXPECT_GE(active, checked / 2);
}

// h_min above anything one step can reach (γ = 1, h_min = 1.5 h): no command keeps the
// barrier; the filter sends the barrier's maximiser over the box and says so.
TEST(BarrierFilter, AThresholdOutOfReachIsFlaggedAndTheBarriersMaximiserSent) {
  const ur::UrModel m = ur::MakeUr10();
  std::mt19937_64 rng(13);
  const At a = Evaluate(m, RegularQ(m, &rng));
  const double K = 20.0;
  const LyapunovFilter f(m, kT, Matrix3d::Identity(), Matrix6d::Identity(),
                         Options(1.5 * a.b.h, 1.0, K));
  LyapunovFilterResult r;
  f.Filter(Vector6d::Zero(), Vector3d(0.01, 0.0, 0.0), Vector3d::Zero(), a.J, &r, nullptr, &a.b);
  EXPECT_TRUE(r.flags & kFilterBarrierInfeasible);
  EXPECT_LT(r.barrier, 0.0);
  const Vector6d v_b = (a.b.grad / (K * kT)).cwiseMax(-m.qd_max_rad_s).cwiseMin(m.qd_max_rad_s);
  EXPECT_EQ(r.u, v_b);
}

// The barrier needs the step's maximiser v_b, whose task motion J v_b moves the TCP away
// from the reference (e opposite to it, 0.5 m): no command meets both; the barrier wins, the
// decrease is not met and the filter flags the conflict and the infeasible decrease.
TEST(BarrierFilter, AConflictWithTheDecreaseGoesToTheBarrier) {
  const ur::UrModel m = ur::MakeUr10();
  std::mt19937_64 rng(17);
  const double K = 20.0;
  int conflicts = 0;
  for (int n = 0; n < 20; ++n) {
    const At a = Evaluate(m, RegularQ(m, &rng));
    const Vector6d v_b = (a.b.grad / (K * kT)).cwiseMax(-m.qd_max_rad_s).cwiseMin(m.qd_max_rad_s);
    const Vector3d task = a.J * v_b;
    if (task.norm() < 1e-3) continue;
    // b at v_b with h_min = h: T∇hᵀv_b − ½KT²‖v_b‖² − m_h; ask for 90 % of it with γ = 1.
    const double b_max =
        kT * a.b.grad.dot(v_b) - 0.5 * K * kT * kT * v_b.squaredNorm() - 1e-13 - 1e-9 * a.b.h;
    if (!(b_max > 0.0)) continue;
    const double h_min = a.b.h + 0.9 * b_max;
    const LyapunovFilter f(m, kT, Matrix3d::Identity(), Matrix6d::Identity(),
                           Options(h_min, 1.0, K));
    const Vector3d e = -0.5 * task.normalized();
    LyapunovFilterResult r;
    f.Filter(Vector6d::Zero(), e, Vector3d::Zero(), a.J, &r, nullptr, &a.b);
    if (!(r.flags & kFilterBarrierConflict)) continue;
    ++conflicts;
    EXPECT_TRUE(r.flags & kFilterInfeasible);
    EXPECT_GT(r.g, 0.0);
    EXPECT_GE(r.barrier, 0.0);
    EXPECT_EQ(r.u, v_b);
  }
  EXPECT_GE(conflicts, 5);
}

TEST(BarrierFilter, BadOptionsAreRefusedNamingTheField) {
  const ur::UrModel m = ur::MakeUr10();
  const auto refused = [&](const LyapunovFilterOptions& o, const std::string& field) {
    try {
      LyapunovFilter(m, kT, Matrix3d::Identity(), Matrix6d::Identity(), o);
      ADD_FAILURE() << field << ": no throw";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("ac_certified.barrier_" + field), std::string::npos)
          << e.what();
    }
  };
  refused(Options(0.0, 0.2, 1.0), "h_min");
  refused(Options(std::nan(""), 0.2, 1.0), "h_min");
  refused(Options(1e-3, 0.0, 1.0), "gamma");
  refused(Options(1e-3, 1.5, 1.0), "gamma");
  refused(Options(1e-3, 0.2, 0.0), "hessian_bound");
  LyapunovFilterOptions o = Options(1e-3, 0.2, 1.0);
  o.barrier.margin_rel = -1.0;
  refused(o, "margin");
  o.barrier.enabled = false;  // off: its fields are not read
  EXPECT_NO_THROW(LyapunovFilter(m, kT, Matrix3d::Identity(), Matrix6d::Identity(), o));
}

}  // namespace
}  // namespace lyapac::controller
