#include "certify/certify_check.h"

#include <mpfi.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "certify/branch_and_bound.h"
#include "certify/certify.h"

namespace lyapac::certify {

namespace {

thread_local mpfr_prec_t g_precision = 128;

// An MPFI interval (RAII). Every operation rounds outward at g_precision bits.
class Mi {
 public:
  Mi() { mpfi_init2(v_, g_precision); }
  Mi(double x) : Mi() { mpfi_set_d(v_, x); }  // NOLINT: implicit, as for a number
  Mi(double lo, double hi) : Mi() { mpfi_interv_d(v_, lo, hi); }
  Mi(const Mi& o) : Mi() { mpfi_set(v_, o.v_); }
  Mi& operator=(const Mi& o) {
    mpfi_set(v_, o.v_);
    return *this;
  }
  ~Mi() { mpfi_clear(v_); }

  double lo() const { return End(true); }
  double hi() const { return End(false); }
  double mid() const {
    mpfr_t m;
    mpfr_init2(m, g_precision);
    mpfi_mid(m, v_);
    const double d = mpfr_get_d(m, MPFR_RNDN);
    mpfr_clear(m);
    return d;
  }
  bool positive() const { return mpfi_is_strictly_pos(v_) > 0; }
  bool negative() const { return mpfi_is_strictly_neg(v_) > 0; }

  friend Mi operator+(const Mi& a, const Mi& b) { return Op(mpfi_add, a, b); }
  friend Mi operator-(const Mi& a, const Mi& b) { return Op(mpfi_sub, a, b); }
  friend Mi operator*(const Mi& a, const Mi& b) { return Op(mpfi_mul, a, b); }
  friend Mi operator/(const Mi& a, const Mi& b) { return Op(mpfi_div, a, b); }
  friend Mi operator-(const Mi& a) { return Un(mpfi_neg, a); }
  friend Mi Sqr(const Mi& a) { return Un(mpfi_sqr, a); }
  friend Mi Sqrt(const Mi& a) { return Un(mpfi_sqrt, a); }
  friend Mi Sin(const Mi& a) { return Un(mpfi_sin, a); }
  friend Mi Cos(const Mi& a) { return Un(mpfi_cos, a); }
  friend Mi Abs(const Mi& a) { return Un(mpfi_abs, a); }
  // {max(x, y)}: [max(lo), max(hi)] (end points rounded outward to doubles).
  friend Mi Max(const Mi& a, const Mi& b) {
    return Mi(std::max(a.lo(), b.lo()), std::max(a.hi(), b.hi()));
  }

