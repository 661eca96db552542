#include "solvers/riccati_solver.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace lyapac::solvers {

// Stage k holds the control block u(k) (k < N) and the state block q(k) (k ≥ 1; q(0) fixed).
struct Stage {
  Vector6d u, q, u_try, q_try;
  Vector6d g_u, g_q;    // ∇ℓ_u(k), ∇ℓ_q(k)
  Matrix6d H_q;         // ∇²ℓ_q(k), exact
  Vector6d a, b;        // ∇_u φ_μ, ∇_q φ_μ: linear terms of (R2)
  Matrix6d K;           // feedback gain (R4)
  Vector6d d;           // feed-forward step (R4)
  Vector6d du, dq;      // Newton step
  Matrix6d L_inv;       // inverse Cholesky factor of M_k (R8), for the corrector
  Vector6d du_p, dq_p;  // predictor step while the corrector is formed (R11)
  // Multiplier steps of the step taken (MaxSteps, used by AcceptStep); between the corrector's
  // sweep and MaxSteps, the predictor's products Δs_p ∘ Δz_p of (R11) instead.
  Vector6d dz_ul, dz_uu, dz_ql, dz_qu;
  Vector6d z_ul, z_uu, z_ql, z_qu;  // bound multipliers of u(k) and q(k)
  Vector6d mu;                      // dynamics multiplier μ(k) (R6)
};

struct RiccatiSolver::Workspace::Impl {
  std::vector<Stage> stages;
};

RiccatiSolver::Workspace::Workspace() : impl_(std::make_unique<Impl>()) {}
RiccatiSolver::Workspace::~Workspace() = default;
int RiccatiSolver::Workspace::capacity() const {
  return std::max(0, static_cast<int>(impl_->stages.size()) - 1);
}

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kArmijo = 1e-4;
constexpr double kDualSafeguard = 1e10;  // Ipopt's κ_Σ
// Inertia correction δ [cost units per (rad/s)²]: first trial and give-up level.
constexpr double kRegFirst = 1e-4, kRegMax = 1e40;
// Growth of δ while the first correction fails (Ipopt: 100). ×10 lands within 10× of the
// smallest δ that works, where ×100 overshot it by up to 100× and the iterations that followed
// spent one δ/3 step each to come back (bounded paper problem, N = 5000: 24 → 22 iterations).
constexpr double kRegGrowFirst = 10.0;

// The enforced boxes: −v ≤ u ≤ v and lo ≤ q ≤ hi.
struct Bounds {
  bool speed = false, position = false;
  Vector6d v, lo, hi;
  bool any() const { return speed || position; }
};

Bounds MakeBounds(const TrackingProblemSpec& s) {
  Bounds b;
  b.speed = s.enforce_speed_limits;
  b.position = s.enforce_position_limits;
  b.v = s.qd_max_rad_s;
  b.lo = s.q_min_rad;
  b.hi = s.q_max_rad;
  return b;
}

// The solver state of one Solve: problem, bounds, barrier parameter, stages.
struct Iterate {
  const TrackingProblem& p;
  const Bounds bounds;
  std::vector<Stage>& st;
  const int N;
  const double T;
  double mu = 0.0;     // barrier parameter (0 without bounds)
  double f = 0.0;      // cost at the iterate
  double phi = 0.0;    // barrier objective at the iterate
  double delta = 0.0;  // last inertia correction
  double r_max = 0.0;  // ‖(R7)‖_∞
  int sweeps = 0;      // backward sweeps so far (failed ones included)
  double lambda_min_R = 0.0;
  double alpha_d = 0.0;    // last dual step
  bool evaluated = false;  // derivatives, f and φ_μ at the iterate come from its line search
  bool corrected = false;  // the step is the corrector (R11): complementarity targets μ − Δs_p Δz_p
};

// Neumaier's compensated sum: the line search compares φ_μ values of size |f| (1e3 on the paper
// problems) summed over N stages; plain summation errs by up to N ε |f| (3e-10 at N = 1000),
// which near convergence exceeded the decrease being tested and failed the line search.
class CompensatedSum {
 public:
  explicit CompensatedSum(double start = 0.0) : sum_(start) {}
  void Add(double x) {
    const double t = sum_ + x;
    c_ += std::abs(sum_) >= std::abs(x) ? (sum_ - t) + x : (x - t) + sum_;
    sum_ = t;
  }
  double value() const { return sum_ + c_; }

 private:
  double sum_ = 0.0, c_ = 0.0;
};

