#include "certify/certify.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "certify/interval_barrier.h"
#include "ur/kinematics.h"

namespace lyapac::certify {

using lyapunov::Certificate;
using lyapunov::LeafStatus;
using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double SmallestEigenvalue(const Matrix3d& M) {
  Eigen::SelfAdjointEigenSolver<Matrix3d> es;
  es.computeDirect(M, Eigen::EigenvaluesOnly);
  return es.eigenvalues()(0);
}

double LargestEigenvalue(const Matrix3d& M) {
  Eigen::SelfAdjointEigenSolver<Matrix3d> es;
  es.computeDirect(M, Eigen::EigenvaluesOnly);
  return es.eigenvalues()(2);
}

// Interval enclosure of A Aᵀ for a double 3×6 matrix (upper triangle mirrored).
IMat3 GramOf(const Matrix36d& A) {
  IMat3 M;
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      Interval acc(0.0);
      for (int k = 0; k < 6; ++k) acc += Interval(A(i, k)) * Interval(A(j, k));
      M[i][j] = M[j][i] = acc;
    }
  }
  return M;
}

}  // namespace

bool IntervalCholeskyPositive(const IMat3& M) {
  // L L ᵀ = M with interval entries; positive pivots for every member ⇒ every symmetric member
  // is positive definite.
  Interval L[3][3];
  for (int j = 0; j < 3; ++j) {
    Interval piv = M[j][j];
    for (int k = 0; k < j; ++k) piv -= Sqr(L[j][k]);
    if (!(piv.lo > 0.0)) return false;
    L[j][j] = Sqrt(piv);
    for (int i = j + 1; i < 3; ++i) {
      Interval v = M[j][i];
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
      L[i][j] = v / L[j][j];
    }
  }
  return true;
}

bool EigenBoundsOfLLt(const Matrix3d& L, double* lambda_min_lower, double* lambda_max_upper) {
  Eigen::Matrix<double, 3, 6> A = Eigen::Matrix<double, 3, 6>::Zero();
  A.leftCols<3>() = L;
  const IMat3 Q = GramOf(A);
  const Matrix3d Qf = L * L.transpose();
  const double l_min = SmallestEigenvalue(Qf), l_max = LargestEigenvalue(Qf);
  bool have_min = false, have_max = false;
  // The tightest relative offset the interval Cholesky confirms (the offset must exceed the
  // rounding of L Lᵀ and of the float eigenvalues).
  for (double rel : {1e-14, 1e-12, 1e-9, 1e-6}) {
    IMat3 lo = Q, hi = Q;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) hi[i][j] = -Q[i][j];
    }
    const double t_min = l_min * (1.0 - rel), t_max = l_max * (1.0 + rel);
    for (int i = 0; i < 3; ++i) {
      lo[i][i] = Q[i][i] - Interval(t_min);
      hi[i][i] = Interval(t_max) - Q[i][i];
    }
    if (!have_min && t_min > 0.0 && IntervalCholeskyPositive(lo)) {
      *lambda_min_lower = t_min;
      have_min = true;
    }
    if (!have_max && IntervalCholeskyPositive(hi)) {
      *lambda_max_upper = t_max;
      have_max = true;
    }
  }
  return have_min && have_max;
}

namespace {

// L_j = Σ_{k ≥ j} √(a_k² + d_k²) + ‖w‖ bounds ‖p − o_j‖ (o_j on joint j's axis).
std::array<Interval, kNumJoints> ReachBounds(const ur::UrModel& model) {
  Interval w2(0.0);
  for (int r = 0; r < 3; ++r) w2 += Sqr(Interval(model.T_flange_tool(r, 3)));
  std::array<Interval, kNumJoints> Lj;
  Interval acc = Sqrt(w2);
  for (int j = kNumJoints - 1; j >= 0; --j) {
    acc += Sqrt(Sqr(Interval(model.dh[j].a_m)) + Sqr(Interval(model.dh[j].d_m)));
    Lj[j] = acc;
  }
  return Lj;
}

}  // namespace

