// The re-check of a certificate, independent of the prover in its formulas and its box code:
// it reads the certificate's data only and includes none of certify/certify.h,
// certify/branch_and_bound.h, certify/interval*.h (docs/design.md "The re-check's lemma").
#include "certify/certify_check.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cfenv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "certify/check_bounds.h"
#include "certify/check_boxes.h"
#include "certify/check_decrease.h"
#include "certify/check_kinematics.h"
#include "certify/check_mpfi.h"

namespace lyapac::certify {

namespace {

using recheck::Chain;
using recheck::CholeskyPositive;
using recheck::DBox;
using recheck::kJoints;
using recheck::Mi;
using recheck::PathTree;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kLeafSplitDepth = 8;            // (P1): levels a proved leaf may be split further
constexpr int kCurvatureMaxDepth = 24;        // the curvature search's deepest box
constexpr long long kCurvatureBoxes = 32768;  // and its budget (about 0.2 ms a box)

std::string Num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

std::string Vec(const std::array<double, kJoints>& x) {
  std::string s = "(";
  for (int i = 0; i < kJoints; ++i) s += (i ? ", " : "") + Num(x[i]);
  return s + ")";
}

// The numbers the leaves are evaluated with: confirmed data of the certificate, or the
// re-check's own bounds.
struct Verified {
  double lmin = 0.0, lmax = 0.0;  // the recorded λ bounds of LLᵀ, confirmed
  double qd_min = 0.0, U_box_sq = 0.0;
  double y_rho = 0.0;    // lower bound of √λ_min ρ_b
  double ratio = kInf;   // σ_max/σ_min of the base rotation, upper
  double H = kInf;       // the curvature bound over the domain (kInf: none)
  double excess = kInf;  // (½T²H√λ_max − c_f)⁺ U_box², upper
};

// A certificate's DH chain is the data the kinematics come from; whether the TCP lies on joint
// 6's axis is decided from it exactly (the TCP in frame 5 is Rz(q6 + θ6)(w_x, w_y, w_z) with
// w = (a6, 0, d6) + Rx(α6) t: it ignores q6 iff w_x = w_y = 0).
bool TcpIgnoresLastJoint(const Chain& ch) {
  const int j = kJoints - 1;
  const Mi wx = ch.a[j] + ch.tool[0];
  const Mi wy = ch.cos_alpha[j] * ch.tool[1] - ch.sin_alpha[j] * ch.tool[2];
  return wx.exactly_zero() && wy.exactly_zero();
}

class Checker {
 public:
  Checker(const lyapunov::Certificate& c, const CheckOptions& o, CheckSummary* out)
      : c_(c), o_(o), out_(out), chain_(c.model) {}

  void Fail(const std::string& obligation, const std::string& path, const std::string& message) {
    ++out_->failures_total;
    if (static_cast<int>(out_->failures.size()) < o_.max_failures_listed) {
      out_->failures.push_back({obligation, path, message});
    }
  }
  void Need(bool ok, const std::string& name, const std::string& message) {
    if (!ok) Fail("P0", name, message);
  }
  void CheckClaimAndCoverage();
  void VerifyConstants(Verified* v);
  void VerifyRemainder(Verified* v);
  void VerifyActuator(const Verified& v);
  void VerifyRate(const Verified& v);
  void CheckJointLeaves(const Verified& v);
  void CheckErrorLeaves(const Verified& v);

 private:
  void VerifyQuadraticForm(Verified* v);
  void VerifyRamp();
  void VerifyReference();
  bool SplitPlan(std::vector<int>* branched, std::string* why) const;
  DBox RemainderDomain() const;
  std::string ProveSigma(recheck::SigmaBounder* b, recheck::BarrierBounder* hb, const DBox& leaf,
                         double s, const std::vector<int>& branched);
  std::string ProveBelowBarrier(recheck::BarrierBounder* b, const DBox& leaf, double h_min,
                                const std::vector<int>& branched);
  bool CheckBarrierThreshold(const Verified& v, double* h_min);