// Controls clipped into the speed box less the push; then, joint by joint, limited so that the
// rollout keeps the push distance from the position limits (or moves towards it at full speed
// when one step cannot reach it). Strictly interior whenever q(0) lies inside the closed box.
void InitPrimal(const Iterate& it, const Trajectory* guess, double push) {
  const Bounds& b = it.bounds;
  const Vector6d m_u = push * 2.0 * b.v, m_q = push * (b.hi - b.lo);
  it.st[0].q = it.p.spec().q0;
  for (int k = 0; k < it.N; ++k) {
    Stage& s = it.st[k];
    Vector6d u = guess ? guess->u[k] : Vector6d::Zero();
    for (int j = 0; j < kNumJoints; ++j) {
      const double inf = std::numeric_limits<double>::infinity();
      const double u_min = b.speed ? -b.v[j] + m_u[j] : -inf;
      const double u_max = b.speed ? b.v[j] - m_u[j] : inf;
      double lo = u_min, hi = u_max;
      if (b.position) {
        lo = std::max(lo, (b.lo[j] + m_q[j] - s.q[j]) / it.T);
        hi = std::min(hi, (b.hi[j] - m_q[j] - s.q[j]) / it.T);
      }
      if (lo <= hi) {
        u[j] = std::clamp(u[j], lo, hi);
      } else {
        u[j] = (s.q[j] < b.lo[j] + m_q[j]) ? u_max : u_min;
      }
    }
    s.u = u;
    it.st[k + 1].q = s.q + it.T * u;
  }
}

// Duals: from the warm start where it has them (floored at μ/s), else centred, z = μ/s.
void InitDuals(const Iterate& it, const Summary* warm) {
  const Bounds& b = it.bounds;
  const Multipliers* w = nullptr;
  if (warm && static_cast<int>(warm->multipliers.speed_lower.size()) == it.N &&
      static_cast<int>(warm->multipliers.position_lower.size()) == it.N) {
    w = &warm->multipliers;
  }
  const double mu = it.mu;
  for (int k = 0; k <= it.N; ++k) {
    Stage& s = it.st[k];
    s.z_ul.setZero();
    s.z_uu.setZero();
    s.z_ql.setZero();
    s.z_qu.setZero();
    if (b.speed && k < it.N) {
      s.z_ul = (mu / (s.u + b.v).array()).matrix();
      s.z_uu = (mu / (b.v - s.u).array()).matrix();
      if (w) {
        s.z_ul = s.z_ul.cwiseMax(w->speed_lower[k]);
        s.z_uu = s.z_uu.cwiseMax(w->speed_upper[k]);
      }
    }
    if (b.position && k >= 1) {
      s.z_ql = (mu / (s.q - b.lo).array()).matrix();
      s.z_qu = (mu / (b.hi - s.q).array()).matrix();
      if (w) {
        s.z_ql = s.z_ql.cwiseMax(w->position_lower[k - 1]);
        s.z_qu = s.z_qu.cwiseMax(w->position_upper[k - 1]);
      }
    }
  }
}

// −μ Σ ln s over the enforced bounds of (u, q); +inf outside the open box. One log per six
// slacks, of their product (one log per slack was a tenth of an iteration): six slacks overflow
// or underflow a double only when one lies beyond 1e±50, far from joint ranges (< 1e2) and from
// any interior-point distance to a bound (> 1e-20).
double BarrierTerm(const Bounds& b, double mu, const Vector6d* u, const Vector6d* q) {
  double sum = 0.0;
  bool inside = true;
  auto add = [&](const Vector6d& s) {
    inside = inside && (s.array() > 0.0).all();
    sum -= std::log(s.prod());
  };
  if (b.speed && u) {
    add(*u + b.v);
    add(b.v - *u);
  }
  if (b.position && q) {
    add(*q - b.lo);
    add(b.hi - *q);
  }
  return inside ? mu * sum : std::numeric_limits<double>::infinity();
}

// Cholesky factorisation M = L Lᵀ of a 6×6 matrix with fixed-size scalar loops, and the
// explicit inverse factor L⁻¹ (lower triangular, the rest zero). The sweep then works with
// fixed-size 6×6 products, which the compiler vectorises and schedules without the serial
// dependency chains of column-by-column triangular solves (those were most of the sweep's time,
// perf on solvers_benchmark).
class Cholesky6 {
 public:
  // False when a pivot is not positive or lost to cancellation (L_ii² ≤ 1e3 ε M_ii: a
  // numerically singular M, judged row by row since the barrier terms scale rows very
  // differently).
  // L⁻¹ goes to *L_inv (the stage's, kept for the corrector).
  bool Factor(const Matrix6d& M, Matrix6d* L_inv) {
#pragma GCC unroll 6
    for (int j = 0; j < kNumJoints; ++j) {
      double d = M(j, j);
#pragma GCC unroll 6
      for (int k = 0; k < j; ++k) d -= L_(j, k) * L_(j, k);
      if (!(d > 1e3 * kEps * M(j, j))) return false;
      const double l = std::sqrt(d);
      L_(j, j) = l;
      inv_diag_[j] = 1.0 / l;
#pragma GCC unroll 6
      for (int i = j + 1; i < kNumJoints; ++i) {
        double v = M(i, j);
#pragma GCC unroll 6
        for (int k = 0; k < j; ++k) v -= L_(i, k) * L_(j, k);
        L_(i, j) = v * inv_diag_[j];
      }
    }
    Invert(L_inv);
    return true;
  }