double JacobianBoundUpper(const ur::UrModel& model) {
  // ‖J‖₂ ≤ ‖J‖_F, column j = z_j × (p − o_j) of norm ≤ L_j.
  Interval sum(0.0);
  for (const Interval& l : ReachBounds(model)) sum += Sqr(l);
  return Sqrt(sum).hi;
}

double RemainderBoundUpper(const ur::UrModel& model) {
  const std::array<Interval, kNumJoints> Lj = ReachBounds(model);
  double H = 0.0;
  for (int i = 0; i < kNumJoints; ++i) {
    Interval row(0.0);
    for (int j = 0; j < kNumJoints; ++j) row += Lj[std::max(i, j)];
    H = std::max(H, row.hi);
  }
  return H;
}

void JointSplitPlan(const ur::UrModel& model, std::vector<int>* branched, std::vector<int>* fixed) {
  // The TCP is on joint 6's axis when a_6 = 0, α_6 = 0 and the tool translation has no x, y:
  // then frame 5's TCP vector does not depend on q6.
  const ur::DhJoint& j6 = model.dh[kNumJoints - 1];
  const bool on_axis = j6.a_m == 0.0 && j6.alpha_rad == 0.0 && model.T_flange_tool(0, 3) == 0.0 &&
                       model.T_flange_tool(1, 3) == 0.0;
  *branched = {1, 2, 3, 4};
  *fixed = {0};
  if (on_axis) {
    fixed->push_back(5);
  } else {
    branched->push_back(5);
  }
}

Box JointRootBox(const Vector6d& q_min, const Vector6d& q_max, const std::vector<int>& fixed) {
  Box box(kNumJoints);
  for (int i = 0; i < kNumJoints; ++i) box[i] = Interval(q_min[i], q_max[i]);
  for (int i : fixed) box[i] = Interval(0.0);
  return box;
}

namespace {

JointBox ToJointBox(const Box& b) {
  JointBox q;
  for (int i = 0; i < kNumJoints; ++i) q[i] = b[i];
  return q;
}

// Rigorous lower bound of σ_min of a double 3×6 matrix (0 if Cholesky cannot confirm any t).
double SigmaMinLowerOfPoint(const Matrix36d& Jm) {
  const Matrix3d G = Jm * Jm.transpose();
  double t = std::sqrt(std::max(0.0, SmallestEigenvalue(G)));
  const IMat3 Gi = GramOf(Jm);
  for (int attempt = 0; attempt < 4 && t > 0.0; ++attempt) {
    t *= attempt == 0 ? (1.0 - 1e-10) : 0.5;
    IMat3 M = Gi;
    for (int i = 0; i < 3; ++i) M[i][i] = Gi[i][i] - Sqr(Interval(t));
    if (IntervalCholeskyPositive(M)) return t;
  }
  return 0.0;
}

}  // namespace