  const lyapunov::Certificate& c_;
  const CheckOptions& o_;
  CheckSummary* out_;
  Chain chain_;
  PathTree joints_, errors_;
  bool joints_ok_ = false, errors_ok_ = false;
};

void Checker::CheckClaimAndCoverage() {
  if (!c_.holds) Fail("claim", "", "the certificate does not claim to hold: " + c_.statement);
  if (c_.shard_count != 1) Fail("claim", "", "a shard, not a whole certificate");
  const auto& J = c_.joint_leaves;
  const auto& E = c_.error_leaves;
  std::string why;
  if (J.status.size() != J.path.size()) {
    Fail("coverage", "", "joint leaves: the status string does not match the paths");
  } else if (!joints_.Build(J.path, &why) || !joints_.Covers(&why)) {
    Fail("coverage", "", "joint leaves: " + why);
  } else {
    joints_ok_ = true;
  }
  if (E.status.size() != E.path.size() || E.kappa.size() != E.path.size()) {
    Fail("coverage", "", "y leaves: the status or κ list does not match the paths");
  } else if (!errors_.Build(E.path, &why) || !errors_.Covers(&why)) {
    Fail("coverage", "", "y leaves: " + why);
  } else {
    errors_ok_ = true;
  }
}

// λ_min ≥ t because LLᵀ − tI is positive definite, λ_max ≤ t because tI − LLᵀ is.
void Checker::VerifyQuadraticForm(Verified* v) {
  const Matrix3d& L = c_.filter.L;
  std::vector<std::vector<Mi>> Q(3, std::vector<Mi>(3));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Mi acc(0.0);
      for (int k = 0; k < 3; ++k) acc = acc + Mi(L(i, k)) * Mi(L(j, k));
      Q[i][j] = acc;
    }
  }
  v->lmin = c_.constant("lambda_min_LLt");
  v->lmax = c_.constant("lambda_max_LLt");
  auto lo = Q, hi = Q;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) hi[i][j] = -Q[i][j];
    lo[i][i] = Q[i][i] - Mi(v->lmin);
    hi[i][i] = Mi(v->lmax) - Q[i][i];
  }
  Need(v->lmin > 0.0 && CholeskyPositive(lo), "lambda_min_LLt",
       "LLᵀ − tI is not positive definite at the recorded t");
  Need(CholeskyPositive(hi), "lambda_max_LLt", "tI − LLᵀ is not positive definite");
}

void Checker::VerifyConstants(Verified* v) {
  const auto& f = c_.filter;
  VerifyQuadraticForm(v);
  // The lemma's hypotheses on the filter's constants.
  Need(f.alpha > 0.0 && f.alpha < 1.0, "filter.alpha", "not in (0, 1)");
  Need(f.decrease_step >= 0.0 && std::isfinite(f.decrease_step), "filter.decrease_step",
       "not a finite value >= 0");
  Need(f.margin_rel >= 0.0 && f.margin_rel < 1.0, "filter.margin_rel", "not in [0, 1)");
  Need(f.c >= 0.0, "filter.c", "negative: g ≤ 0 would not bound ‖Au − d‖");
  Need((Mi(f.b_floor) * (Mi(1.0) - Mi(f.margin_rel)) - Mi(f.margin_abs) - Mi(f.margin_actuator))
           .positive(),
       "beta_min", "β ≤ 0 at the ball's floor: the lemma is void");
  // The speed box |u_j| ≤ q̇_max,j: its smallest side and its squared diagonal. Behind the
  // modelled ramp the filter's box for the average speed is the limits less s_m (VerifyRamp).
  v->qd_min = (Mi(f.qd_max_rad_s.minCoeff()) - Mi(f.speed_margin_rad_s)).lo();
  Mi ub(0.0);
  for (int j = 0; j < kJoints; ++j) ub = ub + Sqr(Mi(f.qd_max_rad_s[j]));
  v->U_box_sq = ub.hi();
  Need(f.qd_max_rad_s == c_.model.qd_max_rad_s, "filter.qd_max_rad_s", "not the arm's limits");
  Need(c_.constant("qd_min_rad_s") <= v->qd_min, "qd_min_rad_s",
       "above min_j q̇_max,j − s_m = " + Num(v->qd_min));
  VerifyRamp();
  Need(c_.constant("U_box_sq") >= v->U_box_sq, "U_box_sq", "below Σ_j q̇_max,j²");
  // ‖e‖ ≥ ρ_b ⇒ y ≥ √λ_min ρ_b ≥ y_rho; ‖e‖ ≤ E ⇒ y ≤ √λ_max E ≤ y_max.
  v->y_rho = (Sqrt(Mi(std::max(v->lmin, 0.0))) * Mi(f.ball_radius_m)).lo();
  Need(c_.y_rho <= v->y_rho, "y_rho", "above √λ_min ρ_b = " + Num(v->y_rho));
  Need(c_.y_max >= (Sqrt(Mi(v->lmax)) * Mi(c_.region.error_max_m)).hi(), "y_max", "below √λ_max E");
  Need(f.b_floor < v->y_rho, "b_floor", "b_f ≥ √λ_min ρ_b: the ball is not inside ‖e‖ < ρ_b");
  if (!recheck::BaseRotationRatio(chain_, &v->ratio)) {
    Fail("P0", "model.frame", "the base rotation is not orthogonal to 10⁻⁶");
  }
  VerifyReference();
}