 private:
  // L⁻¹ (lower triangular, strictly upper part zero), column c by forward substitution on the
  // unit vector e_c.
  void Invert(Matrix6d* L_inv) const {
    Matrix6d& Li = *L_inv;
    Li.setZero();
#pragma GCC unroll 6
    for (int c = 0; c < kNumJoints; ++c) {
      Li(c, c) = inv_diag_[c];
#pragma GCC unroll 6
      for (int i = c + 1; i < kNumJoints; ++i) {
        double v = 0.0;
#pragma GCC unroll 6
        for (int k = c; k < i; ++k) v -= L_(i, k) * Li(k, c);
        Li(i, c) = v * inv_diag_[i];
      }
    }
  }

  Matrix6d L_;
  Vector6d inv_diag_;
};

// Cost, gradients and exact Hessians at the iterate; φ_μ. False when not finite.
bool EvaluateDerivatives(Iterate* it) {
  const TrackingProblem& p = it->p;
  CompensatedSum f(p.InitialStateCost()), barrier;
  for (int k = 0; k < it->N; ++k) {
    Stage& s = it->st[k];
    f.Add(p.ControlCost(k, s.u, &s.g_u));
    Stage& n = it->st[k + 1];
    f.Add(p.StateCost(k + 1, n.q, &n.g_q, &n.H_q));
    if (it->mu > 0.0) barrier.Add(BarrierTerm(it->bounds, it->mu, &s.u, &n.q));
  }
  it->f = f.value();
  it->phi = it->f + barrier.value();
  return std::isfinite(it->phi);
}

// φ_μ at the iterate from its cost f (after a change of μ).
void UpdateBarrierObjective(Iterate* it) {
  CompensatedSum barrier;
  for (int k = 0; k < it->N; ++k) {
    barrier.Add(BarrierTerm(it->bounds, it->mu, &it->st[k].u, &it->st[k + 1].q));
  }
  it->phi = it->f + barrier.value();
}

// Dynamics multipliers by (R6) and the control stationarity residual (R7); returns ‖(R7)‖_∞.
double StationarityResidual(const Iterate& it) {
  Vector6d mu = Vector6d::Zero();  // μ(k) while stepping k down; μ(N) := 0
  double r = 0.0;
  for (int k = it.N; k >= 1; --k) {
    const Stage& n = it.st[k];
    mu -= n.g_q - n.z_ql + n.z_qu;  // μ(k−1)
    Stage& s = it.st[k - 1];
    s.mu = mu;
    const Vector6d res = s.g_u - it.T * mu - s.z_ul + s.z_uu;
    r = std::max(r, res.cwiseAbs().maxCoeff());
  }
  return r;
}

// The range [min, max] of the products s ∘ z over the enforced bounds, from which every
// complementarity error of the iteration follows without another pass: for any target t,
// ‖s ∘ z − t‖_∞ = max(max − t, t − min), the same number as the componentwise maximum since
// rounded subtraction is monotone (ComplementarityError).
struct ComplementarityRange {
  double min = std::numeric_limits<double>::infinity();
  double max = 0.0;
  bool any = false;
};

ComplementarityRange ComplementarityProducts(const Iterate& it) {
  const Bounds& b = it.bounds;
  ComplementarityRange r;
  auto add = [&r](const Vector6d& slack, const Vector6d& z) {
    const Vector6d sz = slack.cwiseProduct(z);
    r.min = std::min(r.min, sz.minCoeff());
    r.max = std::max(r.max, sz.maxCoeff());
    r.any = true;
  };
  for (int k = 0; k <= it.N; ++k) {
    const Stage& s = it.st[k];
    if (b.speed && k < it.N) {
      add(s.u + b.v, s.z_ul);
      add(b.v - s.u, s.z_uu);
    }
    if (b.position && k >= 1) {
      add(s.q - b.lo, s.z_ql);
      add(b.hi - s.q, s.z_qu);
    }
  }
  return r;
}

// ‖s ∘ z − target‖_∞ over the enforced bounds (0 without any).
double ComplementarityError(const ComplementarityRange& r, double target) {
  if (!r.any) return 0.0;
  return std::max(std::abs(r.max - target), std::abs(target - r.min));
}

// Linear terms and barrier Hessian diagonal of (R2) for the control block of stage k.
void ControlTerms(const Iterate& it, Stage* s, Vector6d* sigma) {
  s->a = s->g_u;
  sigma->setZero();
  if (it.bounds.speed) {
    const Vector6d sl = s->u + it.bounds.v, su = it.bounds.v - s->u;
    s->a.array() += -it.mu / sl.array() + it.mu / su.array();
    sigma->array() = s->z_ul.array() / sl.array() + s->z_uu.array() / su.array();
  }
}

void StateTerms(const Iterate& it, Stage* s, Vector6d* sigma) {
  s->b = s->g_q;
  sigma->setZero();
  if (it.bounds.position) {
    const Vector6d sl = s->q - it.bounds.lo, su = it.bounds.hi - s->q;
    s->b.array() += -it.mu / sl.array() + it.mu / su.array();
    sigma->array() = s->z_ql.array() / sl.array() + s->z_qu.array() / su.array();
  }
}