namespace {

// ∂J_rc/∂q_i over the box of K: (z_min(i,c) × J_max(i,c))_r (certify/interval_barrier.h).
Interval JacobianPartial(const IntervalKinematics& K, int r, int c, int i) {
  const IVec3& z = K.z[std::min(i, c)];
  const IVec3& j = K.J_col[std::max(i, c)];
  const int r1 = (r + 1) % 3, r2 = (r + 2) % 3;
  return z[r1] * j[r2] - z[r2] * j[r1];
}

// Weyl around J(q_m): σ_min(J(q)) ≥ σ_min(J_c) − ‖J(q) − J_c‖_F for the double matrix J_c. J_c
// is the midpoint of J's enclosure over the box; with the point kinematics Km at the box's
// midpoint q_m (nullptr: none) each entry's deviation is also bounded by the mean-value form
// |J_c − J(q_m)| + Σ_i |∂J/∂q_i(box)| |q_i − q_m,i|, ∂J_c/∂q_i = z_min(i,c) × J_max(i,c), with J_c
// then the midpoint of J(q_m)'s thin enclosure — the smaller of the two bounds is used.
double SigmaMinLowerOfKinematics(const IntervalKinematics& K, const IntervalKinematics* Km,
                                 const Box* box) {
  Matrix36d Jc;
  std::array<std::array<double, kNumJoints>, 3> dev;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < kNumJoints; ++c) {
      const Interval& e = K.J(r, c);
      if (!e.is_finite()) return 0.0;
      Jc(r, c) = e.mid();
      dev[r][c] = std::max(NextUp(e.hi - Jc(r, c)), NextUp(Jc(r, c) - e.lo));
    }
  }
  const auto lower_of = [&](const Matrix36d& center) {
    Interval dist2(0.0);  // ‖J − J_c‖_F² over the box, upper
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < kNumJoints; ++c) dist2 += Sqr(Interval(dev[r][c]));
    }
    return std::max(0.0, (Interval(SigmaMinLowerOfPoint(center)) - Sqrt(dist2)).lo);
  };
  const double naive = lower_of(Jc);
  if (Km == nullptr) return naive;
  Matrix36d Jm;
  for (int c = 0; c < kNumJoints; ++c) {
    for (int r = 0; r < 3; ++r) {
      const Interval& m = Km->J(r, c);
      if (!m.is_finite()) return naive;
      Jm(r, c) = m.mid();
      Interval d(std::max(NextUp(m.hi - Jm(r, c)), NextUp(Jm(r, c) - m.lo)));
      for (int i = 0; i < kNumJoints; ++i) {
        const Interval& x = (*box)[i];
        d += Interval(JacobianPartial(K, r, c, i).mag()) *
             Interval(NextUp(std::max(x.hi - x.mid(), x.mid() - x.lo)));
      }
      dev[r][c] = NextUp(d.hi);
    }
  }
  return std::max(naive, lower_of(Jm));
}

// σ_min(J(q)) ≥ s for every q of the box, by an interval Cholesky of VᵀM(q)V − s²(1 + δ)I, M = J
// Jᵀ, V the float eigenvectors of M at the midpoint and σ_max(V)² ≤ 1 + δ confirmed (then
// λ_min(M) ≥ λ_min(VᵀMV)/σ_max(V)² > s²). J's entries are the enclosure over the box intersected
// with the mean-value form J(q_m) + Σ_i ∂J/∂q_i(box)(q_i − q_m,i). In V's basis the entries
// coupling the small direction to the large ones enter the pivots squared over the large
// eigenvalues, so this proves boxes far wider than Weyl's bound with ‖ΔJ‖_F.
bool SigmaAtLeastPreconditioned(const IntervalKinematics& K, const IntervalKinematics& Km,
                                const Box& box, double s) {
  std::array<std::array<Interval, kNumJoints>, 3> J;
  Matrix36d Jm;
  for (int c = 0; c < kNumJoints; ++c) {
    for (int r = 0; r < 3; ++r) {
      Interval mv = Km.J(r, c);
      for (int i = 0; i < kNumJoints; ++i) {
        mv += JacobianPartial(K, r, c, i) * (box[i] - Interval(box[i].mid()));
      }
      const Interval& e = K.J(r, c);
      J[r][c] = Interval(std::max(e.lo, mv.lo), std::min(e.hi, mv.hi));
      if (!J[r][c].is_finite() || J[r][c].lo > J[r][c].hi) return false;
      Jm(r, c) = Km.J(r, c).mid();
    }
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(Jm * Jm.transpose());
  const Matrix3d V = es.eigenvectors();
  constexpr double kDelta = 1e-9;
  IMat3 G;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      Interval acc(0.0);
      for (int r = 0; r < 3; ++r) acc += Interval(V(r, a)) * Interval(V(r, b));
      G[a][b] = (a == b ? Interval(1.0 + kDelta) : Interval(0.0)) - acc;
    }
  }
  if (!IntervalCholeskyPositive(G)) return false;
  std::array<std::array<Interval, kNumJoints>, 3> Jp;
  for (int a = 0; a < 3; ++a) {
    for (int c = 0; c < kNumJoints; ++c) {
      Interval acc(0.0);
      for (int r = 0; r < 3; ++r) acc += Interval(V(r, a)) * J[r][c];
      Jp[a][c] = acc;
    }
  }
  const Interval t = Sqr(Interval(s)) * Interval(1.0 + kDelta);
  IMat3 M;
  for (int a = 0; a < 3; ++a) {
    for (int b = a; b < 3; ++b) {
      Interval acc(0.0);
      for (int c = 0; c < kNumJoints; ++c) acc += a == b ? Sqr(Jp[a][c]) : Jp[a][c] * Jp[b][c];
      M[a][b] = M[b][a] = a == b ? acc - t : acc;
    }
  }
  return IntervalCholeskyPositive(M);
}

