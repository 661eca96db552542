#include "certify/check_bounds.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "ur/types.h"

namespace lyapac::recheck {

bool CholeskyPositive(const std::vector<std::vector<Mi>>& M) {
  const int n = static_cast<int>(M.size());
  std::vector<std::vector<Mi>> L(n, std::vector<Mi>(n));
  for (int j = 0; j < n; ++j) {
    Mi pivot = M[j][j];
    for (int k = 0; k < j; ++k) pivot = pivot - Sqr(L[j][k]);
    if (!pivot.positive()) return false;
    L[j][j] = Sqrt(pivot);
    for (int i = j + 1; i < n; ++i) {
      Mi x = M[j][i];
      for (int k = 0; k < j; ++k) x = x - L[i][k] * L[j][k];
      L[i][j] = x / L[j][j];
    }
  }
  return true;
}

bool BaseRotationRatio(const Chain& chain, double* ratio_upper) {
  std::vector<std::vector<Mi>> G(3, std::vector<Mi>(3));
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Mi acc(0.0);
      for (int r = 0; r < 3; ++r) acc = acc + chain.base_R[r][i] * chain.base_R[r][j];
      G[i][j] = acc;
    }
  }
  for (double eps : {1e-15, 1e-12, 1e-9, 1e-6}) {
    // σ_min(R)² > a and σ_max(R)² < b for the doubles a, b themselves.
    const double a = 1.0 - eps, b = 1.0 + eps;
    auto lower = G, upper = G;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) upper[i][j] = -G[i][j];
      lower[i][i] = G[i][i] - Mi(a);
      upper[i][i] = Mi(b) - G[i][i];
    }
    if (CholeskyPositive(lower) && CholeskyPositive(upper)) {
      *ratio_upper = Sqrt(Mi(b) / Mi(a)).hi();
      return true;
    }
  }
  return false;
}

namespace {

// The point box at box's midpoint (CutPoint of each joint, as the leaves' cuts).
DBox MidpointOf(const DBox& box) {
  DBox mid = box;
  for (int i = 0; i < kJoints; ++i) mid.lo[i] = mid.hi[i] = CutPoint(box.lo[i], box.hi[i]);
  return mid;
}

std::array<Mi, kJoints> ToMi(const DBox& box) {
  std::array<Mi, kJoints> q;
  for (int i = 0; i < kJoints; ++i) q[i] = Mi(box.lo[i], box.hi[i]);
  return q;
}

// A lower bound t of σ_min over the enclosure Jm: MPFI Cholesky of Jm Jmᵀ − t²I, t from the
// float σ_min (0 when nothing can be confirmed).
double ConfirmedSigma(const MiJacobian& Jm, double sigma_float) {
  std::vector<std::vector<Mi>> G(3, std::vector<Mi>(3));
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      Mi acc(0.0);
      for (int k = 0; k < kJoints; ++k) acc = acc + (i == j ? Sqr(Jm[i][k]) : Jm[i][k] * Jm[j][k]);
      G[i][j] = G[j][i] = acc;
    }
  }
  double t = sigma_float * (1.0 - 1e-9);
  for (int attempt = 0; attempt < 6 && t > 0.0; ++attempt, t *= 0.5) {
    auto M = G;
    for (int i = 0; i < 3; ++i) M[i][i] = G[i][i] - Sqr(Mi(t));
    if (CholeskyPositive(M)) return t;
  }
  return 0.0;
}

// The mean-value form of J over the box (Hb: the FK's second derivatives over it, mid: its
// midpoint): |J_rj(q) − J_rj(q_m)| ≤ |Σ_k ∂²p_r/∂q_j∂q_k(box) (q_k − q_m,k)|, kept where it is
// below *dev.
void NarrowByMeanValue(const MiHessian& Hb, const DBox& box, const DBox& mid,
                       std::array<std::array<double, kJoints>, 3>* dev) {
  std::array<Mi, kJoints> delta;
  for (int k = 0; k < kJoints; ++k) delta[k] = Mi(box.lo[k], box.hi[k]) - Mi(mid.lo[k]);
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kJoints; ++j) {
      Mi acc(0.0);
      for (int k = 0; k < kJoints; ++k) acc = acc + Hb[r][PairIndex(j, k)] * delta[k];
      (*dev)[r][j] = std::min((*dev)[r][j], acc.mag());
    }
  }
}

}  // namespace