// One backward sweep (R3)-(R5) with inertia correction delta; false when some M_k is not
// (numerically) positive definite. With M_k = L Lᵀ and X = L⁻¹ P_{k+1} (R8):
//   K_k = −T L⁻ᵀ X,  d_k = −L⁻ᵀ L⁻¹ m_k,  P_k = B_k + P_{k+1} − T² XᵀX,
// the same (R4)-(R5) with P_{k+1} M_k⁻¹ P_{k+1} = XᵀX.
bool BackwardSweep(Iterate* it, double delta) {
  ++it->sweeps;
  const Matrix6d& R = it->p.spec().R;
  const double T = it->T;
  Vector6d sigma;
  Stage& last = it->st[it->N];
  StateTerms(*it, &last, &sigma);
  Matrix6d P = last.H_q;
  P.diagonal() += sigma;
  Vector6d p = last.b;
  Matrix6d M, X;
  Vector6d y;
  Cholesky6 chol;
  for (int k = it->N - 1; k >= 0; --k) {
    Stage& s = it->st[k];
    ControlTerms(*it, &s, &sigma);
    M = R + (T * T) * P;
    M.diagonal() += sigma + Vector6d::Constant(delta);
    if (!chol.Factor(M, &s.L_inv)) return false;
    const Matrix6d& Li = s.L_inv;
    X.noalias() = Li * P;
    s.K.noalias() = (-T) * (Li.transpose() * X);
    y.noalias() = Li * (s.a + T * p);
    s.d.noalias() = -(Li.transpose() * y);
    if (k == 0) break;
    StateTerms(*it, &s, &sigma);
    p += s.b;
    p.noalias() += T * (P * s.d);
    P.noalias() -= (T * T) * (X.transpose() * X);
    P += s.H_q;
    P.diagonal() += sigma;
    P = 0.5 * (P + P.transpose()).eval();  // round-off of H_q and the products
  }
  return true;
}

// Backward sweep with an inertia correction. While the last iteration needed a correction that
// is not negligible (δ_last/3 ≥ 10⁻² λ_min(R)), first δ_last/3, so a run of indefinite
// iterations costs one sweep each rather than Ipopt's three (δ = 0, δ_last/3, then ×8);
// otherwise δ = 0 first (a small δ left in place would slow the final Newton iterations to a
// linear rate), then max(δ_last/3, 10⁻⁴) (×10 while failing the first time, ×8 after).
// False when δ would exceed kRegMax.
bool FactorWithCorrection(Iterate* it) {
  const double reduced = it->delta / 3.0;
  double delta = reduced >= 1e-2 * it->lambda_min_R ? reduced : 0.0;
  if (BackwardSweep(it, delta)) {
    it->delta = delta;
    return true;
  }
  const bool first = it->delta == 0.0;
  delta = delta > 0.0 ? 8.0 * delta : std::max(kRegFirst, reduced);
  for (; delta <= kRegMax; delta *= first ? kRegGrowFirst : 8.0) {
    if (BackwardSweep(it, delta)) {
      it->delta = delta;
      return true;
    }
  }
  return false;
}

// Forward pass; returns the directional derivative ∇φ_μᵀΔ.
double ForwardPass(const Iterate& it) {
  Vector6d dq = Vector6d::Zero();
  double slope = 0.0;
  for (int k = 0; k < it.N; ++k) {
    Stage& s = it.st[k];
    s.dq = dq;
    s.du.noalias() = s.K * dq;
    s.du += s.d;
    dq += it.T * s.du;
    slope += s.a.dot(s.du) + it.st[k + 1].b.dot(dq);
  }
  it.st[it.N].dq = dq;
  return slope;
}

// Largest α ≤ 1 with x + αΔx ≥ (1 − τ)x for x > 0 (componentwise).
double FractionToBoundary(const Vector6d& x, const Vector6d& dx, double tau, double alpha) {
  for (int j = 0; j < kNumJoints; ++j) {
    if (dx[j] < 0.0) alpha = std::min(alpha, -tau * x[j] / dx[j]);
  }
  return alpha;
}

// Multiplier step Δz = μ/s − z − (z/s) Δs = (μ − z ∘ (s + Δs))/s (one division).
Vector6d DualStep(const Vector6d& s, const Vector6d& z, const Vector6d& ds, double mu) {
  return ((mu - z.array() * (s.array() + ds.array())) / s.array()).matrix();
}

// Multiplier step of the iterate's step into *dz: DualStep, or with the corrector (R11), whose
// *dz holds the predictor's product c = Δs_p ∘ Δz_p on entry, the same with target μ − c.
void StepOfDual(const Iterate& it, const Vector6d& s, const Vector6d& z, const Vector6d& ds,
                Vector6d* dz) {
  if (it.corrected) {
    *dz = ((it.mu - dz->array() - z.array() * (s.array() + ds.array())) / s.array()).matrix();
  } else {
    *dz = DualStep(s, z, ds, it.mu);
  }
}