// An enclosure of h over the box of K (Km: the point kinematics at its midpoint): the order-0
// enclosure, intersected with the mean-value form h(q_m) + Σ_j ∂_j h(box)(q_j − q_m,j) unless
// the order-0 one already lies below `below` or above `above`. False when e₂'s enclosure
// reaches 0 over the box.
bool BarrierEnclosureOfKinematics(const Box& box, const IntervalKinematics& K,
                                  const IntervalKinematics& Km, double below, double above,
                                  Interval* out) {
  if (!IntervalBarrierValue(K, out)) return false;
  if (out->hi < below || out->lo >= above) return true;
  Interval h;
  std::array<Interval, kNumJoints> grad;
  if (!IntervalBarrierGradient(K, &h, &grad)) return true;
  Interval mv;
  if (!IntervalBarrierValue(Km, &mv)) return true;
  for (int j = 0; j < kNumJoints; ++j) mv += grad[j] * (box[j] - Interval(box[j].mid()));
  *out = Interval(std::max(out->lo, mv.lo), std::min(out->hi, mv.hi));
  return true;
}

}  // namespace

double SigmaMinLowerBound(const ur::UrModel& model, const Box& box) {
  IntervalKinematics K;
  ComputeIntervalKinematics(model, ToJointBox(box), &K);
  return SigmaMinLowerOfKinematics(K, nullptr, nullptr);
}

BoxResult EvaluateJointBox(const ur::UrModel& model, const Box& box, double s) {
  BoxResult r;
  r.data.fill(kNaN);
  r.data[0] = SigmaMinLowerBound(model, box);
  if (r.data[0] >= s) {
    r.decision = BoxDecision::kProved;
    return r;
  }
  Vector6d q_mid;
  for (int i = 0; i < kNumJoints; ++i) q_mid[i] = box[i].mid();
  ur::Ur10Data data(model);
  ur::ComputeKinematics(model, q_mid, &data);
  const Matrix3d G = data.J_position * data.J_position.transpose();
  r.data[1] = std::sqrt(std::max(0.0, SmallestEigenvalue(G)));
  r.decision = r.data[1] < s ? BoxDecision::kExcluded : BoxDecision::kSplit;
  return r;
}

double BarrierUpperBound(const ur::UrModel& model, const Box& box) {
  IntervalKinematics K, Km;
  ComputeIntervalKinematics(model, ToJointBox(box), &K);
  JointBox mid;
  for (int i = 0; i < kNumJoints; ++i) mid[i] = Interval(box[i].mid());
  ComputeIntervalKinematics(model, mid, &Km);
  const double inf = std::numeric_limits<double>::infinity();
  Interval h;
  return BarrierEnclosureOfKinematics(box, K, Km, -inf, inf, &h) ? h.hi : inf;
}

