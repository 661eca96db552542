// The Lyapunov filter behind the URScript wire (controller/lyapunov_filter.h "The actuator"):
// the command it returns is what a speedj line carries (formatted by ur_io/script and parsed
// back, as the robot reads it), and the true plant's V decreases for that command — on sampled
// states just outside the ball, set-point and moving references. The same sweep with a filter
// that ignores the wire (the exact actuator, the command then truncated by the formatter) finds
// increases: the test can fail, and did before the filter rounded its own command.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "controller/lyapunov_filter.h"
#include "ur/actuator.h"
#include "ur/kinematics.h"
#include "ur/model.h"
#include "ur_io/script/script.h"

namespace lyapac::controller {
namespace {

// paper-sim's filter (T = 2 ms, Q = 10 I, R = 0.1 I, ρ_b = 5e-5 m).
LyapunovFilter PaperSimFilter(const ur::ActuatorModel& actuator) {
  LyapunovFilterOptions o;
  o.actuator = actuator;
  return LyapunovFilter(ur::MakeUr10(ur::BaseFrame::kBaseLink), 0.002, 10.0 * Matrix3d::Identity(),
                        0.1 * Matrix6d::Identity(), o);
}

// The command as the robot executes it: formatted into a speedj line and parsed back.
Vector6d AsSent(const Vector6d& u, const ur::UrModel& m) {
  std::array<double, 6> qd, limits;
  for (int i = 0; i < 6; ++i) {
    qd[i] = u[i];
    limits[i] = m.qd_max_rad_s[i];
  }
  ur_io::script::Line line;
  std::string why;
  EXPECT_TRUE(ur_io::script::FormatSpeedj(qd, 40.0, 0.008, &limits, &line, &why)) << why;
  ur_io::script::Command cmd;
  EXPECT_TRUE(ur_io::script::ParseLine(line.view(), &cmd, &why)) << why;
  Vector6d sent;
  for (int i = 0; i < 6; ++i) sent[i] = cmd.vec[i];
  return sent;
}

struct Sweep {
  long evaluated = 0, increases = 0, not_on_grid = 0;
  long outside_proof = 0;  // states where g(u_sent) > 0: the filter's bound does not cover it
};

// States near q = (0.3, −1.0, −1.2, 0.6, −0.8, 0) with σ_min(J_pos) ≥ 0.1, ‖e‖ ∈ [ρ_b, 2ρ_b],
// half set-point (G = 0) and half moving (‖ẋ_d‖ ≤ 0.1 m/s), û anywhere in ±2 · the limits or
// zero; the true plant q + T u_sent by FK. Draws until n states are evaluated, or (with
// stop_at_increase) until the first state where V increases.
Sweep RunSweep(const LyapunovFilter& f, long n, std::uint64_t seed, bool stop_at_increase = false) {
  const ur::UrModel m = ur::MakeUr10(ur::BaseFrame::kBaseLink);
  const double T = 0.002, rho = 5e-5;
  const Matrix3d Q = 10.0 * Matrix3d::Identity();
  const Vector6d q_c = (Vector6d() << 0.3, -1.0, -1.2, 0.6, -0.8, 0.0).finished();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0), P(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  ur::Ur10Data d0(m), d1(m);
  Sweep s;
  LyapunovFilterResult r;
  for (long i = 0; s.evaluated < n; ++i) {
    Vector6d q;
    for (int j = 0; j < 6; ++j) q[j] = q_c[j] + 0.3 * U(rng);
    ur::ComputeKinematics(m, q, &d0);
    if (Eigen::JacobiSVD<Matrix36d>(d0.J_position).singularValues()[2] < 0.1) continue;
    Vector3d dir(N(rng), N(rng), N(rng));
    const Vector3d e = rho * (1.0 + P(rng)) * dir.normalized();
    Vector3d G = Vector3d::Zero();
    if (i % 2) G = 0.1 * T * P(rng) * Vector3d(N(rng), N(rng), N(rng)).normalized();
    Vector6d u_hat = Vector6d::Zero();
    if (i % 4 < 2) {
      for (int j = 0; j < 6; ++j) u_hat[j] = 2.0 * m.qd_max_rad_s[j] * U(rng);
    }
    f.Filter(u_hat, e, G, d0.J_position, &r);
    if (r.flags & kFilterInfeasible) continue;
    const Vector6d u_sent = AsSent(r.u, m);
    if ((u_sent - r.u).cwiseAbs().maxCoeff() > 1e-15) ++s.not_on_grid;
    ur::ComputeForwardKinematics(m, q + T * u_sent, &d1);
    const Vector3d x_d = d0.p_BE + e;
    const Vector3d e1 = x_d + G - d1.p_BE;
    ++s.evaluated;
    // On a grid, r.g is g at the command as sent (β + m_q: SentConstraint); without one, the
    // filter's g is Constraint, now evaluated at what the formatter sent.
    const double g_sent =
        f.constants().quantum_rad_s > 0.0 ? r.g : f.Constraint(u_sent, e, G, d0.J_position);
    if (g_sent > 0.0) ++s.outside_proof;
    if (e1.dot(Q * e1) >= e.dot(Q * e)) {
      ++s.increases;
      if (stop_at_increase) break;
    }
  }
  return s;
}

// Samples: 10⁶ by default, LYAPAC_WIRE_SAMPLES to change it (the sanitizer legs use fewer).
long Samples() {
  const char* v = std::getenv("LYAPAC_WIRE_SAMPLES");
  return v ? std::atol(v) : 1000000;
}

// The wire alone: an exact arm behind URScript's 6 decimals (no ramp: the residual W is 0).
ur::ActuatorModel WireOnly() {
  ur::ActuatorModel m = ur::ActuatorPreset("exact");
  m.name = "wire";
  m.command_quantum_rad_s = 1e-6;
  return m;
}

TEST(FilterWire, TheCommandAsSentDecreasesTheTruePlantsV) {
  const LyapunovFilter f = PaperSimFilter(WireOnly());
  EXPECT_EQ(f.constants().residual_bound_rad, 0.0);
  EXPECT_GT(f.constants().margin_actuator, 0.0);
  EXPECT_EQ(f.constants().quantum_rad_s, 1e-6);
  const Sweep s = RunSweep(f, Samples(), 1);
  EXPECT_EQ(s.not_on_grid, 0);  // what the filter returns is what the line carries
  EXPECT_EQ(s.increases, 0) << s.evaluated << " states";
  EXPECT_EQ(s.outside_proof, 0) << s.evaluated << " states";
  std::printf("filter behind the wire: %ld states, %ld increases\n", s.evaluated, s.increases);
}

// The filter of the exact plant, its command truncated by the formatter. Its bound g no longer
// covers the command at many states (g(u_sent) > 0 wherever the decrease constraint binds and
// the truncation moves u outward: 514,977 of this sweep's 10⁶), and V increases at some of them
// (14 of the 10⁶; the example: 1 of 432k states with V(k+1)/V(k) = 1.0000169). The
// true-plant increase is rare, so a Release sweep without one searches another 4·10⁶ states
// (seed 2) up to the first; a sanitizer tree (10⁵ states, each ~10× dearer: 0 increases at
// seed 1) asserts the bound's failure only and leaves the true plant to the Release leg.
TEST(FilterWire, AFilterThatIgnoresTheWireFails) {
  const LyapunovFilter f = PaperSimFilter(ur::ActuatorPreset("exact"));
  const long n = Samples();
  const Sweep s = RunSweep(f, n, 1);
  EXPECT_GT(s.not_on_grid, 0);
  EXPECT_GT(s.outside_proof, 0) << s.evaluated << " states";
  std::printf(
      "exact filter, formatter-truncated: %ld states, %ld outside its bound, %ld increases\n",
      s.evaluated, s.outside_proof, s.increases);
  if (n < 1000000) return;
  if (s.increases > 0) return;
  const Sweep search = RunSweep(f, 4 * n, 2, /*stop_at_increase=*/true);
  EXPECT_GT(search.increases, 0) << search.evaluated << " states";
  std::printf("seed 2: first increase after %ld states\n", search.evaluated);
}

}  // namespace
}  // namespace lyapac::controller