// Primal and dual step bounds; the multiplier steps into the stages' dz_*.
void MaxSteps(const Iterate& it, double tau, double* alpha_p, double* alpha_d) {
  const Bounds& b = it.bounds;
  double ap = 1.0, ad = 1.0;
  for (int k = 0; k <= it.N; ++k) {
    Stage& s = it.st[k];
    if (b.speed && k < it.N) {
      const Vector6d sl = s.u + b.v, su = b.v - s.u;
      ap = FractionToBoundary(sl, s.du, tau, ap);
      ap = FractionToBoundary(su, -s.du, tau, ap);
      StepOfDual(it, sl, s.z_ul, s.du, &s.dz_ul);
      StepOfDual(it, su, s.z_uu, -s.du, &s.dz_uu);
      ad = FractionToBoundary(s.z_ul, s.dz_ul, tau, ad);
      ad = FractionToBoundary(s.z_uu, s.dz_uu, tau, ad);
    }
    if (b.position && k >= 1) {
      const Vector6d sl = s.q - b.lo, su = b.hi - s.q;
      ap = FractionToBoundary(sl, s.dq, tau, ap);
      ap = FractionToBoundary(su, -s.dq, tau, ap);
      StepOfDual(it, sl, s.z_ql, s.dq, &s.dz_ql);
      StepOfDual(it, su, s.z_qu, -s.dq, &s.dz_qu);
      ad = FractionToBoundary(s.z_ql, s.dz_ql, tau, ad);
      ad = FractionToBoundary(s.z_qu, s.dz_qu, tau, ad);
    }
  }
  *alpha_p = ap;
  *alpha_d = ad;
}

// φ_μ at u + αΔu and its rollout (into u_try, q_try), with the cost in *f. With derivatives,
// also the gradients and exact Hessians at the trial point, in place of the iterate's (the
// sweep and forward pass that needed those are done): an accepted trial then is the next
// iterate with its derivatives evaluated, the same numbers EvaluateDerivatives would compute
// there (R10).
double TrialBarrierObjective(const Iterate& it, double alpha, bool derivatives, double* f_out) {
  const TrackingProblem& p = it.p;
  CompensatedSum f(p.InitialStateCost()), barrier;
  it.st[0].q_try = it.st[0].q;
  for (int k = 0; k < it.N; ++k) {
    Stage& s = it.st[k];
    Stage& n = it.st[k + 1];
    s.u_try = s.u + alpha * s.du;
    n.q_try = s.q_try + it.T * s.u_try;
    if (it.mu > 0.0) {
      const double b = BarrierTerm(it.bounds, it.mu, &s.u_try, &n.q_try);
      if (!std::isfinite(b)) return b;
      barrier.Add(b);
    }
    if (derivatives) {
      f.Add(p.ControlCost(k, s.u_try, &s.g_u));
      f.Add(p.StateCost(k + 1, n.q_try, &n.g_q, &n.H_q));
    } else {
      f.Add(p.ControlCost(k, s.u_try, nullptr));
      f.Add(p.StateCost(k + 1, n.q_try, nullptr, nullptr));
    }
  }
  *f_out = f.value();
  return f.value() + barrier.value();
}

// Multipliers z + α_d Δz (Δz at the old slacks), kept within [μ/(κ s), κ μ/s] of the new ones.
void UpdateDual(const Vector6d& s_new, const Vector6d& dz, double alpha, double mu, Vector6d* z) {
  *z += alpha * dz;
  const Vector6d inv = s_new.cwiseInverse();
  *z = z->cwiseMax((mu / kDualSafeguard) * inv).cwiseMin((kDualSafeguard * mu) * inv);
}

// The trial point becomes the iterate; multipliers z + α_d Δz with the steps of MaxSteps.
void AcceptStep(Iterate* it, double alpha_d) {
  const Bounds& b = it->bounds;
  const double mu = it->mu;
  for (int k = 0; k <= it->N; ++k) {
    Stage& s = it->st[k];
    if (b.speed && k < it->N) {
      UpdateDual(s.u_try + b.v, s.dz_ul, alpha_d, mu, &s.z_ul);
      UpdateDual(b.v - s.u_try, s.dz_uu, alpha_d, mu, &s.z_uu);
    }
    if (b.position && k >= 1) {
      UpdateDual(s.q_try - b.lo, s.dz_ql, alpha_d, mu, &s.z_ql);
      UpdateDual(b.hi - s.q_try, s.dz_qu, alpha_d, mu, &s.z_qu);
    }
    if (k < it->N) s.u = s.u_try;
    if (k >= 1) s.q = s.q_try;
  }
}

// Δs_p Δz_p / s of one bound (componentwise): the corrector's change of that bound's μ/s term.
// (R11): also keeps the product c = Δs_p ∘ Δz_p in *c for MaxSteps.
Vector6d CorrectionTerm(const Vector6d& s, const Vector6d& z, const Vector6d& ds_p, double mu,
                        Vector6d* c) {
  *c = ds_p.cwiseProduct(DualStep(s, z, ds_p, mu));
  return (c->array() / s.array()).matrix();
}