BoxResult EvaluateJointBoxBarrier(const ur::UrModel& model, const Box& box, double s,
                                  double h_min) {
  BoxResult r;
  r.data.fill(kNaN);
  IntervalKinematics K, Km;
  ComputeIntervalKinematics(model, ToJointBox(box), &K);
  JointBox mid;
  for (int i = 0; i < kNumJoints; ++i) mid[i] = Interval(box[i].mid());
  ComputeIntervalKinematics(model, mid, &Km);
  r.data[0] = SigmaMinLowerOfKinematics(K, &Km, &box);
  if (r.data[0] >= s || SigmaAtLeastPreconditioned(K, Km, box, s)) {
    r.data[0] = std::max(r.data[0], s);
    r.decision = BoxDecision::kProved;
    return r;
  }
  // The factor 1 + 1e-12 covers the base rotation (see certify.h), on both sides.
  const Interval base(1.0 + 1e-12);
  const double below = (Interval(h_min) / base).lo;   // h_hi < below: under the barrier
  const double above = (Sqr(Interval(s)) * base).hi;  // h_lo ≥ above: σ_min ≥ s
  Interval h;
  if (BarrierEnclosureOfKinematics(box, K, Km, below, above, &h)) {
    r.data[2] = h.hi;
    if (h.lo >= above) {
      // σ_min² ≥ h (h ≤ λ_min(JJᵀ)): proved, with √(h_lo / (1 + 1e-12)) ≥ s.
      r.data[0] = std::max({r.data[0], s, Sqrt(Interval(h.lo) / base).lo});
      r.decision = BoxDecision::kProved;
      return r;
    }
    if (h.hi < below) {
      r.decision = BoxDecision::kBelowBarrier;
      return r;
    }
  }
  r.decision = BoxDecision::kSplit;
  return r;
}

double KappaCandidate(int j) { return std::exp2(-j / 8.0); }

namespace {

// The filter's β(y) = b(y)(1 − margin_rel) − margin_abs − margin_actuator over an interval y,
// b(y) = max(√(1 − α) y, y − δ, b_f) (the y − δ term when δ > 0; the actuator margin:
// lyapunov_filter.h "The actuator").
Interval Beta(const ErrorObligationData& d, const Interval& y) {
  const Interval root = Sqrt(Interval(1.0) - Interval(d.alpha));
  Interval b = Max(root * y, Interval(d.b_floor));
  if (d.decrease_step > 0.0) b = Max(b, y - Interval(d.decrease_step));
  return b * (Interval(1.0) - Interval(d.margin_rel)) - Interval(d.margin_abs) -
         Interval(d.margin_actuator);
}

// β(y)/y for y.lo > 0: max(√(1 − α), 1 − δ/y, b_f/y)(1 − margin_rel) − (margin_abs +
// margin_actuator)/y.
Interval BetaOverY(const ErrorObligationData& d, const Interval& y) {
  const Interval root = Sqrt(Interval(1.0) - Interval(d.alpha));
  Interval b = Max(root, Interval(d.b_floor) / y);
  if (d.decrease_step > 0.0) b = Max(b, Interval(1.0) - Interval(d.decrease_step) / y);
  return b * (Interval(1.0) - Interval(d.margin_rel)) -
         (Interval(d.margin_abs) + Interval(d.margin_actuator)) / y;
}

}  // namespace

bool FeasibilityUpper(const ErrorObligationData& d, const Interval& y, double kappa,
                      double* U_upper, double* upper) {
  const Interval k(kappa);
  const Interval e_max = Interval(y.hi) / Interval(d.sqrt_lambda_min_lower);
  const Interval U = (Interval(d.G_max) + k * e_max) / (Interval(d.T) * Interval(d.s));
  *U_upper = U.hi;
  const Interval one_minus = Sqr(Interval(1.0) - k);
  const Interval U2(0.0, Sqr(Interval(U.hi)).hi);
  const Interval c2 = Interval(2.0) * Interval(d.c_f);
  Interval F;
  if (y.lo > 0.0) {
    const Interval bo = BetaOverY(d, y);
    F = one_minus - Sqr(bo) + c2 * bo * (U2 / y);
  } else {
    const Interval beta = Beta(d, y);
    F = one_minus * Sqr(y) + c2 * beta * U2 - Sqr(beta);
  }
  *upper = F.hi;
  return U.hi <= d.qd_min;
}