// x_d = c + a_s sin φ + a_c cos φ, φ = ωt + φ_0: ‖ẋ_d‖ = |ω| ‖[a_s, −a_c](cos φ, sin φ)‖ ≤
// |ω| σ_max([a_s, −a_c]), σ_max² the larger eigenvalue of the 2×2 Gram matrix, and ‖G‖ ≤ T
// max ‖ẋ_d‖.
void Checker::VerifyReference() {
  const auto& r = c_.region.reference;
  Need(c_.region.G_max_m == c_.constant("G_max_m"), "G_max_m", "region and constants differ");
  if (r.type != controller::TrajectoryType::kEllipse) {
    out_->notes.push_back("G_max of the '" + c_.region.reference_type + "' reference is sampled (" +
                          c_.region.G_max_how + "): accepted as recorded, not re-proved");
    return;
  }
  Mi ss(0.0), cc(0.0), sc(0.0);
  for (int i = 0; i < 3; ++i) {
    ss = ss + Sqr(Mi(r.axis_sin_m[i]));
    cc = cc + Sqr(Mi(r.axis_cos_m[i]));
    sc = sc + Mi(r.axis_sin_m[i]) * Mi(r.axis_cos_m[i]);
  }
  const Mi lambda = (ss + cc + Sqrt(Sqr(ss - cc) + Mi(4.0) * Sqr(sc))) / Mi(2.0);
  const Mi G = Mi(c_.filter.sample_time_s) * Abs(Mi(r.angular_speed_rad_s)) * Sqrt(lambda);
  Need(c_.region.G_max_m >= G.hi(), "G_max_m", "below T|ω|σ_max([a_sin, −a_cos]) = " + Num(G.hi()));
}

// The joints a segment q → q + Tu can reach from the region: branched joints within their
// interval widened by T q̇_max,j (at most a period), joint 1 at 0 (the curvature does not
// depend on it, up to the base ratio), joint 6 at 0 when the TCP ignores it, any other joint
// over a whole period.
DBox Checker::RemainderDomain() const {
  DBox d{std::vector<double>(kJoints, 0.0), std::vector<double>(kJoints, 0.0)};
  const Mi T(c_.filter.sample_time_s);
  for (int j = 1; j < kJoints; ++j) {
    const bool branched = std::find(c_.branched_joints.begin(), c_.branched_joints.end(), j) !=
                          c_.branched_joints.end();
    if (!branched && j == kJoints - 1 && TcpIgnoresLastJoint(chain_)) continue;
    d.lo[j] = -4.0;
    d.hi[j] = 4.0;  // [−4, 4] holds a period of every angle
    if (!branched) continue;
    // A step moves joint j by at most T q̇_max,j plus the actuator's residual W̄, (d + 1) W̄
    // from a state predicted d periods ahead (R6, R12).
    const Mi step =
        T * Mi(c_.filter.qd_max_rad_s[j]) +
        Mi(static_cast<double>(c_.filter.latency_periods + 1)) * Mi(c_.filter.residual_bound_rad);
    const double lo = (Mi(c_.region.q_min_rad[j]) - step).lo();
    const double hi = (Mi(c_.region.q_max_rad[j]) + step).hi();
    if (hi - lo < 6.25) {
      d.lo[j] = lo;
      d.hi[j] = hi;
    }
  }
  return d;
}

void Checker::VerifyRemainder(Verified* v) {
  const auto& f = c_.filter;
  if (!std::isfinite(v->ratio)) return;
  // c = ½T²H√λ_max: what each use of the remainder in the certificate allows for H.
  const Mi per_H = Mi(0.5) * Sqr(Mi(f.sample_time_s)) * Sqrt(Mi(v->lmax));
  const double H_rig = c_.constant("H_rig_m"), c_rig = c_.constant("c_rig");
  const double c_excess = c_.constant("c_excess");
  std::vector<std::pair<std::string, double>> uses = {
      {"H_rig_m", H_rig},
      {"c_rig", (Mi(c_rig) / per_H).lo()},
      {"c_excess", ((Mi(c_excess) + Mi(f.c)) / per_H).lo()}};
  if (c_.filter_covers_remainder)
    uses.push_back({"filter_covers_remainder", (Mi(f.c) / per_H).lo()});
  double target = kInf;
  for (const auto& u : uses) target = std::min(target, u.second);
  const recheck::CurvatureSearch cs =
      recheck::BoundCurvature(chain_, RemainderDomain(), target * (1.0 - 1e-9), v->ratio,
                              kCurvatureMaxDepth, kCurvatureBoxes);
  out_->curvature_boxes = cs.boxes;
  out_->curvature_witness_m = cs.witness;
  if (!cs.complete) {
    for (const auto& u : uses) {
      Need(!(u.second < cs.witness / v->ratio), u.first,
           "allows H ≤ " + Num(u.second) + ", below the arm's curvature ‖D²f(q)[v, v]‖/‖v‖² ≥ " +
               Num(cs.witness) + " at q = " + Vec(cs.witness_q) + ", v = " + Vec(cs.witness_v) +
               " (interval Hessian of the FK by automatic differentiation)");
    }
    return;
  }
  v->H = cs.upper;
  out_->curvature_bound_m = cs.upper;
  const double c_true = (per_H * Mi(v->H)).hi();
  const double excess = std::max(0.0, (Mi(c_true) - Mi(f.c)).hi());
  v->excess = (Mi(excess) * Mi(v->U_box_sq)).hi();
  const std::string ad = " (interval Hessian of the FK by automatic differentiation, " +
                         std::to_string(cs.boxes) + " boxes)";
  Need(H_rig >= v->H, "H_rig_m", "below the curvature bound " + Num(v->H) + ad);
  Need(c_rig >= c_true, "c_rig", "below ½T²H√λ_max = " + Num(c_true) + ad);
  Need(c_excess >= excess, "c_excess", "below (½T²H√λ_max − c_f)⁺ = " + Num(excess) + ad);
  Need(!c_.filter_covers_remainder || f.c >= c_true, "filter_covers_remainder",
       "claimed, but the filter's c = " + Num(f.c) + " < ½T²H√λ_max = " + Num(c_true) + ad);
}