// Linear terms of (R2) with the corrector's targets (R11): −μ/s_l becomes −(μ − Δs_p Δz_p)/s_l,
// +μ/s_u becomes +(μ − Δs_p Δz_p)/s_u.
Vector6d CorrectedControlTerm(const Iterate& it, Stage& s) {
  Vector6d a = s.a;
  if (it.bounds.speed) {
    a += CorrectionTerm(s.u + it.bounds.v, s.z_ul, s.du_p, it.mu, &s.dz_ul);
    a -= CorrectionTerm(it.bounds.v - s.u, s.z_uu, -s.du_p, it.mu, &s.dz_uu);
  }
  return a;
}

Vector6d CorrectedStateTerm(const Iterate& it, Stage& s) {
  Vector6d b = s.b;
  if (it.bounds.position) {
    b += CorrectionTerm(s.q - it.bounds.lo, s.z_ql, s.dq_p, it.mu, &s.dz_ql);
    b -= CorrectionTerm(it.bounds.hi - s.q, s.z_qu, -s.dq_p, it.mu, &s.dz_qu);
  }
  return b;
}

// The corrector's backward sweep (R11): (R3)-(R5)'s linear recursion alone, with the stored
// factors: m_k = a_k + T p_{k+1}, d_k = −L⁻ᵀ L⁻¹ m_k, p_k = b_k + p_{k+1} + K_kᵀ m_k.
void LinearSweep(Iterate* it) {
  const double T = it->T;
  Vector6d p = CorrectedStateTerm(*it, it->st[it->N]);
  Vector6d m, y;
  for (int k = it->N - 1; k >= 0; --k) {
    Stage& s = it->st[k];
    m = CorrectedControlTerm(*it, s);
    m.noalias() += T * p;
    y.noalias() = s.L_inv * m;
    s.d.noalias() = -(s.L_inv.transpose() * y);
    if (k == 0) break;
    p += CorrectedStateTerm(*it, s);
    p.noalias() += s.K.transpose() * m;
  }
}

// The corrector (R11) in place of the predictor in the stages' du, dq, unless it is not a
// descent direction of φ_μ (then the predictor stays, kept in du_p, dq_p). *slope: ∇φ_μᵀΔ of
// the step kept.
void Correct(Iterate* it, double* slope) {
  for (int k = 0; k <= it->N; ++k) {
    it->st[k].du_p = it->st[k].du;
    it->st[k].dq_p = it->st[k].dq;
  }
  it->corrected = true;
  LinearSweep(it);
  const double slope_c = ForwardPass(*it);  // with (R2)'s own linear terms: ∇φ_μᵀΔ
  if (slope_c < 0.0) {
    *slope = slope_c;
    return;
  }
  it->corrected = false;
  for (int k = 0; k <= it->N; ++k) {
    it->st[k].du = it->st[k].du_p;
    it->st[k].dq = it->st[k].dq_p;
  }
}

// Backtracking Armijo line search on φ_μ from α_max; the accepted α, or 0 on failure. The
// first trial evaluates the derivatives too (R10): when it is accepted, *evaluated is set and
// it->f, it->phi are those of the new iterate.
double LineSearch(Iterate* it, double slope, double alpha, double min_step, bool* evaluated) {
  const double slack = 10.0 * kEps * std::abs(it->phi);
  *evaluated = false;
  for (bool first = true; alpha >= min_step; alpha *= 0.5, first = false) {
    double f = 0.0;
    const double phi = TrialBarrierObjective(*it, alpha, first, &f);
    if (std::isfinite(phi) && phi <= it->phi + kArmijo * alpha * slope + slack) {
      *evaluated = first;
      if (first) {
        it->f = f;
        it->phi = phi;
      }
      return alpha;
    }
  }
  return 0.0;
}

}  // namespace

bool RiccatiSolver::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& field, const std::string& expected, double got) {
    if (why) {
      *why = "RiccatiSolver::Options." + field + ": expected " + expected + ", got " +
             std::to_string(got);
    }
    return false;
  };
  if (!(tol > 0.0)) return fail("tol", "> 0", tol);
  if (!(complementarity_tol > 0.0)) return fail("complementarity_tol", "> 0", complementarity_tol);
  if (max_iterations < 0) return fail("max_iterations", ">= 0", max_iterations);
  if (!(max_time_s > 0.0)) return fail("max_time_s", "> 0", max_time_s);
  if (!(mu_init > 0.0)) return fail("mu_init", "> 0", mu_init);
  if (!(warm_start_mu_init > 0.0)) return fail("warm_start_mu_init", "> 0", warm_start_mu_init);
  if (!(mu_linear_decrease > 0.0 && mu_linear_decrease < 1.0)) {
    return fail("mu_linear_decrease", "in (0, 1)", mu_linear_decrease);
  }
  if (!(mu_superlinear_power > 1.0 && mu_superlinear_power < 2.0)) {
    return fail("mu_superlinear_power", "in (1, 2)", mu_superlinear_power);
  }
  if (!(barrier_tol_factor > 0.0)) return fail("barrier_tol_factor", "> 0", barrier_tol_factor);
  if (!(bound_push > 0.0 && bound_push < 0.5)) return fail("bound_push", "in (0, 0.5)", bound_push);
  if (!(warm_start_bound_push > 0.0 && warm_start_bound_push < 0.5)) {
    return fail("warm_start_bound_push", "in (0, 0.5)", warm_start_bound_push);
  }
  if (!(min_step > 0.0 && min_step < 1.0)) return fail("min_step", "in (0, 1)", min_step);
  if (unconstrained_first_iterations < 0) {
    return fail("unconstrained_first_iterations", ">= 0", unconstrained_first_iterations);
  }
  return true;
}

