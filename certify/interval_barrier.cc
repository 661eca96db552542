#include "certify/interval_barrier.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lyapac::certify {

namespace {
constexpr int kN = kNumJoints;
int Tri(int i, int j) { return i >= j ? i * (i + 1) / 2 + j : j * (j + 1) / 2 + i; }

IVec3 Cross(const IVec3& a, const IVec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// The 18 entries of J as jets over the box (J_rc, r the task row, c the joint).
std::array<std::array<IJet, kN>, 3> JacobianJets(const IntervalKinematics& K) {
  std::array<std::array<IJet, kN>, 3> J;
  for (int c = 0; c < kN; ++c) {
    for (int r = 0; r < 3; ++r) J[r][c].v = K.J_col[c][r];
    for (int i = 0; i < kN; ++i) {
      // ∂J_c/∂q_i = z_min × J_max.
      const IVec3 d = Cross(K.z[std::min(i, c)], K.J_col[std::max(i, c)]);
      for (int r = 0; r < 3; ++r) J[r][c].d[i] = d[r];
      for (int j = 0; j <= i; ++j) {
        // ∂²J_c/∂q_i∂q_j = ∂³p/∂q_i∂q_j∂q_c = z_a × (z_b × J_e), a ≤ b ≤ e the sorted indices.
        std::array<int, 3> idx{i, j, c};
        std::sort(idx.begin(), idx.end());
        const IVec3 dd = Cross(K.z[idx[0]], Cross(K.z[idx[1]], K.J_col[idx[2]]));
        for (int r = 0; r < 3; ++r) J[r][c].dd[Tri(i, j)] = dd[r];
      }
    }
  }
  return J;
}

// det of the 3×3 minor of J on columns (a, b, c), by cofactors along its first row.
template <class T>
T Minor3(const std::array<std::array<T, kN>, 3>& J, int a, int b, int c) {
  return J[0][a] * (J[1][b] * J[2][c] - J[1][c] * J[2][b]) -
         J[0][b] * (J[1][a] * J[2][c] - J[1][c] * J[2][a]) +
         J[0][c] * (J[1][a] * J[2][b] - J[1][b] * J[2][a]);
}

}  // namespace

IJet operator+(const IJet& a, const IJet& b) {
  IJet o;
  o.v = a.v + b.v;
  for (int i = 0; i < kN; ++i) o.d[i] = a.d[i] + b.d[i];
  for (int k = 0; k < 21; ++k) o.dd[k] = a.dd[k] + b.dd[k];
  return o;
}

IJet operator-(const IJet& a, const IJet& b) {
  IJet o;
  o.v = a.v - b.v;
  for (int i = 0; i < kN; ++i) o.d[i] = a.d[i] - b.d[i];
  for (int k = 0; k < 21; ++k) o.dd[k] = a.dd[k] - b.dd[k];
  return o;
}

IJet operator*(const IJet& a, const IJet& b) {
  IJet o;
  o.v = a.v * b.v;
  for (int i = 0; i < kN; ++i) o.d[i] = a.d[i] * b.v + a.v * b.d[i];
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j <= i; ++j) {
      const int k = Tri(i, j);
      o.dd[k] = a.dd[k] * b.v + a.d[i] * b.d[j] + a.d[j] * b.d[i] + a.v * b.dd[k];
    }
  }
  return o;
}

IJet Sqr(const IJet& a) {
  IJet o;
  o.v = Sqr(a.v);
  const Interval two(2.0);
  for (int i = 0; i < kN; ++i) o.d[i] = two * (a.v * a.d[i]);
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j <= i; ++j) {
      const int k = Tri(i, j);
      o.dd[k] = two * (a.d[i] * a.d[j] + a.v * a.dd[k]);
    }
  }
  return o;
}

IJet Recip(const IJet& a) {
  // (1/a)' = −a'/a², (1/a)'' = 2 a' a'ᵀ/a³ − a''/a².
  IJet o;
  o.v = Interval(1.0) / a.v;
  const Interval r2 = Sqr(o.v), r3 = r2 * o.v, two(2.0);
  for (int i = 0; i < kN; ++i) o.d[i] = -(a.d[i] * r2);
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j <= i; ++j) {
      const int k = Tri(i, j);
      o.dd[k] = two * (a.d[i] * a.d[j]) * r3 - a.dd[k] * r2;
    }
  }
  return o;
}