SigmaBound SigmaBounder::Bound(const DBox& box, double s) {
  SigmaBound out;
  const DBox mid = MidpointOf(box);
  MiJacobian Jm, Jb;
  point_.Run(ToMi(mid));
  point_.Jacobian(&Jm);
  Matrix36d Jf;
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kJoints; ++j) Jf(r, j) = Jm[r][j].mid();
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> es;
  es.computeDirect(Jf * Jf.transpose(), Eigen::EigenvaluesOnly);
  out.at_mid = std::sqrt(std::max(0.0, es.eigenvalues()(0)));
  if (!(out.at_mid >= s)) return out;
  const double t = ConfirmedSigma(Jm, out.at_mid);
  // ‖J(q) − J(q_m)‖_F over the box from entrywise magnitudes.
  std::array<std::array<double, kJoints>, 3> dev;
  first_.Run(ToMi(box));
  first_.Jacobian(&Jb);
  auto lower_of = [&] {
    Mi d2(0.0);
    for (int r = 0; r < 3; ++r) {
      for (int j = 0; j < kJoints; ++j) d2 = d2 + Sqr(Mi(dev[r][j]));
    }
    return std::max(0.0, (Mi(t) - Sqrt(d2)).lo());
  };
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kJoints; ++j) dev[r][j] = (Jb[r][j] - Jm[r][j]).mag();
  }
  out.lower = lower_of();
  if (out.lower >= s) return out;
  // The mean-value form: J_rj(q) − J_rj(q_m) = Σ_k ∂²p_r/∂q_j∂q_k(ξ) (q_k − q_m,k), ξ in the box.
  out.second_order = true;
  MiHessian Hb;
  second_.Run(ToMi(box));
  second_.Hessian(&Hb);
  NarrowByMeanValue(Hb, box, mid, &dev);
  out.lower = lower_of();
  return out;
}

namespace {

// det N / e₂(N) over the enclosure of the symmetric 3×3 N, from above (+inf when det N or e₂(N)
// is not confirmed positive): det by cofactors along the first row, e₂ = ½((tr N)² − tr(N²)).
double DetOverE2Upper(const std::array<std::array<Mi, 3>, 3>& N) {
  const Mi det = N[0][0] * (N[1][1] * N[2][2] - N[1][2] * N[2][1]) -
                 N[0][1] * (N[1][0] * N[2][2] - N[1][2] * N[2][0]) +
                 N[0][2] * (N[1][0] * N[2][1] - N[1][1] * N[2][0]);
  const Mi tr = N[0][0] + N[1][1] + N[2][2];
  Mi tr_sq(0.0);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) tr_sq = tr_sq + N[i][j] * N[j][i];
  }
  const Mi e2 = Mi(0.5) * (Sqr(tr) - tr_sq);
  if (!(det.lo() > 0.0) || !(e2.lo() > 0.0)) return std::numeric_limits<double>::infinity();
  return (det / e2).hi();
}

// Value and gradient of a function over a box, in MPFI (the re-check's own order-1 jets).
struct Grad {
  Mi v;
  std::array<Mi, kJoints> d;
};

Grad operator+(const Grad& a, const Grad& b) {
  Grad o{a.v + b.v, {}};
  for (int k = 0; k < kJoints; ++k) o.d[k] = a.d[k] + b.d[k];
  return o;
}

Grad operator-(const Grad& a, const Grad& b) {
  Grad o{a.v - b.v, {}};
  for (int k = 0; k < kJoints; ++k) o.d[k] = a.d[k] - b.d[k];
  return o;
}

Grad operator*(const Grad& a, const Grad& b) {
  Grad o{a.v * b.v, {}};
  for (int k = 0; k < kJoints; ++k) o.d[k] = a.d[k] * b.v + a.v * b.d[k];
  return o;
}

using GradJacobian = std::array<std::array<Grad, kJoints>, 3>;