// The actuator (docs/design.md "The re-check's lemma", R12): the plant moves the joints by T u_s
// + w, ‖w‖₂ ≤ w = √6 W̄, for the command as sent u_s, ‖u_s − u‖₂ ≤ δ = √6 q, ‖u‖, ‖u_s‖ ≤ U
// (behind a latency of d periods w = √6 (d + 1) W̄ from the predicted state, plus the
// prediction's √λ_max J̄ √6 d W̄ on y; see below).
// Taylor at q with the step s + w, s = T u_s: f(q + s + w) = f(q) + J(s + w) + r, ‖r‖ ≤ ½H‖s +
// w‖² ≤ ½H T²‖u_s‖² + H T U w + ½H w²; the first term is the remainder the filter bounds for u_s,
// so the residual adds at most √λ_max (J̄ w + H T U w + ½H w²) to ‖Lᵀe(k+1)‖. Rounding u to u_s
// adds at most √λ_max T J̄ δ + c_f (2Uδ + δ²) to ‖Au − d‖ + c_f‖u‖². Their sum must not exceed
// margin_actuator, what the filter subtracted from β. J̄ is this re-check's own (first-order
// jets over the joints the region's steps reach).
void Checker::VerifyActuator(const Verified& v) {
  const auto& f = c_.filter;
  Need(f.residual_bound_rad >= 0.0 && std::isfinite(f.residual_bound_rad),
       "filter.residual_bound_rad", "not a finite value >= 0");
  Need(f.quantum_rad_s >= 0.0 && std::isfinite(f.quantum_rad_s), "filter.quantum_rad_s",
       "not a finite value >= 0");
  Need(f.margin_actuator >= 0.0 && std::isfinite(f.margin_actuator), "filter.margin_actuator",
       "not a finite value >= 0");
  if (f.residual_bound_rad == 0.0 && f.quantum_rad_s == 0.0) return;  // the exact actuator
  if (!std::isfinite(v.H) || !std::isfinite(v.ratio)) {
    Fail("P0", "margin_actuator", "not checked: no curvature bound H was confirmed (see P0)");
    return;
  }
  const Mi root(Sqrt(Mi(v.lmax))), T(f.sample_time_s), U(Sqrt(Mi(v.U_box_sq)));
  const Mi six = Sqrt(Mi(6.0));
  // Behind the modelled ramp a rounding by q moves the average speed by up to 2q.
  Need(f.latency_periods >= 0 && f.latency_periods < 16, "filter.latency_periods", "not 0..15");
  // Behind a latency of d periods: the joints reach the predicted state within d W̄ per joint
  // and then move by T u_s + w₂, so the Taylor step's residual is w₁ + w₂, ‖·‖₂ ≤ √6 (d + 1) W̄;
  // and the measured y(k+d) ≥ ŷ − √λ_max J̄ √6 d W̄ (R12).
  const Mi d(static_cast<double>(f.latency_periods));
  const Mi w = six * (d + Mi(1.0)) * Mi(f.residual_bound_rad),
           w1 = six * d * Mi(f.residual_bound_rad),
           delta = six * Mi(f.quantum_rad_s) * Mi(f.ramp_accel_rad_s2 > 0.0 ? 2.0 : 1.0);
  const Mi H(v.H), cf(f.c);
  // The margin is linear in J̄: margin ≥ J̄ · slope + rest ⇔ J̄ ≤ (margin − rest)/slope.
  const Mi slope = root * (w + w1 + T * delta);
  const Mi rest =
      root * (H * T * U * w + Mi(0.5) * H * Sqr(w)) + cf * (Mi(2.0) * U * delta + Sqr(delta));
  const double target = ((Mi(f.margin_actuator) - rest) / slope).lo();
  if (!(target > 0.0)) {
    Fail("P0", "margin_actuator",
         "below the part that does not depend on J: " + Num(rest.hi()) +
             " (H T U w + ½ H w² and "
             "the grid's c_f (2Uδ + δ²))");
    return;
  }
  const recheck::JacobianSearch js =
      recheck::BoundJacobian(chain_, RemainderDomain(), target * (1.0 - 1e-9), v.ratio,
                             kCurvatureMaxDepth, kCurvatureBoxes);
  out_->jacobian_boxes = js.boxes;
  if (!js.complete) {
    Fail("P0", "margin_actuator",
         "does not cover W and the grid: ‖J_pos‖_F ≤ " + Num(target) +
             " is needed, a box of "
             "the region's reach has the bound " +
             Num(js.upper) + " (first-order jets, " + std::to_string(js.boxes) + " boxes)");
    return;
  }
  out_->jacobian_bound = js.upper;
}