 private:
  double End(bool left) const {
    mpfr_t e;
    mpfr_init2(e, g_precision);
    if (left) {
      mpfi_get_left(e, v_);
    } else {
      mpfi_get_right(e, v_);
    }
    const double d = mpfr_get_d(e, left ? MPFR_RNDD : MPFR_RNDU);
    mpfr_clear(e);
    return d;
  }
  template <typename F>
  static Mi Op(F f, const Mi& a, const Mi& b) {
    Mi r;
    f(r.v_, a.v_, b.v_);
    return r;
  }
  template <typename F>
  static Mi Un(F f, const Mi& a) {
    Mi r;
    f(r.v_, a.v_);
    return r;
  }
  mpfi_t v_;
};

using MVec3 = std::array<Mi, 3>;
using MMat3 = std::array<std::array<Mi, 3>, 3>;

// True when every symmetric matrix in M (upper triangle) is positive definite (MPFI Cholesky).
bool CholeskyPositive(const MMat3& M) {
  MMat3 L;
  for (int j = 0; j < 3; ++j) {
    Mi piv = M[j][j];
    for (int k = 0; k < j; ++k) piv = piv - Sqr(L[j][k]);
    if (!piv.positive()) return false;
    L[j][j] = Sqrt(piv);
    for (int i = j + 1; i < 3; ++i) {
      Mi v = M[j][i];
      for (int k = 0; k < j; ++k) v = v - L[i][k] * L[j][k];
      L[i][j] = v / L[j][j];
    }
  }
  return true;
}

// Position Jacobian over a box (MPFI): s_i = Rz(θ)(Rx(α) s_{i+1} + (a, 0, d)) from the tool,
// column i = R_Bi (e_z × s_i).
std::array<MVec3, kNumJoints> MpfiJacobian(const ur::UrModel& m, const Box& box) {
  std::array<Mi, kNumJoints> ct, st, ca, sa;
  for (int i = 0; i < kNumJoints; ++i) {
    const Mi th = Mi(box[i].lo, box[i].hi) + Mi(m.dh[i].theta_offset_rad);
    ct[i] = Cos(th);
    st[i] = Sin(th);
    ca[i] = Cos(Mi(m.dh[i].alpha_rad));
    sa[i] = Sin(Mi(m.dh[i].alpha_rad));
  }
  std::array<MVec3, kNumJoints + 1> s;
  for (int r = 0; r < 3; ++r) s[kNumJoints][r] = Mi(m.T_flange_tool(r, 3));
  for (int i = kNumJoints - 1; i >= 0; --i) {
    const MVec3& n = s[i + 1];
    const Mi vx = n[0] + Mi(m.dh[i].a_m);
    const Mi vy = ca[i] * n[1] - sa[i] * n[2];
    const Mi vz = sa[i] * n[1] + ca[i] * n[2] + Mi(m.dh[i].d_m);
    s[i] = {ct[i] * vx - st[i] * vy, st[i] * vx + ct[i] * vy, vz};
  }
  const Matrix4d T0 = m.BaseTransform();
  MMat3 R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R[r][c] = Mi(T0(r, c));
  }
  std::array<MVec3, kNumJoints> J;
  for (int i = 0; i < kNumJoints; ++i) {
    const MVec3 zs{-s[i][1], s[i][0], Mi(0.0)};
    for (int r = 0; r < 3; ++r) J[i][r] = R[r][0] * zs[0] + R[r][1] * zs[1] + R[r][2] * zs[2];
    if (i + 1 == kNumJoints) break;
    const MMat3 Ri{{{ct[i], -(st[i] * ca[i]), st[i] * sa[i]},
                    {st[i], ct[i] * ca[i], -(ct[i] * sa[i])},
                    {Mi(0.0), sa[i], ca[i]}}};
    MMat3 Rn;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        Rn[r][c] = R[r][0] * Ri[0][c] + R[r][1] * Ri[1][c] + R[r][2] * Ri[2][c];
    }
    R = Rn;
  }
  return J;
}

// MPFI Gram matrix of a double 3×6 matrix minus t² I.
MMat3 GramMinus(const Matrix36d& A, double t) {
  MMat3 M;
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      Mi acc(0.0);
      for (int k = 0; k < 6; ++k) acc = acc + Mi(A(i, k)) * Mi(A(j, k));
      if (i == j) acc = acc - Sqr(Mi(t));
      M[i][j] = M[j][i] = acc;
    }
  }
  return M;
}

// (P1) for one box: the rigorous lower bound of σ_min(J_pos) (Weyl with the entry midpoints).
double MpfiSigmaLower(const ur::UrModel& m, const Box& box) {
  const auto J = MpfiJacobian(m, box);
  Matrix36d Jm;
  Mi dist2(0.0);
  for (int c = 0; c < kNumJoints; ++c) {
    for (int r = 0; r < 3; ++r) {
      Jm(r, c) = J[c][r].mid();
      const Mi dev = Abs(J[c][r] - Mi(Jm(r, c)));
      dist2 = dist2 + Sqr(Mi(dev.hi()));
    }
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> es;
  es.computeDirect(Jm * Jm.transpose(), Eigen::EigenvaluesOnly);
  double t = std::sqrt(std::max(0.0, es.eigenvalues()(0))) * (1.0 - 1e-10);
  while (t > 0.0 && !CholeskyPositive(GramMinus(Jm, t))) t *= 0.5;
  if (!(t > 0.0)) return 0.0;
  return (Mi(t) - Sqrt(dist2)).lo();
}

}  // namespace

namespace {

// The verified constants the leaves are evaluated with.
struct Verified {
  double lmin = 0, lmax = 0, H = 0, c_rig = 0, c_excess = 0, G_max = 0, qd_min = 0, U_box_sq = 0;
  double y_rho = 0, y_max = 0;
};

class Checker {
 public:
  Checker(const lyapunov::Certificate& c, const CheckOptions& o, CheckSummary* out)
      : c_(c), o_(o), out_(out) {}