// J' = Vᵀ J as jets: J_rj = ∂p_r/∂q_j with its partials ∂²p_r/∂q_j∂q_k (H; none for a point).
GradJacobian Preconditioned(const Matrix3d& V, const MiJacobian& J, const MiHessian* H) {
  GradJacobian out;
  for (int a = 0; a < 3; ++a) {
    for (int j = 0; j < kJoints; ++j) {
      Grad g{Mi(0.0), {}};
      for (int k = 0; k < kJoints; ++k) g.d[k] = Mi(0.0);
      for (int r = 0; r < 3; ++r) {
        const Mi v(V(r, a));
        g.v = g.v + v * J[r][j];
        if (H == nullptr) continue;
        for (int k = 0; k < kJoints; ++k) g.d[k] = g.d[k] + v * (*H)[r][PairIndex(j, k)];
      }
      out[a][j] = g;
    }
  }
  return out;
}

// h(M') = det M' / e₂(M') and its gradient, M' = J' J'ᵀ, det by cofactors and e₂ as the sum of
// the principal 2×2 minors of M' (nearly diagonal at the midpoint, where V diagonalises M, so
// neither loses much to cancellation). False when e₂'s enclosure reaches 0.
bool HOfPreconditioned(const GradJacobian& J, Grad* h) {
  std::array<std::array<Grad, 3>, 3> M;
  for (int a = 0; a < 3; ++a) {
    for (int b = a; b < 3; ++b) {
      Grad acc = J[a][0] * J[b][0];
      for (int j = 1; j < kJoints; ++j) acc = acc + J[a][j] * J[b][j];
      M[a][b] = M[b][a] = acc;
    }
  }
  const Grad det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                   M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                   M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  const Grad e2 = (M[0][0] * M[1][1] - M[0][1] * M[0][1]) +
                  (M[0][0] * M[2][2] - M[0][2] * M[0][2]) + (M[1][1] * M[2][2] - M[1][2] * M[1][2]);
  if (!(e2.v.lo() > 0.0)) return false;
  // (det/e₂)' = (det' e₂ − det e₂')/e₂².
  h->v = det.v / e2.v;
  const Mi e2sq = Sqr(e2.v);
  for (int k = 0; k < kJoints; ++k) h->d[k] = (det.d[k] * e2.v - det.v * e2.d[k]) / e2sq;
  return true;
}

// Bounds of σ_min(V)² and σ_max(V)² for the float matrix V: 1 − δ and 1 + δ, each confirmed by
// MPFI Cholesky (of VᵀV − (1 − δ)I and (1 + δ)I − VᵀV); false when either cannot be. By
// Ostrowski, λ_k(VᵀMV) ∈ λ_k(M) [σ_min(V)², σ_max(V)²], and h = 1/Σ_k 1/λ_k, so
// h(VᵀMV)/σ_max(V)² ≤ h(M) ≤ h(VᵀMV)/σ_min(V)².
bool SigmaSquaredBounds(const Matrix3d& V, double* lower, double* upper) {
  constexpr double kDelta = 1e-9;
  std::vector<std::vector<Mi>> lo(3, std::vector<Mi>(3)), hi(3, std::vector<Mi>(3));
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      Mi acc(0.0);
      for (int r = 0; r < 3; ++r) acc = acc + Mi(V(r, a)) * Mi(V(r, b));
      lo[a][b] = a == b ? acc - Mi(1.0 - kDelta) : acc;
      hi[a][b] = a == b ? Mi(1.0 + kDelta) - acc : -acc;
    }
  }
  *lower = 1.0 - kDelta;
  *upper = 1.0 + kDelta;
  return CholeskyPositive(lo) && CholeskyPositive(hi);
}

}  // namespace