// With the filter's decrease cap δ, in its own form (the lemma: docs/design.md "The re-check's
// lemma", R13): in units of y_t = √λ_min target, every step takes at least δ' = δ/y_t off y while
// y > Ŷ, Ŷ an upper bound of y* = δ'/(1 − √(1 − α)), and multiplies y by at most 1 − δ'/Ŷ once
// y ≤ Ŷ. Returns the upper bound of (N − N₁) ln(1 − δ'/Ŷ) + ln(min(y0, Ŷ)), N₁ = ⌈(y0 − Ŷ)/δ'⌉⁺:
// ≤ 0 when N steps reach y_t.
namespace {

double CappedRateExcess(const Mi& ratio, const controller::LyapunovFilterConstants& f, double lmin,
                        double target_m, long long n) {
  const Mi s = Mi(f.decrease_step) / (Sqrt(Mi(lmin)) * Mi(target_m));
  const Mi root = Sqrt(Mi(1.0) - Mi(f.alpha));
  const double y_hat = (s / (Mi(1.0) - root)).hi();
  double n1 = 0.0;
  if (ratio.hi() > y_hat) n1 = std::ceil(((Mi(ratio.hi()) - Mi(y_hat)) / s).hi());
  if (!(n1 <= static_cast<double>(n))) return std::numeric_limits<double>::infinity();
  const Mi from(std::min(ratio.hi(), y_hat));
  const Mi n2(static_cast<double>(n) - n1);
  return (n2 * Log1p(-(s / Mi(y_hat))) + Log(from)).hi();
}

}  // namespace

// The certified rate (lyapunov::CertifiedRate), from the confirmed λ bounds: N steps of
// y ← √(1 − α) y from √λ_max e0 reach √λ_min · target, i.e. (N/2) ln(1 − α) + ln(√(λ_max/λ_min)
// e0/target) ≤ 0 in outward-rounded MPFI, and t_cert = N T. e0 is the recorded run's start,
// taken as given (it is data about the scenario, not part of the proof).
void Checker::VerifyRate(const Verified& v) {
  const lyapunov::CertifiedRate& r = c_.rate;
  if (!r.computed || !r.holds) return;
  const auto& f = c_.filter;
  if (!(r.target_m > f.ball_radius_m) || !(r.from_error_m >= 0.0) || r.steps < 0 ||
      !(v.lmin > 0.0)) {
    Fail("rate", "", "malformed: target_m <= rho_b, e0 < 0, steps < 0 or no confirmed lambda_min");
    return;
  }
  out_->notes.push_back("rate: from_error_m (" + Num(r.from_error_m) +
                        " m) is the recorded run's start, taken as given");
  // Behind a latency of d periods the decrease starts at step d: N = steps − d.
  const long long d = f.latency_periods;
  if (r.steps < d) {
    Fail("rate", "",
         "steps = " + std::to_string(r.steps) + " below the latency of " + std::to_string(d) +
             " periods");
    return;
  }
  const Mi ratio = Sqrt(Mi(v.lmax) / Mi(v.lmin)) * Mi(r.from_error_m) / Mi(r.target_m);
  const double lhs =
      f.decrease_step > 0.0
          ? CappedRateExcess(ratio, f, v.lmin, r.target_m, r.steps - d)
          : (Mi(0.5) * Mi(static_cast<double>(r.steps - d)) * Log1p(-Mi(f.alpha)) + Log(ratio))
                .hi();
  if (!(lhs <= 0.0)) {
    Fail("rate", "",
         "steps = " + std::to_string(r.steps) +
             " do not reach the target: (N/2) ln(1 - alpha) + ln ratio <= " + Num(lhs) +
             (f.decrease_step > 0.0 ? " (with the decrease cap: N₂ ln(1 − δ/Ŷ) + ln(Ŷ/y_t))" : ""));
  }
  const Mi t = Mi(static_cast<double>(r.steps)) * Mi(f.sample_time_s);
  if (!(r.t_cert_s >= t.lo() && r.t_cert_s <= t.hi() * (1.0 + 1e-15))) {
    Fail("rate", "", "t_cert_s = " + Num(r.t_cert_s) + " is not steps × T = " + Num(t.hi()));
  }
}

