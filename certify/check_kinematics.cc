#include "certify/check_kinematics.h"

#include <algorithm>

namespace lyapac::recheck {

int PairIndex(int j, int k) {
  if (j > k) std::swap(j, k);
  // Row j of the upper triangle starts after the rows 0 … j−1 (6 + 5 + … entries).
  return j * kJoints - j * (j - 1) / 2 + (k - j);
}

Chain::Chain(const ur::UrModel& m) {
  for (int i = 0; i < kJoints; ++i) {
    a[i] = Mi(m.dh[i].a_m);
    d[i] = Mi(m.dh[i].d_m);
    offset[i] = Mi(m.dh[i].theta_offset_rad);
    cos_alpha[i] = Cos(Mi(m.dh[i].alpha_rad));
    sin_alpha[i] = Sin(Mi(m.dh[i].alpha_rad));
    minus_sin_alpha[i] = -sin_alpha[i];
  }
  const Matrix4d B = m.BaseTransform();
  for (int r = 0; r < 3; ++r) {
    tool[r] = Mi(m.T_flange_tool(r, 3));
    base_p[r] = Mi(B(r, 3));
    for (int c = 0; c < 3; ++c) base_R[r][c] = Mi(B(r, c));
  }
}

namespace {

// A function of one joint angle only, q_k: its value, ∂/∂q_k and ∂²/∂q_k².
struct OneJoint {
  Mi v, g, h;
};

template <int O>
void Zero(Jet<O>* x) {
  SetZero(x->v);
  for (Mi& e : x->g) SetZero(e);
  for (Mi& e : x->h) SetZero(e);
}

template <int O>
void SwapJets(Jet<O>* x, Jet<O>* y) {
  mpfi_swap(x->v.raw(), y->v.raw());
  for (int i = 0; i < kJoints; ++i) mpfi_swap(x->g[i].raw(), y->g[i].raw());
  for (std::size_t i = 0; i < x->h.size(); ++i) mpfi_swap(x->h[i].raw(), y->h[i].raw());
}

// *out = A·S (assign) or *out += A·S, S a function of q_k alone; A depends on q_0 … q_{k−1}
// only, and n = k + 1 joints are in use. Leibniz: ∂(AS) = S∂A + A∂S, ∂²(AS) = S∂²A + ∂A∂Sᵀ +
// ∂S∂Aᵀ + A∂²S.
template <int O>
void TimesOneJoint(Jet<O>* out, const Jet<O>& A, const OneJoint& S, int k, bool assign, Mi& t) {
  const int n = k + 1;
  auto acc = [&](Mi& r, const Mi& x, const Mi& y) {
    if (assign) {
      Mul(r, x, y);
    } else {
      AddMul(r, x, y, t);
    }
  };
  acc(out->v, A.v, S.v);
  for (int i = 0; i < n; ++i) acc(out->g[i], A.g[i], S.v);
  AddMul(out->g[k], A.v, S.g, t);
  if constexpr (O == 2) {
    for (int i = 0; i < n; ++i) {
      for (int j = i; j < n; ++j) acc(out->h[PairIndex(i, j)], A.h[PairIndex(i, j)], S.v);
    }
    for (int i = 0; i < n; ++i) {
      AddMul(out->h[PairIndex(i, k)], A.g[i], S.g, t);
      if (i == k) AddMul(out->h[PairIndex(k, k)], A.g[i], S.g, t);  // the diagonal twice
    }
    AddMul(out->h[PairIndex(k, k)], A.v, S.h, t);
  }
}

// *out = a·A + b·B over the first n joints (a, b constants).
template <int O>
void Combine(Jet<O>* out, const Mi& a, const Jet<O>& A, const Mi& b, const Jet<O>& B, int n,
             Mi& t) {
  Mul(out->v, a, A.v);
  AddMul(out->v, b, B.v, t);
  for (int i = 0; i < n; ++i) {
    Mul(out->g[i], a, A.g[i]);
    AddMul(out->g[i], b, B.g[i], t);
  }
  if constexpr (O == 2) {
    for (int i = 0; i < n; ++i) {
      for (int j = i; j < n; ++j) {
        const int e = PairIndex(i, j);
        Mul(out->h[e], a, A.h[e]);
        AddMul(out->h[e], b, B.h[e], t);
      }
    }
  }
}

// *out += a·A over the first n joints.
template <int O>
void AddScaled(Jet<O>* out, const Mi& a, const Jet<O>& A, int n, Mi& t) {
  AddMul(out->v, a, A.v, t);
  for (int i = 0; i < n; ++i) AddMul(out->g[i], a, A.g[i], t);
  if constexpr (O == 2) {
    for (int i = 0; i < n; ++i) {
      for (int j = i; j < n; ++j) AddMul(out->h[PairIndex(i, j)], a, A.h[PairIndex(i, j)], t);
    }
  }
}

}  // namespace

template <int kOrder>
void ForwardAd<kOrder>::Run(const std::array<Mi, kJoints>& q) {
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      Zero(&col_[c][r]);
      col_[c][r].v = chain_.base_R[r][c];
    }
  }
  for (int r = 0; r < 3; ++r) {
    Zero(&p_[r]);
    p_[r].v = chain_.base_p[r];
  }
  for (Jet<kOrder>* s : {&x_, &w_, &y_, &z_}) Zero(s);
  for (int k = 0; k < kJoints; ++k) {
    const int n = k + 1;
    const Mi theta = q[k] + chain_.offset[k];
    const Mi s = Sin(theta), c = Cos(theta);
    const OneJoint C{c, -s, -c}, S{s, c, -s}, minus_S{-s, -c, s};
    for (int r = 0; r < 3; ++r) {
      // R Rz(θ): column 0 → c·col0 + s·col1 (x_), column 1 → c·col1 − s·col0 (w_).
      TimesOneJoint(&x_, col_[0][r], C, k, true, t_);
      TimesOneJoint(&x_, col_[1][r], S, k, false, t_);
      TimesOneJoint(&w_, col_[1][r], C, k, true, t_);
      TimesOneJoint(&w_, col_[0][r], minus_S, k, false, t_);
      // p ← p + R Rz(θ)(a, 0, d) = p + a·(column 0 of R Rz(θ)) + d·col2.
      AddScaled(&p_[r], chain_.a[k], x_, n, t_);
      AddScaled(&p_[r], chain_.d[k], col_[2][r], n, t_);
      // · Rx(α): column 1 → cα·w + sα·col2, column 2 → −sα·w + cα·col2.
      Combine(&y_, chain_.cos_alpha[k], w_, chain_.sin_alpha[k], col_[2][r], n, t_);
      Combine(&z_, chain_.minus_sin_alpha[k], w_, chain_.cos_alpha[k], col_[2][r], n, t_);
      SwapJets(&col_[0][r], &x_);
      SwapJets(&col_[1][r], &y_);
      SwapJets(&col_[2][r], &z_);
    }
  }
  // The TCP: p + R · tool.
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) AddScaled(&p_[r], chain_.tool[c], col_[c][r], kJoints, t_);
  }
}

template <int kOrder>
void ForwardAd<kOrder>::Jacobian(MiJacobian* J) const {
  for (int r = 0; r < 3; ++r) {
    for (int j = 0; j < kJoints; ++j) (*J)[r][j] = p_[r].g[j];
  }
}

template <int kOrder>
void ForwardAd<kOrder>::Hessian(MiHessian* H) const {
  if constexpr (kOrder == 2) {
    for (int r = 0; r < 3; ++r) {
      for (int e = 0; e < kPairs; ++e) (*H)[r][e] = p_[r].h[e];
    }
  }
}

template class ForwardAd<1>;
template class ForwardAd<2>;

}  // namespace lyapac::recheck