BarrierBoundResult BarrierBounder::Bound(const DBox& box, double h_min) {
  BarrierBoundResult out;
  const DBox mid = MidpointOf(box);
  MiJacobian Jm, Jb;
  point_.Run(ToMi(mid));
  point_.Jacobian(&Jm);
  std::array<std::array<Mi, 3>, 3> Mm;
  Matrix3d Mf;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Mi acc(0.0);
      for (int k = 0; k < kJoints; ++k) acc = acc + Jm[i][k] * Jm[j][k];
      Mm[i][j] = acc;
      Mf(i, j) = acc.mid();
    }
  }
  out.at_mid = Mf.determinant() / (0.5 * (Mf.trace() * Mf.trace() - (Mf * Mf).trace()));
  Mi norm_mid(0.0);
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kJoints; ++j) norm_mid = norm_mid + Sqr(Mi(Jm[r][j].mag()));
  }
  norm_mid = Sqrt(norm_mid);
  first_.Run(ToMi(box));
  first_.Jacobian(&Jb);
  std::array<std::array<double, kJoints>, 3> dev;
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kJoints; ++j) dev[r][j] = (Jb[r][j] - Jm[r][j]).mag();
  }
  const auto upper_of = [&] {
    Mi d2(0.0);
    for (int r = 0; r < 3; ++r) {
      for (int j = 0; j < kJoints; ++j) d2 = d2 + Sqr(Mi(dev[r][j]));
    }
    const Mi d = Sqrt(d2);
    const Mi eps = d * (norm_mid + d + norm_mid);  // ‖J(q)‖_F ≤ ‖J(q_m)‖_F + ‖ΔJ‖_F
    auto N = Mm;
    for (int i = 0; i < 3; ++i) N[i][i] = Mm[i][i] + Mi(eps.hi());
    return DetOverE2Upper(N);
  };
  out.upper = upper_of();
  if (out.upper < h_min) return out;
  out.second_order = true;
  MiHessian Hb;
  second_.Run(ToMi(box));
  second_.Hessian(&Hb);
  NarrowByMeanValue(Hb, box, mid, &dev);
  out.upper = std::min(out.upper, upper_of());
  if (out.upper < h_min) return out;
  // The mean-value form of h itself, preconditioned by the float eigenvectors V of M(q_m):
  // h(M(q)) ≤ h(M'(q))/σ_min(V)², M' = Vᵀ M V, and h(M'(q)) ∈ h(M'(q_m)) + Σ_k ∂_k h(M'(box))
  // (q_k − q_m,k).
  double lower = 0.0;
  out.upper = std::min(out.upper, MeanValue(box, Mf, Jm, /*second_done=*/true, &lower));
  return out;
}

double BarrierBounder::MeanValue(const DBox& box, const Matrix3d& Mf, const MiJacobian& Jm,
                                 bool second_done, double* lower) {
  *lower = 0.0;
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(Mf);
  const Matrix3d V = es.eigenvectors();
  double v2_lo = 0.0, v2_hi = 0.0;
  if (!SigmaSquaredBounds(V, &v2_lo, &v2_hi)) return std::numeric_limits<double>::infinity();
  MiJacobian J2;
  MiHessian Hb;
  if (!second_done) second_.Run(ToMi(box));
  second_.Jacobian(&J2);
  second_.Hessian(&Hb);
  Grad hb, hm;
  if (!HOfPreconditioned(Preconditioned(V, J2, &Hb), &hb) ||
      !HOfPreconditioned(Preconditioned(V, Jm, nullptr), &hm)) {
    return std::numeric_limits<double>::infinity();
  }
  Mi mv = hm.v;
  for (int k = 0; k < kJoints; ++k) {
    const Mi q_mid(CutPoint(box.lo[k], box.hi[k]));
    mv = mv + hb.d[k] * (Mi(box.lo[k], box.hi[k]) - q_mid);
  }
  *lower = std::max(0.0, (Mi(std::max(hb.v.lo(), mv.lo())) / Mi(v2_hi)).lo());
  return (Mi(std::min(hb.v.hi(), mv.hi())) / Mi(v2_lo)).hi();
}

double BarrierBounder::Lower(const DBox& box) {
  const DBox mid = MidpointOf(box);
  MiJacobian Jm;
  point_.Run(ToMi(mid));
  point_.Jacobian(&Jm);
  Matrix3d Mf;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Mi acc(0.0);
      for (int k = 0; k < kJoints; ++k) acc = acc + Jm[i][k] * Jm[j][k];
      Mf(i, j) = acc.mid();
    }
  }
  double lower = 0.0;
  MeanValue(box, Mf, Jm, /*second_done=*/false, &lower);
  return lower;
}