namespace {

// Order 1: value and gradient (IJet without its second derivatives), for (P1)'s mean-value form.
struct IJet1 {
  Interval v;
  std::array<Interval, kN> d{};
};

IJet1 operator+(const IJet1& a, const IJet1& b) {
  IJet1 o;
  o.v = a.v + b.v;
  for (int i = 0; i < kN; ++i) o.d[i] = a.d[i] + b.d[i];
  return o;
}

IJet1 operator-(const IJet1& a, const IJet1& b) {
  IJet1 o;
  o.v = a.v - b.v;
  for (int i = 0; i < kN; ++i) o.d[i] = a.d[i] - b.d[i];
  return o;
}

IJet1 operator*(const IJet1& a, const IJet1& b) {
  IJet1 o;
  o.v = a.v * b.v;
  for (int i = 0; i < kN; ++i) o.d[i] = a.d[i] * b.v + a.v * b.d[i];
  return o;
}

IJet1 Sqr(const IJet1& a) {
  IJet1 o;
  o.v = Sqr(a.v);
  const Interval two(2.0);
  for (int i = 0; i < kN; ++i) o.d[i] = two * (a.v * a.d[i]);
  return o;
}

IJet1 Recip(const IJet1& a) {
  IJet1 o;
  o.v = Interval(1.0) / a.v;
  const Interval r2 = Sqr(o.v);
  for (int i = 0; i < kN; ++i) o.d[i] = -(a.d[i] * r2);
  return o;
}

Interval Recip(const Interval& a) { return Interval(1.0) / a; }

const Interval& ValueOf(const Interval& a) { return a; }
const Interval& ValueOf(const IJet1& a) { return a.v; }
const Interval& ValueOf(const IJet& a) { return a.v; }

// h = det M / e₂(M) in the arithmetic of T (Interval, IJet1 or IJet): det M = Σ over the 20
// column triples of (det J[:, triple])² and e₂(M) = Σ over row pairs and column pairs of J's
// squared 2×2 minors (Cauchy–Binet both: ≥ 0 term by term, where the principal minors of M lose
// e₂'s lower bound to cancellation on wide boxes). False when e₂'s enclosure reaches 0.
template <class T>
bool HOfJacobian(const std::array<std::array<T, kN>, 3>& J, T* h) {
  T det = Sqr(Minor3(J, 0, 1, 2));
  for (int a = 0; a < kN; ++a) {
    for (int b = a + 1; b < kN; ++b) {
      for (int c = b + 1; c < kN; ++c) {
        if (a == 0 && b == 1 && c == 2) continue;
        det = det + Sqr(Minor3(J, a, b, c));
      }
    }
  }
  T e2 = Sqr(J[0][0] * J[1][1] - J[0][1] * J[1][0]);
  for (int r = 0; r < 3; ++r) {
    for (int s = r + 1; s < 3; ++s) {
      for (int a = 0; a < kN; ++a) {
        for (int b = a + 1; b < kN; ++b) {
          if (r == 0 && s == 1 && a == 0 && b == 1) continue;
          e2 = e2 + Sqr(J[r][a] * J[s][b] - J[r][b] * J[s][a]);
        }
      }
    }
  }
  if (!(ValueOf(e2).lo > 0.0)) return false;
  *h = det * Recip(e2);
  return true;
}

}  // namespace

IntervalBarrier ComputeIntervalBarrier(const ur::UrModel& model, const JointBox& q) {
  IntervalKinematics K;
  ComputeIntervalKinematics(model, q, &K);
  const auto J = JacobianJets(K);
  IntervalBarrier out;
  IJet h;
  if (!HOfJacobian(J, &h)) return out;
  out.defined = true;
  out.h = h.v;
  out.grad = h.d;
  out.hess = h.dd;
  return out;
}

bool IntervalBarrierValue(const IntervalKinematics& K, Interval* h) {
  std::array<std::array<Interval, kN>, 3> J;
  for (int c = 0; c < kN; ++c) {
    for (int r = 0; r < 3; ++r) J[r][c] = K.J_col[c][r];
  }
  return HOfJacobian(J, h);
}

bool IntervalBarrierGradient(const IntervalKinematics& K, Interval* h,
                             std::array<Interval, kNumJoints>* grad) {
  std::array<std::array<IJet1, kN>, 3> J;
  for (int c = 0; c < kN; ++c) {
    for (int r = 0; r < 3; ++r) J[r][c].v = K.J_col[c][r];
    for (int i = 0; i < kN; ++i) {
      const IVec3 d = Cross(K.z[std::min(i, c)], K.J_col[std::max(i, c)]);
      for (int r = 0; r < 3; ++r) J[r][c].d[i] = d[r];
    }
  }
  IJet1 out;
  if (!HOfJacobian(J, &out)) return false;
  *h = out.v;
  *grad = out.d;
  return true;
}

double HessianNormBound(const IntervalBarrier& b) {
  if (!b.defined) return std::numeric_limits<double>::infinity();
  double worst = 0.0;
  for (int i = 0; i < kN; ++i) {
    Interval row(0.0);
    for (int j = 0; j < kN; ++j) row += Interval(b.H(i, j).mag());
    worst = std::fmax(worst, row.hi);
  }
  return worst;
}

}  // namespace lyapac::certify