// The modelled ramp, in a form of its own: with ramp step ρ the largest joint change m solves
// m − m²/(2aT) = ρ, m = aT − √(aT (aT − 2ρ)) (real for ρ ≤ aT/2); the command then exceeds its
// average by m − ρ on that joint and by less on the others, which s_m must cover; the rounded
// command's ramp (m + q) must finish within the period.
void Checker::VerifyRamp() {
  const auto& f = c_.filter;
  if (!(f.ramp_accel_rad_s2 > 0.0) && f.speed_margin_rad_s == 0.0) return;
  const Mi aT = Mi(f.ramp_accel_rad_s2) * Mi(f.sample_time_s), rho(f.rate_step_rad_s);
  const Mi slack = aT - Mi(2.0) * rho;
  if (!(f.ramp_accel_rad_s2 > 0.0) || !(f.rate_step_rad_s > 0.0) || !(slack.lo() >= 0.0)) {
    Fail("P0", "filter.rate_step_rad_s", "not in (0, aT/2]: speedj's ramp has no inverse");
    return;
  }
  const Mi m = aT - Sqrt(aT * slack);
  Need((m + Mi(f.quantum_rad_s)).hi() <= aT.lo(), "filter.rate_step_rad_s",
       "the rounded command's ramp (m + q) does not finish within the period");
  Need(f.speed_margin_rad_s >= (m - rho).hi(), "filter.speed_margin_rad_s",
       "below m − ρ = " + Num((m - rho).hi()) + ": the command may exceed the limits");
}

// The branched joints (ascending, each once) and the joints held fixed: joint 1 (σ_min is
// invariant under it, up to the base ratio) and joint 6 when the TCP ignores it; σ_min may
// depend on any other joint, which must then be branched.
bool Checker::SplitPlan(std::vector<int>* branched, std::string* why) const {
  *branched = c_.branched_joints;
  for (std::size_t i = 0; i < branched->size(); ++i) {
    const int j = (*branched)[i];
    if (j < 0 || j >= kJoints || (i > 0 && j <= (*branched)[i - 1])) {
      *why = "branched joints: expected ascending joint indices 0 … 5, each once";
      return false;
    }
  }
  for (int j = 0; j < kJoints; ++j) {
    const bool is_branched = std::find(branched->begin(), branched->end(), j) != branched->end();
    const bool is_fixed =
        std::find(c_.fixed_joints.begin(), c_.fixed_joints.end(), j) != c_.fixed_joints.end();
    if (is_branched == is_fixed) {
      *why = "joint " + std::to_string(j + 1) + " is not exactly one of branched and fixed";
      return false;
    }
    if (is_fixed && j != 0 && !(j == kJoints - 1 && TcpIgnoresLastJoint(chain_))) {
      *why = "joint " + std::to_string(j + 1) + " is held fixed, but σ_min may depend on it";
      return false;
    }
  }
  if (branched->empty()) {
    *why = "no branched joint";
    return false;
  }
  return true;
}

// The two halves of box (its widest branched dimension, cut at the midpoint) onto the stack of
// ProveSigma and ProveBelowBarrier, the lower half on top.
void PushHalves(DBox box, int depth, const std::vector<int>& branched,
                std::vector<std::pair<DBox, int>>* stack) {
  const int d = recheck::CutDimension(box, branched);
  DBox upper = box;
  upper.lo[d] = box.hi[d] = recheck::CutPoint(box.lo[d], box.hi[d]);
  stack->push_back({std::move(upper), depth + 1});
  stack->push_back({std::move(box), depth + 1});
}

// σ_min ≥ s on a proved leaf, splitting it (widest branched dimension, at most kLeafSplitDepth
// levels) where one bound does not reach s. "" when proved, else why.
std::string Checker::ProveSigma(recheck::SigmaBounder* b, recheck::BarrierBounder* hb,
                                const DBox& leaf, double s, const std::vector<int>& branched) {
  const double s2 = Sqr(Mi(s)).hi();
  std::vector<std::pair<DBox, int>> stack{{leaf, 0}};
  while (!stack.empty()) {
    auto [box, depth] = std::move(stack.back());
    stack.pop_back();
    const recheck::SigmaBound r = b->Bound(box, s);
    ++out_->joint_boxes_evaluated;
    if (r.lower >= s) continue;
    std::array<double, kJoints> mid;
    for (int i = 0; i < kJoints; ++i) mid[i] = recheck::CutPoint(box.lo[i], box.hi[i]);
    if (r.at_mid < s) {
      return "σ_min(J) = " + Num(r.at_mid) + " < s at q = " + Vec(mid) +
             " (float, a point of the leaf): the leaf is not in {σ_min ≥ s}";
    }
    if (b->Preconditioned(box, s)) continue;
    // σ_min² ≥ h (h = 1/tr((JJᵀ)⁻¹) ≤ λ_min(JJᵀ)), and h's mean-value form is of second order.
    if (hb->Lower(box) >= s2) continue;
    if (depth >= kLeafSplitDepth) {
      return "σ_min lower bound " + Num(r.lower) + " < s = " + Num(s) + " on a part of the leaf " +
             std::to_string(depth) + " bisections deep (around q = " + Vec(mid) + ")";
    }
    PushHalves(std::move(box), depth, branched, &stack);
  }
  return "";
}