  void Fail(const std::string& obligation, const std::string& path, const std::string& message) {
    ++out_->failures_total;
    if (static_cast<int>(out_->failures.size()) < o_.max_failures_listed) {
      out_->failures.push_back({obligation, path, message});
    }
  }
  // Records a failed constant check when !ok.
  void Need(bool ok, const std::string& name, const std::string& message) {
    if (!ok) Fail("P0", name, message);
  }
  bool VerifyConstants(Verified* v);
  void VerifyReference(Verified* v);
  void CheckJointLeaves();
  void CheckErrorLeaves(const Verified& v);

 private:
  const lyapunov::Certificate& c_;
  const CheckOptions& o_;
  CheckSummary* out_;
};

std::string Num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

MMat3 LLt(const Matrix3d& L) {
  MMat3 M;
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      Mi acc(0.0);
      for (int k = 0; k < 3; ++k) acc = acc + Mi(L(i, k)) * Mi(L(j, k));
      M[i][j] = M[j][i] = acc;
    }
  }
  return M;
}

Mi MpfiRemainderBound(const ur::UrModel& m) {
  Mi w2(0.0);
  for (int r = 0; r < 3; ++r) w2 = w2 + Sqr(Mi(m.T_flange_tool(r, 3)));
  std::array<Mi, kNumJoints> L;
  Mi acc = Sqrt(w2);
  for (int j = kNumJoints - 1; j >= 0; --j) {
    acc = acc + Sqrt(Sqr(Mi(m.dh[j].a_m)) + Sqr(Mi(m.dh[j].d_m)));
    L[j] = acc;
  }
  double H = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    Mi row(0.0);
    for (int j = 0; j < kNumJoints; ++j) row = row + L[std::max(i, j)];
    H = std::max(H, row.hi());
  }
  return Mi(H);
}

bool Checker::VerifyConstants(Verified* v) {
  const auto& f = c_.filter;
  v->lmin = c_.constant("lambda_min_LLt");
  v->lmax = c_.constant("lambda_max_LLt");
  MMat3 lo = LLt(f.L), hi = LLt(f.L);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) hi[i][j] = -hi[i][j];
    lo[i][i] = lo[i][i] - Mi(v->lmin);
    hi[i][i] = hi[i][i] + Mi(v->lmax);
  }
  Need(v->lmin > 0 && CholeskyPositive(lo), "lambda_min_LLt",
       "L Lᵀ − t I is not positive definite");
  Need(CholeskyPositive(hi), "lambda_max_LLt", "t I − L Lᵀ is not positive definite");
  v->H = c_.constant("H_rig_m");
  const Mi H = MpfiRemainderBound(c_.model);
  Need(v->H >= H.hi(), "H_rig_m", "below the MPFI bound " + Num(H.hi()));
  const Mi T(f.sample_time_s);
  const Mi c_rig = Mi(0.5) * Sqr(T) * Mi(v->H) * Sqrt(Mi(v->lmax));
  v->c_rig = c_.constant("c_rig");
  Need(v->c_rig >= c_rig.hi(), "c_rig", "below ½T²H√λ_max = " + Num(c_rig.hi()));
  v->c_excess = c_.constant("c_excess");
  Need(v->c_excess >= std::max(0.0, (Mi(v->c_rig) - Mi(f.c)).hi()), "c_excess",
       "below (c_rig − c_f)⁺");
  Need(!c_.filter_covers_remainder || v->c_rig <= f.c, "filter_covers_remainder",
       "claimed, but c_rig > c_f");
  v->qd_min = c_.constant("qd_min_rad_s");
  Need(v->qd_min == f.qd_max_rad_s.minCoeff(), "qd_min_rad_s", "not min_j q̇_max,j");
  Mi ub(0.0);
  for (int j = 0; j < kNumJoints; ++j) ub = ub + Sqr(Mi(f.qd_max_rad_s[j]));
  v->U_box_sq = c_.constant("U_box_sq");
  Need(v->U_box_sq >= ub.hi(), "U_box_sq", "below Σ q̇_max²");
  v->y_rho = c_.y_rho;
  v->y_max = c_.y_max;
  Need(v->y_rho <= (Sqrt(Mi(v->lmin)) * Mi(f.ball_radius_m)).lo(), "y_rho", "above √λ_min ρ_b");
  Need(v->y_max >= (Sqrt(Mi(v->lmax)) * Mi(c_.region.error_max_m)).hi(), "y_max", "below √λ_max E");
  Need(f.b_floor < v->y_rho, "b_floor", "b_f ≥ y_rho: the ball is not inside ‖e‖ < ρ_b");
  VerifyReference(v);
  return out_->failures_total == 0;
}

