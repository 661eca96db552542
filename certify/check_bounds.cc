#include "certify/check_bounds.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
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

}  // namespace

SigmaBound SigmaBounder::Bound(const DBox& box, double s) {
  SigmaBound out;
  DBox mid = box;
  for (int i = 0; i < kJoints; ++i) mid.lo[i] = mid.hi[i] = CutPoint(box.lo[i], box.hi[i]);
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
  std::array<Mi, kJoints> delta;
  for (int k = 0; k < kJoints; ++k) delta[k] = Mi(box.lo[k], box.hi[k]) - Mi(mid.lo[k]);
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kJoints; ++j) {
      Mi acc(0.0);
      for (int k = 0; k < kJoints; ++k) acc = acc + Hb[r][PairIndex(j, k)] * delta[k];
      dev[r][j] = std::min(dev[r][j], acc.mag());
    }
  }
  out.lower = lower_of();
  return out;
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
  DBox mid = box;
  for (int i = 0; i < kJoints; ++i) mid.lo[i] = mid.hi[i] = CutPoint(box.lo[i], box.hi[i]);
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