// h < h_min on a leaf below the barrier, split like ProveSigma. "" when proved, else why.
std::string Checker::ProveBelowBarrier(recheck::BarrierBounder* b, const DBox& leaf, double h_min,
                                       const std::vector<int>& branched) {
  std::vector<std::pair<DBox, int>> stack{{leaf, 0}};
  while (!stack.empty()) {
    auto [box, depth] = std::move(stack.back());
    stack.pop_back();
    const recheck::BarrierBoundResult r = b->Bound(box, h_min);
    ++out_->joint_boxes_evaluated;
    if (r.upper < h_min) continue;
    std::array<double, kJoints> mid;
    for (int i = 0; i < kJoints; ++i) mid[i] = recheck::CutPoint(box.lo[i], box.hi[i]);
    if (!(r.at_mid < h_min)) {
      return "h = " + Num(r.at_mid) + " ≥ h_min at q = " + Vec(mid) +
             " (float, a point of the leaf): the leaf is not below the barrier";
    }
    if (depth >= kLeafSplitDepth) {
      return "h upper bound " + Num(r.upper) + " ≥ h_min = " + Num(h_min) +
             " on a part of the leaf " + std::to_string(depth) +
             " bisections deep (around q = " + Vec(mid) + ")";
    }
    PushHalves(std::move(box), depth, branched, &stack);
  }
  return "";
}

// With the filter's barrier: h_min > s² (so {h ≥ h_min} ⊂ {σ_min ≥ s}, h ≤ σ_min²), and the
// threshold a leaf below the barrier must stay under with joint 1 held at 0: h at any joint 1
// is within the base rotation's ratio² of it (σ_k(R A) ∈ σ_k(A) [1/ratio, ratio]).
bool Checker::CheckBarrierThreshold(const Verified& v, double* h_min) {
  const auto& f = c_.filter;
  const Mi s2 = Sqr(Mi(c_.region.sigma_min_m));
  if (!(Mi(f.barrier_h_min).lo() > s2.hi())) {
    Fail("P0", "barrier_h_min",
         "the barrier's h_min = " + Num(f.barrier_h_min) + " is not above s² = " + Num(s2.hi()) +
             ": {h ≥ h_min} is not inside {σ_min ≥ s}");
    return false;
  }
  *h_min = (Mi(f.barrier_h_min) / Sqr(Mi(v.ratio))).lo();
  return true;
}

void Checker::CheckJointLeaves(const Verified& v) {
  if (!joints_ok_) return;
  std::vector<int> branched;
  std::string why;
  if (!SplitPlan(&branched, &why)) {
    Fail("P1", "", why);
    return;
  }
  // The root: the region's intervals on the branched joints, 0 on the fixed ones.
  DBox root{std::vector<double>(kJoints, 0.0), std::vector<double>(kJoints, 0.0)};
  for (int j : branched) {
    root.lo[j] = c_.region.q_min_rad[j];
    root.hi[j] = c_.region.q_max_rad[j];
  }
  // With joint 1 at 0, σ_min must reach s times the base ratio to hold at every joint 1.
  const double s = (Mi(c_.region.sigma_min_m) * Mi(v.ratio)).hi();
  recheck::SigmaBounder bounder(chain_);
  recheck::BarrierBounder barrier_bounder(chain_);
  const bool barrier = c_.filter.barrier;
  double h_min = 0.0;
  if (barrier && !CheckBarrierThreshold(v, &h_min)) return;
  if (barrier) {
    out_->notes.push_back(
        "barrier: the leaves below it (h < h_min) are re-proved; that the filter's barrier keeps "
        "h >= h_min from step to step (K = " +
        Num(c_.filter.barrier_hessian_bound) +
        " bounding D^2 h) is not claimed by the certificate and not checked");
  }
  const auto& L = c_.joint_leaves;
  const bool ok = joints_.ForEachLeaf(
      root, branched,
      [&](std::size_t i, const DBox& box) {
        const char st = L.status[i];
        // Excluded and undecided leaves are not part of the region: nothing to prove, unless
        // the barrier's claim needs every leaf proved or below it.
        if (st == 'x' || st == 'u') {
          if (barrier && (c_.holds || c_.barrier_region_complete)) {
            Fail("P1", L.path[i],
                 std::string("leaf status '") + st +
                     "' with the barrier: {h ≥ h_min} ∩ box ⊂ region needs every leaf p or b");
          }
          return;
        }
        ++out_->joint_leaves_checked;
        if (st == 'b' && barrier) {
          const std::string r = ProveBelowBarrier(&barrier_bounder, box, h_min, branched);
          if (!r.empty()) Fail("P1", L.path[i], r);
          return;
        }
        if (st != 'p') {
          Fail(
              "P1", L.path[i],
              std::string("leaf status '") + st + (barrier ? "', not p or b" : "', not p, x or u"));
          return;
        }
        const std::string r = ProveSigma(&bounder, &barrier_bounder, box, s, branched);
        if (!r.empty()) Fail("P1", L.path[i], r);
      },
      &why);
  if (!ok) Fail("coverage", "", "joint leaves: " + why);
}