bool SigmaBounder::Preconditioned(const DBox& box, double s) {
  const DBox mid = MidpointOf(box);
  MiJacobian Jm, Jb, J;
  MiHessian Hb;
  point_.Run(ToMi(mid));
  point_.Jacobian(&Jm);
  first_.Run(ToMi(box));
  first_.Jacobian(&Jb);
  second_.Run(ToMi(box));
  second_.Hessian(&Hb);
  Matrix36d Jf;
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kJoints; ++j) {
      Mi mv = Jm[r][j];
      for (int k = 0; k < kJoints; ++k) {
        mv = mv + Hb[r][PairIndex(j, k)] * (Mi(box.lo[k], box.hi[k]) - Mi(mid.lo[k]));
      }
      const bool first_narrower = Jb[r][j].hi() - Jb[r][j].lo() < mv.hi() - mv.lo();
      J[r][j] = first_narrower ? Jb[r][j] : mv;
      Jf(r, j) = Jm[r][j].mid();
    }
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> es(Jf * Jf.transpose());
  const Matrix3d V = es.eigenvectors();
  double v2_lo = 0.0, v2_hi = 0.0;
  if (!SigmaSquaredBounds(V, &v2_lo, &v2_hi)) return false;
  std::array<std::array<Mi, kJoints>, 3> Jp;
  for (int a = 0; a < 3; ++a) {
    for (int j = 0; j < kJoints; ++j) {
      Mi acc(0.0);
      for (int r = 0; r < 3; ++r) acc = acc + Mi(V(r, a)) * J[r][j];
      Jp[a][j] = acc;
    }
  }
  const Mi t = Sqr(Mi(s)) * Mi(v2_hi);
  std::vector<std::vector<Mi>> M(3, std::vector<Mi>(3));
  for (int a = 0; a < 3; ++a) {
    for (int b = a; b < 3; ++b) {
      Mi acc(0.0);
      for (int j = 0; j < kJoints; ++j) acc = acc + (a == b ? Sqr(Jp[a][j]) : Jp[a][j] * Jp[b][j]);
      M[a][b] = M[b][a] = a == b ? acc - t : acc;
    }
  }
  return CholeskyPositive(M);
}

double CurvatureUpper(const MiHessian& H) {
  Matrix6d M;
  for (int j = 0; j < kJoints; ++j) {
    for (int k = j; k < kJoints; ++k) {
      Mi n2(0.0);
      for (int r = 0; r < 3; ++r) n2 = n2 + Sqr(Mi(H[r][PairIndex(j, k)].mag()));
      M(j, k) = M(k, j) = Sqrt(n2).hi();
    }
  }
  Eigen::SelfAdjointEigenSolver<Matrix6d> es(M, Eigen::EigenvaluesOnly);
  double t = std::max(es.eigenvalues()(kJoints - 1), 0.0) * (1.0 + 1e-9) + 1e-300;
  for (int attempt = 0; attempt < 4; ++attempt, t *= 1.0 + 1e-6) {
    std::vector<std::vector<Mi>> A(kJoints, std::vector<Mi>(kJoints));
    for (int j = 0; j < kJoints; ++j) {
      for (int k = 0; k < kJoints; ++k) A[j][k] = (j == k ? Mi(t) : Mi(0.0)) - Mi(M(j, k));
    }
    if (CholeskyPositive(A)) return t;
  }
  Mi f2(0.0);  // λ_max(M) ≤ ‖M‖_F
  for (int j = 0; j < kJoints; ++j) {
    for (int k = 0; k < kJoints; ++k) f2 = f2 + Sqr(Mi(M(j, k)));
  }
  return Sqrt(f2).hi();
}

double CurvatureLower(const MiHessian& H, std::array<double, kJoints>* v_out) {
  double best = 0.0;
  auto try_v = [&](const std::array<double, kJoints>& v) {
    Mi n2(0.0), v2(0.0);
    for (int r = 0; r < 3; ++r) {
      Mi acc(0.0);
      for (int j = 0; j < kJoints; ++j) {
        for (int k = j; k < kJoints; ++k) {
          if (v[j] == 0.0 || v[k] == 0.0) continue;
          acc = acc + H[r][PairIndex(j, k)] * Mi(j == k ? v[j] * v[k] : 2.0 * v[j] * v[k]);
        }
      }
      n2 = n2 + Sqr(Mi(acc.mig()));
    }
    for (int j = 0; j < kJoints; ++j) v2 = v2 + Sqr(Mi(v[j]));
    const double value = (Sqrt(n2) / v2).lo();
    if (value > best) {
      best = value;
      *v_out = v;
    }
  };
  for (int j = 0; j < kJoints; ++j) {
    std::array<double, kJoints> v{};
    v[j] = 1.0;
    try_v(v);
    for (int k = j + 1; k < kJoints; ++k) {
      for (double sign : {1.0, -1.0}) {
        std::array<double, kJoints> w = v;
        w[k] = sign;
        try_v(w);
      }
    }
  }
  return best;
}