void Checker::VerifyReference(Verified* v) {
  const auto& r = c_.region.reference;
  v->G_max = c_.region.G_max_m;
  Need(v->G_max == c_.constant("G_max_m"), "G_max_m", "region and constants differ");
  if (r.type != controller::TrajectoryType::kEllipse) {
    out_->notes.push_back("G_max of the '" + c_.region.reference_type + "' reference is sampled (" +
                          c_.region.G_max_how + "): accepted as recorded, not re-proved");
    return;
  }
  Mi n2(0.0);
  for (int i = 0; i < 3; ++i) n2 = n2 + Sqr(Mi(r.axis_sin_m[i])) + Sqr(Mi(r.axis_cos_m[i]));
  const Mi G = Mi(c_.filter.sample_time_s) * Abs(Mi(r.angular_speed_rad_s)) * Sqrt(n2);
  Need(v->G_max >= G.hi(), "G_max_m", "below T|ω|√(‖a_sin‖² + ‖a_cos‖²) = " + Num(G.hi()));
}

void Checker::CheckJointLeaves() {
  std::vector<int> branched, fixed;
  JointSplitPlan(c_.model, &branched, &fixed);
  if (branched != c_.branched_joints || fixed != c_.fixed_joints) {
    Fail("P1", "", "the branched and fixed joints differ from the model's split plan");
    return;
  }
  for (double x : c_.fixed_values_rad) {
    if (x != 0.0) Fail("P1", "", "a fixed joint is not held at 0");
  }
  const Box root = JointRootBox(c_.region.q_min_rad, c_.region.q_max_rad, fixed);
  const auto& L = c_.joint_leaves;
  for (std::size_t i = 0; i < L.path.size(); ++i) {
    // Excluded and undecided leaves are not part of the region: nothing to re-prove.
    if (L.status[i] == 'x' || L.status[i] == 'u') continue;
    ++out_->joint_leaves_checked;
    if (L.status[i] != 'p') {
      Fail("P1", L.path[i], std::string("leaf status '") + L.status[i] + "', not p, x or u");
      continue;
    }
    const double lower = MpfiSigmaLower(c_.model, BoxOfPath(root, branched, L.path[i]));
    if (!(lower >= c_.region.sigma_min_m)) {
      Fail("P1", L.path[i],
           "σ_min lower bound " + Num(lower) + " < s = " + Num(c_.region.sigma_min_m));
    }
  }
}

// β/y for y.lo > 0 and β for the leaf at 0 (MPFI), as in verify/certify.cc.
Mi BetaM(const lyapunov::Certificate& c, const Mi& y) {
  const auto& f = c.filter;
  const Mi b = Max(Sqrt(Mi(1.0) - Mi(f.alpha)) * y, Mi(f.b_floor));
  return b * (Mi(1.0) - Mi(f.margin_rel)) - Mi(f.margin_abs) - Mi(f.margin_actuator);
}

Mi BetaOverYM(const lyapunov::Certificate& c, const Mi& y) {
  const auto& f = c.filter;
  const Mi b = Max(Sqrt(Mi(1.0) - Mi(f.alpha)), Mi(f.b_floor) / y);
  return b * (Mi(1.0) - Mi(f.margin_rel)) - (Mi(f.margin_abs) + Mi(f.margin_actuator)) / y;
}