RiccatiSolver::RiccatiSolver(Options options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

Summary RiccatiSolver::Solve(const TrackingProblem& problem, const Trajectory* initial_guess,
                             const Summary* warm_start) const {
  Workspace workspace;
  Summary summary;
  Solve(problem, initial_guess, warm_start, &workspace, &summary);
  return summary;
}

namespace {

// Copies the iterate into the Summary (element-wise, so pre-sized vectors are reused).
void WriteSolution(const Iterate& it, Summary* summary) {
  Trajectory& t = summary->solution;
  Multipliers& m = summary->multipliers;
  t.q.resize(it.N + 1);
  t.u.resize(it.N);
  for (auto* v :
       {&m.dynamics, &m.position_lower, &m.position_upper, &m.speed_lower, &m.speed_upper}) {
    v->resize(it.N);
  }
  t.q[0] = it.st[0].q;
  for (int k = 0; k < it.N; ++k) {
    const Stage& s = it.st[k];
    const Stage& n = it.st[k + 1];
    t.u[k] = s.u;
    t.q[k + 1] = n.q;
    m.dynamics[k] = s.mu;
    m.speed_lower[k] = s.z_ul;
    m.speed_upper[k] = s.z_uu;
    m.position_lower[k] = n.z_ql;
    m.position_upper[k] = n.z_qu;
  }
}

void Log(const Iterate& it, int iter, double err, double alpha, Summary* summary) {
  char buf[160];
  std::snprintf(
      buf, sizeof buf,
      "%4d  f %.15e  mu %.2e  E0 %.3e  r %.3e  delta %.1e  sweeps %d  alpha %.3e  alpha_d %.3e\n",
      iter, it.f, it.mu, err, it.r_max, it.delta, it.sweeps, alpha, it.alpha_d);
  summary->log += buf;
}

// Monotone barrier update: μ ← max(μ_min, min(κ_μ μ, μ^θ_μ)) while E_μ ≤ κ_ε μ (several
// times at once when the iterate is already central), then φ_μ for the new μ.
void UpdateBarrierParameter(const RiccatiSolver::Options& o, double mu_min,
                            const ComplementarityRange& sz, Iterate* it) {
  bool changed = false;
  while (it->bounds.any() && it->mu > mu_min &&
         std::max(it->r_max, ComplementarityError(sz, it->mu)) <= o.barrier_tol_factor * it->mu) {
    it->mu = std::max(
        mu_min, std::min(o.mu_linear_decrease * it->mu, std::pow(it->mu, o.mu_superlinear_power)));
    changed = true;
  }
  if (changed) UpdateBarrierObjective(it);
}

// One Newton step: sweep with inertia correction, forward pass, fraction to the boundary, line
// search, primal and dual update. nullptr on success, else why it failed.
const char* NewtonStep(const RiccatiSolver::Options& o, Iterate* it, double* alpha) {
  if (!FactorWithCorrection(it)) return "inertia correction failed";
  double slope = ForwardPass(*it);
  it->corrected = false;
  if (it->bounds.any() && it->delta == 0.0) Correct(it, &slope);
  double alpha_p = 1.0, alpha_d = 1.0;
  if (it->bounds.any()) MaxSteps(*it, std::max(0.99, 1.0 - it->mu), &alpha_p, &alpha_d);
  *alpha = LineSearch(it, slope, alpha_p, o.min_step, &it->evaluated);
  if (*alpha == 0.0) return "line search failed";
  it->alpha_d = alpha_d;
  AcceptStep(it, alpha_d);
  return nullptr;
}

}  // namespace

namespace {

struct Outcome {
  SolverStatus status = SolverStatus::kMaxIterations;
  const char* message = "iteration limit reached";
  double err = std::numeric_limits<double>::infinity();
  int iterations = 0;
};

// The iteration from an initialised iterate: evaluate, test the KKT conditions, update μ, take
// a Newton step; at most max_iterations steps.
Outcome Iterations(const RiccatiSolver::Options& o, int max_iterations,
                   std::chrono::steady_clock::time_point t0, Iterate* it, Summary* summary) {
  Outcome out;
  const double mu_min = o.complementarity_tol / 10.0;
  double alpha = 0.0;
  for (int& iter = out.iterations;; ++iter) {
    if (!it->evaluated && !EvaluateDerivatives(it)) {
      out.status = SolverStatus::kNumericalFailure;
      out.message = "non-finite cost or derivatives";
      break;
    }
    it->r_max = StationarityResidual(*it);
    const ComplementarityRange sz = ComplementarityProducts(*it);
    const double compl_err = ComplementarityError(sz, 0.0);
    out.err = std::max(it->r_max, compl_err);
    if (o.capture_log) Log(*it, iter, out.err, alpha, summary);
    if (it->r_max <= o.tol && compl_err <= o.complementarity_tol) {
      out.status = SolverStatus::kOptimal;
      out.message = "KKT conditions hold to tol";
      break;
    }
    UpdateBarrierParameter(o, mu_min, sz, it);
    if (iter >= max_iterations) break;
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >
        o.max_time_s) {
      out.status = SolverStatus::kMaxTime;
      out.message = "time limit reached";
      break;
    }
    if (const char* failure = NewtonStep(o, it, &alpha)) {
      out.status = SolverStatus::kNumericalFailure;
      out.message = failure;
      break;
    }
  }
  return out;
}

// True when every enforced bound holds strictly at the iterate (its multipliers may then be 0).
bool StrictlyInside(const Bounds& b, const Iterate& it) {
  for (int k = 0; k < it.N; ++k) {
    const Stage& s = it.st[k];
    const Vector6d& q = it.st[k + 1].q;
    if (b.speed && !(s.u.cwiseAbs().array() < b.v.array()).all()) return false;
    if (b.position && !((q.array() > b.lo.array()).all() && (q.array() < b.hi.array()).all())) {
      return false;
    }
  }
  return true;
}

// True when the Summary has a positive bound multiplier: it comes from the interior point (whose
// multipliers are all positive), not from the fast path (whose are all zero).
bool HasBoundMultipliers(const Summary& s) {
  const Multipliers& m = s.multipliers;
  for (const auto* v : {&m.speed_lower, &m.speed_upper, &m.position_lower, &m.position_upper}) {
    for (const Vector6d& z : *v) {
      if (z.maxCoeff() > 0.0) return true;
    }
  }
  return false;
}

// The unconstrained fast path (R9): Newton's method on f with the bounds dropped, from the
// start. Its result solves the bounded problem when it lies strictly inside the bounds (the KKT
// conditions then hold with z = 0 and s ∘ z = 0); true and the outcome then, else false.
bool UnconstrainedFirst(const RiccatiSolver::Options& o, const TrackingProblem& problem,
                        const Bounds& bounds, const Trajectory* start,
                        std::chrono::steady_clock::time_point t0, std::vector<Stage>& stages,
                        double lambda_min_R, Summary* summary, Outcome* out) {
  Iterate free{problem, Bounds{}, stages, problem.horizon(), problem.sample_time_s()};
  free.lambda_min_R = lambda_min_R;
  InitPrimal(free, start, o.bound_push);
  InitDuals(free, nullptr);
  *out = Iterations(o, o.unconstrained_first_iterations, t0, &free, summary);
  if (out->status != SolverStatus::kOptimal || !StrictlyInside(bounds, free)) return false;
  WriteSolution(free, summary);
  return true;
}

}  // namespace

