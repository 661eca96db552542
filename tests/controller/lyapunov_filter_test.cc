// The one-step Lyapunov filter of ac-certified (controller/lyapunov_filter.h): exact solution
// against a dense reference solve (NLopt SLSQP), its KKT conditions, the speed limits, the
// true-plant decrease it guarantees, the infeasible case and bad input.
#include "controller/lyapunov_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlopt.hpp>
#include <random>
#include <stdexcept>
#include <vector>

#include "controller/linalg.h"
#include "ur/actuator.h"
#include "ur/kinematics.h"

namespace lyapac::controller {
namespace {

struct State {
  Vector6d q, u_hat;
  Vector3d e, G;
  Matrix36d J;
};

// A random state: q in the joint box, e up to 0.3 m, G a reference step up to 0.1 m/s · T,
// the actor's command anywhere in ±2·limits.
State RandomState(const ur::UrModel& m, std::mt19937_64* rng, double T) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  State s;
  for (int i = 0; i < 6; ++i) s.q[i] = 3.0 * U(*rng);
  ur::Ur10Data d(m);
  ur::ComputeKinematics(m, s.q, &d);
  s.J = d.J_position;
  const double scale = std::pow(10.0, -4.0 * (0.5 + 0.5 * U(*rng)));  // 1e-4 .. 1
  for (int i = 0; i < 3; ++i) s.e[i] = 0.3 * scale * U(*rng);
  for (int i = 0; i < 3; ++i) s.G[i] = 0.1 * T * U(*rng);
  for (int i = 0; i < 6; ++i) s.u_hat[i] = 2.0 * m.qd_max_rad_s[i] * U(*rng);
  return s;
}

struct Reference {
  Vector6d u;
  double objective;
};

// Dense reference: min ½(u − û)ᵀR(u − û) s.t. box and g(u) ≤ 0, NLopt SLSQP from the
// filter's own phase-I point (feasible) with tight tolerances.
Reference DenseSolve(const LyapunovFilter& f, const Matrix6d& R, const State& s,
                     const Vector6d& start, const Vector6d* box_lo = nullptr,
                     const Vector6d* box_hi = nullptr) {
  struct Data {
    const LyapunovFilter* f;
    const Matrix6d* R;
    const State* s;
  } data{&f, &R, &s};
  nlopt::opt opt(nlopt::LD_SLSQP, 6);
  const Vector6d hi = box_hi ? *box_hi : f.constants().qd_max_rad_s;
  const Vector6d lo = box_lo ? *box_lo : Vector6d(-f.constants().qd_max_rad_s);
  opt.set_lower_bounds(std::vector<double>(lo.data(), lo.data() + 6));
  opt.set_upper_bounds(std::vector<double>(hi.data(), hi.data() + 6));
  opt.set_min_objective(
      [](const std::vector<double>& x, std::vector<double>& grad, void* p) {
        const auto* d = static_cast<Data*>(p);
        const Vector6d u = Eigen::Map<const Vector6d>(x.data());
        const Vector6d r = *d->R * (u - d->s->u_hat);
        if (!grad.empty()) Eigen::Map<Vector6d>(grad.data()) = r;
        return 0.5 * (u - d->s->u_hat).dot(r);
      },
      &data);
  opt.add_inequality_constraint(
      [](const std::vector<double>& x, std::vector<double>& grad, void* p) {
        const auto* d = static_cast<Data*>(p);
        const Vector6d u = Eigen::Map<const Vector6d>(x.data());
        const double g = d->f->Constraint(u, d->s->e, d->s->G, d->s->J);
        if (!grad.empty()) {
          for (int i = 0; i < 6; ++i) {  // central differences of a quadratic: exact up to rounding
            Vector6d a = u, b = u;
            const double h = 1e-6;
            a[i] += h;
            b[i] -= h;
            grad[i] = (d->f->Constraint(a, d->s->e, d->s->G, d->s->J) -
                       d->f->Constraint(b, d->s->e, d->s->G, d->s->J)) /
                      (2 * h);
          }
        }
        return g;
      },
      &data, 0.0);
  opt.set_xtol_rel(1e-14);
  opt.set_ftol_abs(1e-20);
  opt.set_maxeval(20000);
  std::vector<double> x(start.data(), start.data() + 6);
  double value = 0.0;
  try {
    opt.optimize(x, value);
  } catch (const nlopt::roundoff_limited&) {
  }
  return {Eigen::Map<const Vector6d>(x.data()), value};
}

class FilterTest : public ::testing::Test {
 protected:
  ur::UrModel model_ = ur::MakeUr10();
  double T_ = 0.002;
  Matrix3d Q_ = 10.0 * Matrix3d::Identity();
  Matrix6d R_ = 0.1 * Matrix6d::Identity();
  // The true plant's next error for the state s and the command u: e(k+1) = x_d(k+1) − f(q + T u),
  // the FK at the next state, not the model.
  Vector3d TrueNextError(const State& s, const Vector6d& u) const {
    ur::Ur10Data d(model_), d1(model_);
    ur::ComputeKinematics(model_, s.q, &d);
    ur::ComputeForwardKinematics(model_, s.q + T_ * u, &d1);
    return d.p_BE + s.e + s.G - d1.p_BE;
  }
};

TEST_F(FilterTest, OutputIsWithinTheLimitsAndMeetsTheConstraintWhenFeasible) {
  const LyapunovFilter f(model_, T_, Q_, R_, LyapunovFilterOptions{});
  std::mt19937_64 rng(3);
  int feasible = 0, infeasible = 0;
  for (int n = 0; n < 2000; ++n) {
    const State s = RandomState(model_, &rng, T_);
    LyapunovFilterResult r;
    f.Filter(s.u_hat, s.e, s.G, s.J, &r);
    for (int i = 0; i < 6; ++i) ASSERT_LE(std::abs(r.u[i]), model_.qd_max_rad_s[i]) << n;
    if (r.flags & kFilterInfeasible) {
      ++infeasible;
      continue;
    }
    ++feasible;
    ASSERT_LE(f.Constraint(r.u, s.e, s.G, s.J), 0.0) << n;
    ASSERT_EQ(r.g, f.Constraint(r.u, s.e, s.G, s.J));
  }
  EXPECT_GT(feasible, 1000);
  RecordProperty("infeasible", infeasible);
}

TEST_F(FilterTest, MatchesADenseReferenceSolveAndSatisfiesKkt) {
  // Against SLSQP from the same feasible start: the filter's objective is never worse than the
  // reference's by more than 1e-9 relative, and its solution agrees to 1e-6 where the
  // reference converged; the KKT residual R(u − û) + ½μ∇g + ν = 0 (ν the box multipliers, of
  // the right signs) is checked independently of both solvers.
  const LyapunovFilter f(model_, T_, Q_, R_, LyapunovFilterOptions{});
  std::mt19937_64 rng(11);
  int compared = 0, reference_feasible = 0;
  for (int n = 0; n < 400 && compared < 60; ++n) {
    State s = RandomState(model_, &rng, T_);
    LyapunovFilterResult r;
    f.Filter(s.u_hat, s.e, s.G, s.J, &r);
    if (!(r.flags & kFilterConstraint)) continue;
    ++compared;
    const double obj = 0.5 * (r.u - s.u_hat).dot(R_ * (r.u - s.u_hat));
    // The reference starts from the clamped û (infeasible: the constraint binds) and is
    // compared where it ends feasible.
    const Vector6d start = s.u_hat.cwiseMax(-model_.qd_max_rad_s).cwiseMin(model_.qd_max_rad_s);
    const Reference ref = DenseSolve(f, R_, s, start);
    if (f.Constraint(ref.u, s.e, s.G, s.J) <= 1e-12 * r.beta * r.beta) {
      ++reference_feasible;
      EXPECT_LE(obj, ref.objective * (1.0 + 1e-9) + 1e-15) << n;
      EXPECT_LT((r.u - ref.u).lpNorm<Eigen::Infinity>(), 1e-6) << n;
    }
    // KKT: stationarity on the free joints, sign conditions on the bound ones.
    Vector6d grad_g;
    for (int i = 0; i < 6; ++i) {
      Vector6d a = r.u, b = r.u;
      a[i] += 1e-6;
      b[i] -= 1e-6;
      grad_g[i] = (f.Constraint(a, s.e, s.G, s.J) - f.Constraint(b, s.e, s.G, s.J)) / 2e-6;
    }
    const Vector6d stat = R_ * (r.u - s.u_hat) + 0.5 * r.mu * grad_g;
    for (int i = 0; i < 6; ++i) {
      const double lim = model_.qd_max_rad_s[i];
      if (r.u[i] >= lim) {
        EXPECT_LE(stat[i], 1e-7) << n << " joint " << i;  // ν_i = −stat ≥ 0 at the upper bound
      } else if (r.u[i] <= -lim) {
        EXPECT_GE(stat[i], -1e-7) << n << " joint " << i;
      } else {
        EXPECT_NEAR(stat[i], 0.0, 1e-7 * (1.0 + r.mu)) << n << " joint " << i;
      }
    }
    EXPECT_NEAR(r.g, 0.0, 1e-10 * r.beta * r.beta + 1e-18) << n;  // active constraint
  }
  EXPECT_GE(compared, 30);
  EXPECT_GE(reference_feasible, 25);
}

// With the last command u_prev and a rate limit a_c, the box is the limits ∩ u_prev ± a_c T
// (the residual bound W rests on it): the output stays in it, meets g ≤ 0 when feasible, and
// is the optimum over that box (SLSQP on the same box, as above). With the ideal actuator the
// ramp is modelled: the average speed the filter evaluates (u_plant) is the ramp's average for
// the command sent and moves by at most a_c T + 2q (the grid moves the average by ≤ 2q); the
// command itself by at most m(ρ) + q, m(ρ) = aT(1 − √(1 − 2ρ/(aT))), within the limits.
TEST_F(FilterTest, WithTheLastCommandTheRateBoxIsPartOfTheBox) {
  LyapunovFilterOptions o;
  o.ball_radius_m = 1e-4;
  o.command_accel_rad_s2 = 10.0;
  const double step = o.command_accel_rad_s2 * T_;
  const LyapunovFilter exact(model_, T_, Q_, R_, o);
  o.actuator = ur::ActuatorPreset("ideal");
  const LyapunovFilter wire(model_, T_, Q_, R_, o);
  ASSERT_TRUE(wire.RampAware());
  const double aT = o.actuator.accel_rad_s2 * T_;
  const double m_rho = aT * (1.0 - std::sqrt(1.0 - 2.0 * step / aT));
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int compared = 0, feasible = 0, infeasible = 0;
  for (int n = 0; n < 8000; ++n) {
    const State s = RandomState(model_, &rng, T_);
    Vector6d u_prev;
    for (int i = 0; i < 6; ++i) u_prev[i] = model_.qd_max_rad_s[i] * U(rng);
    const Vector6d lo = (u_prev - Vector6d::Constant(step)).cwiseMax(-model_.qd_max_rad_s);
    const Vector6d hi = (u_prev + Vector6d::Constant(step)).cwiseMin(model_.qd_max_rad_s);
    LyapunovFilterResult r, w;
    exact.Filter(s.u_hat, s.e, s.G, s.J, &r, &u_prev);
    wire.Filter(s.u_hat, s.e, s.G, s.J, &w, &u_prev);
    for (int i = 0; i < 6; ++i) {
      ASSERT_GE(r.u[i], lo[i]) << n;
      ASSERT_LE(r.u[i], hi[i]) << n;
      ASSERT_LE(std::abs(w.u_plant[i] - u_prev[i]), step + 2e-6 + 1e-15) << n;
      ASSERT_LE(std::abs(w.u[i] - u_prev[i]), m_rho + 1e-6 + 1e-15) << n;
      ASSERT_LE(std::abs(w.u[i]), model_.qd_max_rad_s[i]) << n;
    }
    const Vector6d avg = ur::AverageSpeedOfRamp(u_prev, w.u, o.actuator.accel_rad_s2, T_);
    ASSERT_EQ((avg - w.u_plant).cwiseAbs().maxCoeff(), 0.0) << n;
    // The simulator's own integration of the ramp (ur-sim's, ur::ActuatorSim's) moves the joints
    // by T u_plant: what the filter evaluates is what the arm does (to the rounding, 1e-15 rad).
    Vector6d c1, v1, disp;
    ur::IntegrateActuatorPeriod(o.actuator.accel_rad_s2, 0.0, u_prev, u_prev, w.u, T_, &c1, &v1,
                                &disp);
    ASSERT_LE((disp - T_ * w.u_plant).cwiseAbs().maxCoeff(), 1e-15) << n;
    if (r.flags & kFilterInfeasible) {
      ++infeasible;
      continue;
    }
    ++feasible;
    ASSERT_LE(exact.Constraint(r.u, s.e, s.G, s.J), 0.0) << n;
    if (!(w.flags & kFilterInfeasible)) ASSERT_LE(w.g, 0.0) << n;
    if (!(r.flags & kFilterConstraint) || compared >= 40) continue;
    const Vector6d start = s.u_hat.cwiseMax(lo).cwiseMin(hi);
    const Reference ref = DenseSolve(exact, R_, s, start, &lo, &hi);
    if (exact.Constraint(ref.u, s.e, s.G, s.J) <= 1e-12 * r.beta * r.beta) {
      ++compared;
      const double obj = 0.5 * (r.u - s.u_hat).dot(R_ * (r.u - s.u_hat));
      EXPECT_LE(obj, ref.objective * (1.0 + 1e-9) + 1e-15) << n;
    }
  }
  EXPECT_GE(compared, 20);
  EXPECT_GT(feasible, 1500);
  EXPECT_GT(infeasible, 0);  // a random u_prev far from what the state needs
  RecordProperty("infeasible", infeasible);
}

TEST_F(FilterTest, TruePlantDecreasesOutsideTheBall) {
  // V(e(k+1)) with e(k+1) = x_d(k+1) − f(q + T u): the FK at the next state, not the model.
  const LyapunovFilter f(model_, T_, Q_, R_, LyapunovFilterOptions{});
  const auto& k = f.constants();
  std::mt19937_64 rng(5);
  int checked = 0;
  for (int n = 0; n < 3000; ++n) {
    const State s = RandomState(model_, &rng, T_);
    LyapunovFilterResult r;
    f.Filter(s.u_hat, s.e, s.G, s.J, &r);
    if (r.flags & kFilterInfeasible) continue;
    ++checked;
    const Vector3d e1 = TrueNextError(s, r.u);
    const double V0 = 0.5 * s.e.dot(Q_ * s.e), V1 = 0.5 * e1.dot(Q_ * e1);
    const double bound = std::max((1.0 - k.alpha) * V0, 0.5 * k.b_floor * k.b_floor);
    ASSERT_LE(V1, bound * (1.0 + 1e-12)) << n;
    if (s.e.norm() >= k.ball_radius_m) ASSERT_LT(V1, V0) << n;
  }
  EXPECT_GT(checked, 1500);
}

// With a decrease cap and a large α: the true plant's y(k+1) stays within b(y) = max(√(1 − α) y,
// y − δ, b_f) (its bound written out here, not RequiredBound), and the cap binds somewhere: on
// some state y − δ is the largest term, where the factor alone (α = 0.5) would ask more. The
// constant is δ = T √λ_min v_cap.
TEST_F(FilterTest, WithADecreaseCapTheTruePlantStaysWithinTheCappedBound) {
  LyapunovFilterOptions o;
  o.alpha = 0.5;
  o.decrease_cap_m_s = 0.05;
  const LyapunovFilter f(model_, T_, Q_, R_, o);
  const auto& k = f.constants();
  EXPECT_DOUBLE_EQ(k.decrease_step, T_ * std::sqrt(k.lambda_min_Q) * 0.05);
  std::mt19937_64 rng(5);
  int checked = 0, capped = 0;
  for (int n = 0; n < 3000; ++n) {
    const State s = RandomState(model_, &rng, T_);
    LyapunovFilterResult r;
    f.Filter(s.u_hat, s.e, s.G, s.J, &r);
    if (r.flags & kFilterInfeasible) continue;
    ++checked;
    const Vector3d e1 = TrueNextError(s, r.u);
    const double y0 = (k.L.transpose() * s.e).norm(), y1 = (k.L.transpose() * e1).norm();
    const double b = std::max({std::sqrt(1.0 - k.alpha) * y0, y0 - k.decrease_step, k.b_floor});
    EXPECT_EQ(RequiredBound(k, y0), b) << n;
    if (y0 - k.decrease_step > std::sqrt(1.0 - k.alpha) * y0) ++capped;
    ASSERT_LE(y1, b * (1.0 + 1e-12)) << n;
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(capped, 100);
}

TEST_F(FilterTest, WithoutTheRemainderTheTruePlantCanIncrease) {
  // The broken filter (c = 0) trusts the linear model: at the ball's level with a fast arm,
  // the FK remainder makes the true V exceed the bound for some state.
  LyapunovFilterOptions o;
  o.include_remainder = false;
  const LyapunovFilter f(model_, T_, Q_, R_, o);
  EXPECT_EQ(f.constants().c, 0.0);
  std::mt19937_64 rng(7);
  ur::Ur10Data d(model_), d1(model_);
  int above = 0;
  for (int n = 0; n < 3000 && above == 0; ++n) {
    State s = RandomState(model_, &rng, T_);
    s.e = s.e.normalized() * 2.0 * o.ball_radius_m;
    for (int i = 0; i < 6; ++i) s.u_hat[i] = model_.qd_max_rad_s[i] * (i % 2 ? 1.0 : -1.0);
    LyapunovFilterResult r;
    f.Filter(s.u_hat, s.e, s.G, s.J, &r);
    if (r.flags & kFilterInfeasible) continue;
    ur::ComputeKinematics(model_, s.q, &d);
    ur::ComputeForwardKinematics(model_, s.q + T_ * r.u, &d1);
    const Vector3d e1 = d.p_BE + s.e + s.G - d1.p_BE;
    if (e1.dot(Q_ * e1) > (1.0 - o.alpha) * s.e.dot(Q_ * s.e)) ++above;
  }
  EXPECT_GT(above, 0);
}

TEST_F(FilterTest, InfeasibleStateIsFlaggedAndStaysWithinTheLimits) {
  // A reference step of 0.1 m in 2 ms (50 m/s) is beyond any command within the limits.
  const LyapunovFilter f(model_, T_, Q_, R_, LyapunovFilterOptions{});
  ur::Ur10Data d(model_);
  Vector6d q;
  q << 0.1, -1.0, 1.2, -0.3, 1.2, 0.0;
  ur::ComputeKinematics(model_, q, &d);
  LyapunovFilterResult r;
  f.Filter(Vector6d::Zero(), Vector3d(0.01, 0, 0), Vector3d(0.1, 0, 0), d.J_position, &r);
  EXPECT_TRUE(r.flags & kFilterInfeasible);
  EXPECT_GT(r.g, 0.0);
  for (int i = 0; i < 6; ++i) EXPECT_LE(std::abs(r.u[i]), model_.qd_max_rad_s[i]);
  // It is the least g over the box: no vertex of a small neighbourhood does better.
  for (int i = 0; i < 6; ++i) {
    for (double h : {-1e-4, 1e-4}) {
      Vector6d v = r.u;
      v[i] = std::clamp(v[i] + h, -model_.qd_max_rad_s[i], model_.qd_max_rad_s[i]);
      EXPECT_GE(f.Constraint(v, Vector3d(0.01, 0, 0), Vector3d(0.1, 0, 0), d.J_position),
                r.g - 1e-12);
    }
  }
}

TEST_F(FilterTest, KeepsAnAdmissibleActorCommandUnchanged) {
  const LyapunovFilter f(model_, T_, Q_, R_, LyapunovFilterOptions{});
  ur::Ur10Data d(model_);
  Vector6d q;
  q << 0.1, -1.0, 1.2, -0.3, 1.2, 0.0;
  ur::ComputeKinematics(model_, q, &d);
  const Vector3d e(1e-3, -4e-4, 2e-4), G(1e-4, 0, 0);
  Matrix63d Jp;
  JacobianPseudoInverse(d.J_position, 1e-12, &Jp);
  const Vector6d u_hat = Jp * (G + 0.1 * e) / T_;  // 10 % of the error per step: inside
  LyapunovFilterResult r;
  f.Filter(u_hat, e, G, d.J_position, &r);
  EXPECT_EQ(r.flags & kFilterActive, 0u);
  EXPECT_EQ(r.u, u_hat);
}

TEST_F(FilterTest, RejectsBadInputNamingTheField) {
  auto expect_error = [&](auto make, const std::string& field) {
    try {
      make();
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  LyapunovFilterOptions o;
  o.alpha = 1.0;
  expect_error([&] { LyapunovFilter(model_, T_, Q_, R_, o); }, "ac_certified.alpha");
  o = {};
  o.ball_radius_m = std::nan("");
  expect_error([&] { LyapunovFilter(model_, T_, Q_, R_, o); }, "ac_certified.ball_radius_m");
  expect_error([&] { LyapunovFilter(model_, -1.0, Q_, R_, {}); }, "sample_time_s");
  Matrix3d Qbad = Q_;
  Qbad(0, 0) = -1.0;
  expect_error([&] { LyapunovFilter(model_, T_, Qbad, R_, {}); }, "cost.Q");
  Matrix6d Rbad = R_;
  Rbad(0, 1) = 5.0;
  expect_error([&] { LyapunovFilter(model_, T_, Q_, Rbad, {}); }, "cost.R");
  // β = b_f (1 − margin_rel) − margin_abs ≤ 0 at the floor: the lemma would be void.
  o = {};
  o.ball_radius_m = 1e-14;
  expect_error([&] { LyapunovFilter(model_, T_, Q_, R_, o); }, "β = b_f");
  const LyapunovFilter ok(model_, T_, Q_, R_, {});
  LyapunovFilterConstants k = ok.constants();
  std::string why;
  EXPECT_TRUE(k.IsValid(&why)) << why;
  k.margin_abs = 2.0 * k.b_floor;
  EXPECT_FALSE(k.IsValid(&why));
  EXPECT_NE(why.find("ac_certified.ball_radius_m"), std::string::npos) << why;
  k = ok.constants();
  k.alpha = 0.0;
  EXPECT_FALSE(k.IsValid(&why));
  EXPECT_NE(why.find("ac_certified.alpha"), std::string::npos) << why;
}

TEST_F(FilterTest, ConstantsFollowTheHeader) {
  const LyapunovFilter f(model_, T_, Q_, R_, LyapunovFilterOptions{});
  const auto& k = f.constants();
  EXPECT_EQ(k.H_m, ur::FkSecondDerivativeBound(model_));
  EXPECT_NEAR(k.c, 0.5 * T_ * T_ * k.H_m * std::sqrt(10.0), 1e-15);
  EXPECT_NEAR(k.b_floor, std::sqrt(10.0) * 5e-5 * (1.0 - 1e-6), 1e-15);
  EXPECT_LT(k.b_floor, std::sqrt(10.0) * 5e-5);
  // H bounds the FK second derivative: central second differences along random directions.
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> U(-3.0, 3.0);
  ur::Ur10Data a(model_), b(model_), c(model_);
  double worst = 0.0;
  for (int n = 0; n < 20000; ++n) {
    Vector6d q, v;
    for (int i = 0; i < 6; ++i) q[i] = U(rng), v[i] = U(rng);
    v.normalize();
    const double h = 1e-3;
    ur::ComputeForwardKinematics(model_, q + h * v, &a);
    ur::ComputeForwardKinematics(model_, q, &b);
    ur::ComputeForwardKinematics(model_, q - h * v, &c);
    worst = std::max(worst, ((a.p_BE - 2 * b.p_BE + c.p_BE) / (h * h)).norm());
  }
  EXPECT_LE(worst, k.H_m);
  RecordProperty("max_sampled_second_derivative_m", std::to_string(worst));
}

}  // namespace
}  // namespace lyapac::controller