// (P2) with the recorded κ; "" when it holds, else why.
std::string Feasibility(const lyapunov::Certificate& c, const Verified& v, const Interval& y,
                        double kappa) {
  if (!(kappa > 0.0 && kappa <= 1.0)) return "κ = " + Num(kappa) + " is not in (0, 1]";
  const Mi k(kappa), T(c.filter.sample_time_s), s(c.region.sigma_min_m);
  const Mi U = (Mi(v.G_max) + k * (Mi(y.hi) / Sqrt(Mi(v.lmin)))) / (T * s);
  if (!(U.hi() <= v.qd_min)) return "U = " + Num(U.hi()) + " > qd_min";
  const Mi om = Sqr(Mi(1.0) - k), U2(0.0, Sqr(Mi(U.hi())).hi()), c2 = Mi(2.0) * Mi(c.filter.c);
  const Mi yi(y.lo, y.hi);
  Mi F;
  if (y.lo > 0.0) {
    const Mi bo = BetaOverYM(c, yi);
    F = om - Sqr(bo) + c2 * bo * (U2 / yi);
  } else {
    const Mi beta = BetaM(c, yi);
    F = om * Sqr(yi) + c2 * beta * U2 - Sqr(beta);
  }
  if (!F.negative()) return "(P2) upper bound " + Num(F.hi()) + " ≥ 0";
  return "";
}

// (P3) at the leaf's end points inside [y_rho, y_max]; "" when D(y) < y there.
std::string Decrease(const lyapunov::Certificate& c, const Verified& v, const Interval& y) {
  if (y.hi < v.y_rho) return "";
  for (double p : {std::max(y.lo, v.y_rho), y.hi}) {
    const Mi D =
        BetaM(c, Mi(p)) + Mi(c.filter.margin_actuator) + Mi(v.c_excess) * Mi(v.U_box_sq) - Mi(p);
    if (!D.negative()) return "D(y) − y = " + Num(D.hi()) + " ≥ 0 at y = " + Num(p);
  }
  return "";
}

void Checker::CheckErrorLeaves(const Verified& v) {
  const auto& L = c_.error_leaves;
  const Box root{Interval(0.0, v.y_max)};
  for (std::size_t i = 0; i < L.path.size(); ++i) {
    ++out_->error_leaves_checked;
    if (L.status[i] != 'p') {
      Fail("P2", L.path[i], std::string("leaf status '") + L.status[i] + "', not proved");
      continue;
    }
    const Interval y = BoxOfPath(root, {0}, L.path[i])[0];
    std::string why = Feasibility(c_, v, y, L.kappa[i]);
    if (!why.empty()) {
      Fail("P2", L.path[i], why);
      continue;
    }
    why = Decrease(c_, v, y);
    if (!why.empty()) Fail("P3", L.path[i], why);
  }
}

}  // namespace

std::string CheckSummary::FullReport() const {
  std::string s = std::string("lyapac certify --check: ") + (passed ? "PASSED" : "FAILED") + "\n";
  s += "  proved joint leaves re-checked (P1): " + std::to_string(joint_leaves_checked) +
       " (excluded and undecided leaves are not in the region; coverage checked over all)\n";
  s += "  y leaves re-checked (P2, P3): " + std::to_string(error_leaves_checked) + "\n";
  s += "  failures: " + std::to_string(failures_total) + "\n";
  for (const CheckFailure& f : failures) {
    s += "    " + f.obligation + " " + (f.path.empty() ? "-" : f.path) + ": " + f.message + "\n";
  }
  for (const std::string& n : notes) s += "  note: " + n + "\n";
  char b[64];
  std::snprintf(b, sizeof b, "  wall time: %.3f s\n", wall_time_s);
  return s + b;
}

CheckSummary CheckCertificate(const lyapunov::Certificate& c, const CheckOptions& options) {
  std::string why;
  if (!FloatingPointEnvironmentIsSound(&why)) throw std::runtime_error("certify --check: " + why);
  const auto t0 = std::chrono::steady_clock::now();
  g_precision = options.precision_bits;
  CheckSummary out;
  Checker k(c, options, &out);
  if (!c.holds) k.Fail("claim", "", "the certificate does not claim to hold: " + c.statement);
  if (c.shard_count != 1) k.Fail("claim", "", "a shard, not a whole certificate");
  if (!CheckCoverage(c.joint_leaves.path, &why)) k.Fail("coverage", "", "joint leaves: " + why);
  if (!CheckCoverage(c.error_leaves.path, &why)) k.Fail("coverage", "", "y leaves: " + why);
  Verified v;
  k.VerifyConstants(&v);
  k.CheckJointLeaves();
  k.CheckErrorLeaves(v);
  out.passed = out.failures_total == 0;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace lyapac::certify