namespace {

// The witness at the midpoint of box: a rigorous lower bound of the curvature there.
// Bisects box across its widest joint and pushes both halves (lower on top); false when the box
// is a point (nothing to bisect).
bool PushHalves(const DBox& box, int depth, std::vector<std::pair<DBox, int>>* stack) {
  int d = -1;
  double widest = 0.0;
  for (int i = 0; i < kJoints; ++i) {
    if (box.hi[i] - box.lo[i] > widest) {
      widest = box.hi[i] - box.lo[i];
      d = i;
    }
  }
  if (d < 0) return false;
  DBox lower = box, upper = box;
  upper.lo[d] = lower.hi[d] = CutPoint(box.lo[d], box.hi[d]);
  stack->push_back({std::move(upper), depth + 1});
  stack->push_back({std::move(lower), depth + 1});
  return true;
}

void Witness(ForwardAd<2>* ad, const DBox& box, CurvatureSearch* out) {
  const DBox mid = MidpointOf(box);
  MiHessian H;
  ad->Run(ToMi(mid));
  ad->Hessian(&H);
  std::array<double, kJoints> v{};
  const double w = CurvatureLower(H, &v);
  if (w > out->witness) {
    out->witness = w;
    for (int i = 0; i < kJoints; ++i) out->witness_q[i] = mid.lo[i];
    out->witness_v = v;
  }
}

}  // namespace

CurvatureSearch BoundCurvature(const Chain& chain, const DBox& domain, double target, double ratio,
                               int max_depth, long long max_boxes) {
  CurvatureSearch out;
  ForwardAd<2> ad(chain);
  Witness(&ad, domain, &out);
  // The witness holds at a configuration with q_1 as in the domain; by the invariance under
  // q_1 (docs/design.md) it bounds the curvature at every q_1 to within the ratio.
  if (out.witness / ratio > target) return out;
  std::vector<std::pair<DBox, int>> stack{{domain, 0}};
  MiHessian H;
  while (!stack.empty()) {
    auto [box, depth] = std::move(stack.back());
    stack.pop_back();
    ad.Run(ToMi(box));
    ad.Hessian(&H);
    ++out.boxes;
    const double bound = (Mi(CurvatureUpper(H)) * Mi(ratio)).hi();
    if (bound > target && depth < max_depth && out.boxes < max_boxes &&
        PushHalves(box, depth, &stack)) {
      continue;
    }
    out.upper = std::max(out.upper, bound);
    if (bound > target && !out.exceeded) {
      out.exceeded = true;
      Witness(&ad, box, &out);
      if (out.witness / ratio > target) return out;
    }
  }
  out.complete = true;
  return out;
}

JacobianSearch BoundJacobian(const Chain& chain, const DBox& domain, double target, double ratio,
                             int max_depth, long long max_boxes) {
  JacobianSearch out;
  ForwardAd<1> ad(chain);
  MiJacobian J;
  std::vector<std::pair<DBox, int>> stack{{domain, 0}};
  while (!stack.empty()) {
    auto [box, depth] = std::move(stack.back());
    stack.pop_back();
    ad.Run(ToMi(box));
    ad.Jacobian(&J);
    ++out.boxes;
    Mi sum(0.0);
    for (const auto& row : J) {
      for (const Mi& x : row) sum = sum + Sqr(Mi(x.mag()));
    }
    const double bound = (Sqrt(sum) * Mi(ratio)).hi();
    if (bound > target && depth < max_depth && out.boxes < max_boxes &&
        PushHalves(box, depth, &stack)) {
      continue;
    }
    out.upper = std::max(out.upper, bound);
    if (bound > target) {
      out.worst = box;
      return out;
    }
  }
  out.complete = true;
  return out;
}

}  // namespace lyapac::recheck