void RiccatiSolver::Solve(const TrackingProblem& problem, const Trajectory* initial_guess,
                          const Summary* warm_start, Workspace* workspace, Summary* summary) const {
  problem.RequireNoDeadline("RiccatiSolver");
  const auto t0 = std::chrono::steady_clock::now();
  const int N = problem.horizon();
  std::vector<Stage>& stages = workspace->impl_->stages;
  if (static_cast<int>(stages.size()) < N + 1) stages.resize(N + 1);
  const bool warm = warm_start != nullptr && warm_start->solution.horizon() == N &&
                    static_cast<int>(warm_start->solution.q.size()) == N + 1;
  if (initial_guess && initial_guess->horizon() != N) {
    throw std::invalid_argument("initial_guess: expected " + std::to_string(N) + " controls, got " +
                                std::to_string(initial_guess->horizon()));
  }
  const Bounds bounds = MakeBounds(problem.spec());
  const double lambda_min_R =
      Eigen::SelfAdjointEigenSolver<Matrix6d>(problem.spec().R).eigenvalues()[0];
  if (options_.capture_log) summary->log.clear();
  Outcome out;
  const Trajectory* start = warm ? &warm_start->solution : initial_guess;
  if (!(options_.unconstrained_first && bounds.any() &&
        !(warm && HasBoundMultipliers(*warm_start)) &&
        UnconstrainedFirst(options_, problem, bounds, start, t0, stages, lambda_min_R, summary,
                           &out))) {
    const int fast_path_iterations = out.iterations;
    Iterate it{problem, bounds, stages, N, problem.sample_time_s()};
    it.lambda_min_R = lambda_min_R;
    it.mu = bounds.any() ? (warm ? options_.warm_start_mu_init : options_.mu_init) : 0.0;
    InitPrimal(it, start, warm ? options_.warm_start_bound_push : options_.bound_push);
    InitDuals(it, warm ? warm_start : nullptr);
    out = Iterations(options_, options_.max_iterations, t0, &it, summary);
    out.iterations += fast_path_iterations;
    WriteSolution(it, summary);
  }
  summary->backend = Backend::kRiccati;
  summary->status = out.status;
  summary->message = out.message;
  summary->iterations = out.iterations;
  summary->kkt_residual = out.err;
  summary->solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  FillCommonFields(problem, summary);
}

}  // namespace lyapac::solvers