void Checker::CheckErrorLeaves(const Verified& v) {
  if (!errors_ok_) return;
  const auto& f = c_.filter;
  recheck::LemmaNumbers n;
  n.T = f.sample_time_s;
  n.s = c_.region.sigma_min_m;
  n.G_max = c_.region.G_max_m;
  n.lambda_min_lower = std::max(v.lmin, 0.0);
  n.qd_min = v.qd_min;
  n.c_f = f.c;
  n.alpha = f.alpha;
  n.decrease_step = f.decrease_step;
  n.b_floor = f.b_floor;
  n.margin_rel = f.margin_rel;
  n.margin_abs = f.margin_abs;
  n.margin_actuator = f.margin_actuator;
  n.excess_upper = v.excess;
  n.y_rho = v.y_rho;
  const recheck::LemmaChecker lemma(n);
  const bool decrease = std::isfinite(v.excess);
  if (!decrease) Fail("P3", "", "not evaluated: no remainder bound H was confirmed (see P0)");
  const auto& L = c_.error_leaves;
  std::string why;
  const bool ok = errors_.ForEachLeaf(
      DBox{{0.0}, {c_.y_max}}, {0},
      [&](std::size_t i, const DBox& y) {
        ++out_->error_leaves_checked;
        if (L.status[i] != 'p') {
          Fail("P2", L.path[i], std::string("leaf status '") + L.status[i] + "', not proved");
          return;
        }
        std::string r = lemma.Feasible(y.lo[0], y.hi[0], L.kappa[i], &out_->error_pieces_evaluated);
        if (!r.empty()) {
          Fail("P2", L.path[i], r);
          return;
        }
        if (decrease) r = lemma.Decreases(y.lo[0], y.hi[0]);
        if (!r.empty()) Fail("P3", L.path[i], r);
      },
      &why);
  if (!ok) Fail("coverage", "", "y leaves: " + why);
}

// The box code needs round-to-nearest: a cut lo + ½(hi − lo) is the prover's and the robot's
// only in that mode.
bool RoundsToNearest(std::string* why) {
  if (std::fegetround() == FE_TONEAREST) return true;
  *why = "the floating-point rounding mode is not round-to-nearest";
  return false;
}

}  // namespace

std::string CheckSummary::FullReport() const {
  std::string s = std::string("lyapac certify --check: ") + (passed ? "PASSED" : "FAILED") + "\n";
  s += "  proved (and below-barrier) joint leaves re-checked (P1): " +
       std::to_string(joint_leaves_checked) + " (" + std::to_string(joint_boxes_evaluated) +
       " boxes with the re-check's own splits; excluded and undecided leaves are not in the "
       "region; coverage checked over all)\n";
  s += "  y leaves re-checked (P2, P3): " + std::to_string(error_leaves_checked) + " (" +
       std::to_string(error_pieces_evaluated) + " intervals)\n";
  char b[200];
  std::snprintf(b, sizeof b,
                "  FK curvature over the region's reach: <= %.6g m (interval Hessian, %lld boxes), "
                ">= %.6g m at a point\n",
                curvature_bound_m, curvature_boxes, curvature_witness_m);
  s += b;
  if (jacobian_boxes > 0) {
    std::snprintf(b, sizeof b,
                  "  position Jacobian over the region's reach: ||J||_F <= %.6g m (first-order "
                  "jets, %lld boxes)\n",
                  jacobian_bound, jacobian_boxes);
    s += b;
  }
  s += "  failures: " + std::to_string(failures_total) + "\n";
  for (const CheckFailure& f : failures) {
    s += "    " + f.obligation + " " + (f.path.empty() ? "-" : f.path) + ": " + f.message + "\n";
  }
  for (const std::string& n : notes) s += "  note: " + n + "\n";
  std::snprintf(b, sizeof b, "  wall time: %.3f s\n", wall_time_s);
  return s + b;
}

CheckSummary CheckCertificate(const lyapunov::Certificate& c, const CheckOptions& options) {
  std::string why;
  if (!RoundsToNearest(&why)) throw std::runtime_error("certify --check: " + why);
  const auto t0 = std::chrono::steady_clock::now();
  recheck::g_precision = options.precision_bits;
  CheckSummary out;
  Checker k(c, options, &out);
  k.CheckClaimAndCoverage();
  Verified v;
  k.VerifyConstants(&v);
  k.VerifyRemainder(&v);
  k.VerifyActuator(v);
  k.VerifyRate(v);
  k.CheckJointLeaves(v);
  k.CheckErrorLeaves(v);
  out.passed = out.failures_total == 0;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace lyapac::certify