double DecreaseUpper(const ErrorObligationData& d, double y) {
  // The sent command u_s and any w ∈ W: ‖Lᵀe(k+1)‖ ≤ ‖Au_s − d‖ + c_rig‖u_s‖² + m_w ≤ β + m_q
  // + (c_rig − c_f)⁺ U_box² + m_w, and P0 checked m_w + m_q ≤ margin_actuator.
  const Interval D = Beta(d, Interval(y)) + Interval(d.margin_actuator) +
                     Interval(d.c_excess_upper) * Interval(d.U_box_sq_upper);
  return (D - Interval(y)).hi;
}

namespace {

// The best κ for a leaf: the smallest upper bound among the candidates with U ≤ qd_min.
bool BestKappa(const ErrorObligationData& d, const Interval& y, double* kappa, double* U,
               double* upper) {
  bool any = false;
  *upper = std::numeric_limits<double>::infinity();
  for (int j = 0; j < kKappaCandidates; ++j) {
    double Uj, fj;
    if (!FeasibilityUpper(d, y, KappaCandidate(j), &Uj, &fj)) continue;
    if (!any || fj < *upper) {
      *kappa = KappaCandidate(j);
      *U = Uj;
      *upper = fj;
      any = true;
    }
  }
  return any;
}

}  // namespace

BoxResult EvaluateErrorLeaf(const ErrorObligationData& d, const Interval& y) {
  BoxResult r;
  r.data = {kNaN, kNaN, kNaN, kNaN};
  double kappa = kNaN, U = kNaN, F = kNaN;
  if (!BestKappa(d, y, &kappa, &U, &F) || !(F < 0.0)) {
    r.data = {kappa, U, F, kNaN};
    double k2, U2, F2;
    const double ym = y.mid();
    const bool point_ok = BestKappa(d, Interval(ym), &k2, &U2, &F2) && F2 < 0.0;
    // A failure at the midpoint is real, but a wide leaf is split further so that the first
    // failing leaf (depth first, lower y first) says where in y the obligation starts to fail.
    const bool narrow = y.hi - y.lo <= d.localize_width;
    r.decision = point_ok || !narrow ? BoxDecision::kSplit : BoxDecision::kFailed;
    return r;
  }
  r.data = {kappa, U, F, kNaN};
  if (y.hi >= d.y_rho) {
    const double a = std::max(y.lo, d.y_rho);
    r.data[3] = std::max(DecreaseUpper(d, a), DecreaseUpper(d, y.hi));
    if (!(r.data[3] < 0.0)) {
      r.decision = BoxDecision::kFailed;
      return r;
    }
  }
  r.decision = BoxDecision::kProved;
  return r;
}

bool CertifyOptions::IsValid(std::string* why) const {
  if (!joints.IsValid(why)) return false;
  if (y_max_depth < 1 || y_max_depth > 62) {
    if (why) *why = "certify.y_max_depth: expected 1 … 62, got " + std::to_string(y_max_depth);
    return false;
  }
  if (y_max_leaves < 1) {
    if (why) *why = "certify.y_max_leaves: expected ≥ 1, got " + std::to_string(y_max_leaves);
    return false;
  }
  if (volume_samples < 0) {
    if (why) *why = "--volume-samples: expected ≥ 0, got " + std::to_string(volume_samples);
    return false;
  }
  if (!(seed_margin_rad >= 0.0 && seed_margin_rad <= 1.0)) {
    if (why) *why = "--seed-margin: expected 0 … 1 rad, got " + std::to_string(seed_margin_rad);
    return false;
  }
  return true;
}

}  // namespace lyapac::certify
