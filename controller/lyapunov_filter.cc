#include "controller/lyapunov_filter.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "ur/kinematics.h"

namespace lyapac::controller {

namespace {

using SubMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 6, 6>;
using SubVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 6, 1>;

// A box QP min ½ uᵀHu − cᵀu over lo ≤ u ≤ hi (H SPD 6×6), solved exactly by a primal
// active-set method: each iteration minimises over the face of the working set (one Cholesky
// of the free block), steps to the first blocking bound, or releases the bound whose
// multiplier has the wrong sign. Finite for a strictly convex problem; fixed-size storage.
struct BoxQp {
  Vector6d u = Vector6d::Zero();
  std::array<signed char, kNumJoints> at{};  // −1 at lo, +1 at hi, 0 free
  Eigen::LLT<SubMatrix> llt;
  std::array<int, kNumJoints> free_index{};
  int n_free = 0;

  void Factor(const Matrix6d& H) {
    n_free = 0;
    for (int i = 0; i < kNumJoints; ++i) {
      if (at[i] == 0) free_index[n_free++] = i;
    }
    SubMatrix Hf(n_free, n_free);
    for (int a = 0; a < n_free; ++a) {
      for (int b = 0; b < n_free; ++b) Hf(a, b) = H(free_index[a], free_index[b]);
    }
    llt.compute(Hf);
  }

  // Newton step on the free variables: H_FF p_F = −∇_F, p_W = 0.
  Vector6d FaceStep(const Vector6d& grad) const {
    SubVector rhs(n_free);
    for (int a = 0; a < n_free; ++a) rhs[a] = -grad[free_index[a]];
    const SubVector pf = llt.solve(rhs);
    Vector6d p = Vector6d::Zero();
    for (int a = 0; a < n_free; ++a) p[free_index[a]] = pf[a];
    return p;
  }

  // Releases the bound with the most wrong-signed multiplier; false when all are right
  // (∇_i ≥ 0 at lo, ∇_i ≤ 0 at hi: the KKT conditions hold).
  bool Release(const Vector6d& grad) {
    int worst = -1;
    double worst_value = 0.0;
    for (int i = 0; i < kNumJoints; ++i) {
      const double wrong = at[i] < 0 ? -grad[i] : (at[i] > 0 ? grad[i] : 0.0);
      if (wrong > worst_value) {
        worst_value = wrong;
        worst = i;
      }
    }
    if (worst < 0) return false;
    at[worst] = 0;
    return true;
  }

  void Solve(const Matrix6d& H, const Vector6d& c, const Vector6d& lo, const Vector6d& hi) {
    // Start from the clamped unconstrained minimiser, its clamped joints in the working set.
    const Vector6d u_free = H.llt().solve(c);
    for (int i = 0; i < kNumJoints; ++i) {
      at[i] = u_free[i] <= lo[i] ? -1 : (u_free[i] >= hi[i] ? 1 : 0);
      u[i] = std::clamp(u_free[i], lo[i], hi[i]);
    }
    if (!u_free.allFinite()) u.setZero();
    for (int iter = 0; iter < 64; ++iter) {
      Factor(H);
      const Vector6d grad = H * u - c;
      const Vector6d p = FaceStep(grad);
      if (p.lpNorm<Eigen::Infinity>() <= 1e-15 * (1.0 + u.lpNorm<Eigen::Infinity>())) {
        if (!Release(grad)) return;
        continue;
      }
      double t = 1.0;
      int block = -1;
      for (int i = 0; i < kNumJoints; ++i) {
        if (at[i] != 0) continue;
        const double ti =
            p[i] < 0.0 ? (lo[i] - u[i]) / p[i] : (p[i] > 0.0 ? (hi[i] - u[i]) / p[i] : 2.0);
        if (ti < t) {
          t = ti;
          block = i;
        }
      }
      u += t * p;
      if (block >= 0) {
        at[block] = p[block] < 0.0 ? -1 : 1;
        u[block] = p[block] < 0.0 ? lo[block] : hi[block];
      }
      for (int i = 0; i < kNumJoints; ++i) u[i] = std::clamp(u[i], lo[i], hi[i]);
    }
  }

  bool AnyBound() const {
    for (int i = 0; i < kNumJoints; ++i) {
      if (at[i] != 0) return true;
    }
    return false;
  }

  // du/dμ of the minimiser of ½uᵀ(R + μP)u − (Rû + μp)ᵀu at fixed active set: the free block
  // solves (R + μP)_FF du_F = −(P u − p)_F (the last factorisation is of R + μP).
  Vector6d Derivative(const Vector6d& Pu_minus_p) const { return FaceStep(Pu_minus_p); }
};

// 0 < α < 1: the one rule for the filter's α, whether it comes as an option or as a constant.
bool CheckAlpha(double alpha, std::string* why) {
  if (alpha > 0.0 && alpha < 1.0) return true;
  if (why) *why = "ac_certified.alpha: expected 0 < alpha < 1, got " + std::to_string(alpha);
  return false;
}

bool CheckPositive(double v, const char* field, std::string* why) {
  if (std::isfinite(v) && v > 0.0) return true;
  if (why) *why = std::string("ac_certified.") + field + ": expected a finite value > 0";
  return false;
}

}  // namespace

double ResidualBound(const ur::ActuatorModel& m, double T, double a_c, const Vector6d& qd_max) {
  // Latency is not in it: the filter predicts across it with the commands in flight, and w is
  // the residual against the command that acts in the period (lyapunov_filter.h).
  const double q = m.command_quantum_rad_s;
  double w = 0.0;
  if (m.accel_rad_s2 > 0.0 && a_c > 0.0) {
    // Behind the ramp, modelled (RampAware): the joints average v, which moves by at most ρ = a_c
    // T per period, 2q more on the grid; the command itself by at most ρ + s_m + q.
    const double rho = a_c * T;
    const double du = rho + ur::RampSpeedMargin(rho, m.accel_rad_s2, T) + q;
    // First-order tracking of a ramped command that moves ≤ du per period lags by ≤ τ du.
    w += m.time_constant_s * du;
  } else {
    // The change of the command as sent between periods: at most a_c T (the filter's rate box)
    // plus the rounding to the grid (≤ q), or anything within the limits.
    const double change = a_c > 0.0 ? a_c * T + q : 2.0 * qd_max.maxCoeff();
    // speedj's ramp finishes within the period (a_c ≤ a) and the joints fall short by δτ/2 ≤
    // change²/(2a) (all joints ramp together, τ = max δ / a).
    if (m.accel_rad_s2 > 0.0) w += change * change / (2.0 * m.accel_rad_s2);
    w += m.time_constant_s * change;
  }
  w += m.noise_rad;
  // A period T (1 ± j) moves the joints by up to j T q̇_max more or less.
  w += m.jitter_fraction * T * qd_max.maxCoeff();
  return w;
}

static void SetActuatorConstants(const ur::UrModel& model, const LyapunovFilterOptions& o,
                                 LyapunovFilterConstants* k) {
  const ur::ActuatorModel& m = o.actuator;
  const double T = k->sample_time_s;
  k->actuator = m.name;
  k->quantum_rad_s = m.command_quantum_rad_s;
  k->residual_bound_rad = ResidualBound(m, T, o.command_accel_rad_s2, model.qd_max_rad_s);
  k->jacobian_bound = ur::PositionJacobianBound(model);
  if (m.accel_rad_s2 > 0.0 && o.command_accel_rad_s2 > 0.0) {
    k->ramp_accel_rad_s2 = m.accel_rad_s2;
    k->rate_step_rad_s = o.command_accel_rad_s2 * T;
    // Padded by 10⁻⁹ relative: certify re-derives it with outward rounding (P0).
    k->speed_margin_rad_s =
        ur::RampSpeedMargin(k->rate_step_rad_s, m.accel_rad_s2, T) * (1.0 + 1e-9);
  }
  k->latency_periods = m.latency_periods;
  const double root_lmax = std::sqrt(k->lambda_max_Q);
  const double U = model.qd_max_rad_s.norm();
  // Behind a latency of d periods the filter acts on the predicted q̂(k+d): the joints reach
  // q̂ + w₁, ‖w₁‖ ≤ √6 d w̄, and then move by T u + w₂, so the step's Taylor residual is w₁ + w₂.
  const double d = k->latency_periods;
  const double w = std::sqrt(6.0) * (d + 1.0) * k->residual_bound_rad;
  // m_p: y(k+d) ≥ ŷ − √λ_max J̄ ‖w₁‖, the decrease the filter asks of ŷ must hold for y.
  const double m_p = root_lmax * k->jacobian_bound * std::sqrt(6.0) * d * k->residual_bound_rad;
  // Rounding the command by ≤ q moves the ramp's average by ≤ 2q (ur/actuator.h).
  const double delta = std::sqrt(6.0) * k->quantum_rad_s * (k->ramp_accel_rad_s2 > 0.0 ? 2.0 : 1.0);
  const double H = k->H_m;
  const double m_w = root_lmax * (k->jacobian_bound * w + H * T * U * w + 0.5 * H * w * w);
  const double m_q =
      root_lmax * T * k->jacobian_bound * delta + k->c * (2.0 * U * delta + delta * delta);
  k->margin_actuator = m_w + m_q + m_p;
}

double RequiredBound(const LyapunovFilterConstants& k, double y) {
  double b = std::max(std::sqrt(1.0 - k.alpha) * y, k.b_floor);
  if (k.decrease_step > 0.0) b = std::max(b, y - k.decrease_step);
  return b;
}

bool LyapunovFilterConstants::IsValid(std::string* why) const {
  if (!(sample_time_s > 0.0) || !std::isfinite(sample_time_s)) {
    if (why)
      *why = "sample_time_s: expected a finite value > 0, got " + std::to_string(sample_time_s);
    return false;
  }
  if (!CheckAlpha(alpha, why) || !CheckPositive(ball_radius_m, "ball_radius_m", why)) return false;
  if (!(decrease_step >= 0.0) || !std::isfinite(decrease_step)) {
    if (why) *why = "filter decrease_step: expected a finite value >= 0";
    return false;
  }
  if (!(c >= 0.0) || !std::isfinite(c)) {
    if (why) *why = "filter c: expected a finite value >= 0, got " + std::to_string(c);
    return false;
  }
  // β = b (1 − margin_rel) − margin_abs is smallest at the floor b = b_f; the lemma (g ≤ 0 ⇒
  // ‖Au − d‖ + c‖u‖² ≤ β) is void for β ≤ 0.
  if (!(b_floor * (1.0 - margin_rel) - margin_abs - margin_actuator > 0.0)) {
    if (why) {
      *why = "ac_certified.ball_radius_m: expected a ball whose floor b_f = √λ_min(Q) ρ_b = " +
             std::to_string(b_floor) + " exceeds the margins (β = b_f (1 − " +
             std::to_string(margin_rel) + ") − " + std::to_string(margin_abs) + " − " +
             std::to_string(margin_actuator) + " > 0; the last is the actuator's, for " + actuator +
             " with a residual bound of " + std::to_string(residual_bound_rad) +
             " rad: a larger ball, or ac_certified.command_accel_rad_s2 to bound the residual)";
    }
    return false;
  }
  if (!barrier) return true;
  BarrierOptions o;
  o.enabled = true;
  o.h_min = barrier_h_min;
  o.gamma = barrier_gamma;
  o.hessian_bound = barrier_hessian_bound;
  o.margin_abs = barrier_margin_abs;
  o.margin_rel = barrier_margin_rel;
  return o.IsValid(why);
}

bool LyapunovFilterOptions::IsValid(std::string* why) const {
  if (!CheckAlpha(alpha, why)) return false;
  if (!(decrease_cap_m_s >= 0.0) || !std::isfinite(decrease_cap_m_s)) {
    if (why) *why = "ac_certified.decrease_cap_m_s: expected a finite value >= 0 (0: no cap)";
    return false;
  }
  if (!CheckPositive(ball_radius_m, "ball_radius_m", why)) return false;
  if (!std::isfinite(remainder_bound_m)) {
    if (why) *why = "ac_certified.remainder_bound_m: expected a finite value (<= 0: the model's)";
    return false;
  }
  if (!(margin_rel >= 0.0 && margin_rel < 0.5) || !(margin_abs >= 0.0) ||
      !std::isfinite(margin_abs)) {
    if (why) *why = "ac_certified.margin: expected 0 <= margin_rel < 0.5 and margin_abs >= 0";
    return false;
  }
  if (!(command_accel_rad_s2 >= 0.0) || !std::isfinite(command_accel_rad_s2)) {
    if (why) *why = "ac_certified.command_accel_rad_s2: expected a finite value >= 0";
    return false;
  }
  if (actuator.accel_rad_s2 > 0.0 && command_accel_rad_s2 > actuator.accel_rad_s2) {
    if (why) {
      *why =
          "ac_certified.command_accel_rad_s2: expected at most the actuator's speedj "
          "acceleration " +
          std::to_string(actuator.accel_rad_s2) +
          " rad/s² (the ramp must finish within a "
          "period), got " +
          std::to_string(command_accel_rad_s2);
    }
    return false;
  }
  return barrier.IsValid(why) && actuator.IsValid(why);
}

bool BarrierOptions::IsValid(std::string* why) const {
  if (!enabled) return true;
  const char* field = nullptr;
  if (!(h_min > 0.0) || !std::isfinite(h_min)) {
    field = "h_min: expected a finite value > 0";
  } else if (!(gamma > 0.0 && gamma <= 1.0)) {
    field = "gamma: expected 0 < gamma <= 1";
  } else if (!(hessian_bound > 0.0) || !std::isfinite(hessian_bound)) {
    field = "hessian_bound: expected a finite K > 0 (a bound on ||D^2 h||)";
  } else if (!(margin_abs >= 0.0) || !std::isfinite(margin_abs) || !(margin_rel >= 0.0) ||
             !(margin_rel < 0.5)) {
    field = "margin: expected margin_abs >= 0 and 0 <= margin_rel < 0.5";
  }
  if (field == nullptr) return true;
  if (why) *why = std::string("ac_certified.barrier_") + field;
  return false;
}

LyapunovFilter::LyapunovFilter(const ur::UrModel& model, double sample_time_s, const Matrix3d& Q,
                               const Matrix6d& R, const LyapunovFilterOptions& options)
    : options_(options), R_(R) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  if (!(sample_time_s > 0.0) || !std::isfinite(sample_time_s))
    throw std::invalid_argument("sample_time_s: expected a finite value > 0");
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eq(Q);
  if (!Q.allFinite() || !Q.isApprox(Q.transpose()) || !(eq.eigenvalues().minCoeff() > 0.0))
    throw std::invalid_argument("cost.Q: expected a symmetric positive definite matrix");
  const Eigen::SelfAdjointEigenSolver<Matrix6d> er(R);
  if (!R.allFinite() || !R.isApprox(R.transpose()) || !(er.eigenvalues().minCoeff() > 0.0))
    throw std::invalid_argument("cost.R: expected a symmetric positive definite matrix");
  if (!(model.qd_max_rad_s.minCoeff() > 0.0) || !model.qd_max_rad_s.allFinite())
    throw std::invalid_argument("robot.qd_max_rad_s: expected finite speed limits > 0");
  const ur::ActuatorModel& act = options_.actuator;
  if (act.accel_rad_s2 > 0.0 && options_.command_accel_rad_s2 > 0.0) {
    // The ramp's inverse needs ρ ≤ aT/2, and the rounded command's ramp must still finish
    // within the period: m(ρ) + q ≤ aT.
    const double aT = act.accel_rad_s2 * sample_time_s;
    const double rho = options_.command_accel_rad_s2 * sample_time_s;
    const double m = 2.0 * rho / (1.0 + std::sqrt(std::max(0.0, 1.0 - 2.0 * rho / aT)));
    if (!(2.0 * rho <= aT) || !(m + act.command_quantum_rad_s <= aT)) {
      throw std::invalid_argument(
          "ac_certified.command_accel_rad_s2: expected a_c below a/2 = " +
          std::to_string(0.5 * act.accel_rad_s2) +
          " rad/s^2 (speedj's ramp at a must reach each command within a period of " +
          std::to_string(sample_time_s) +
          " s, the rounded one too), got a_c = " + std::to_string(options_.command_accel_rad_s2));
    }
  }
  k_.sample_time_s = sample_time_s;
  k_.Q = Q;
  k_.L = Q.llt().matrixL();
  k_.lambda_min_Q = eq.eigenvalues().minCoeff() * (1.0 - 1e-12);
  k_.lambda_max_Q = eq.eigenvalues().maxCoeff() * (1.0 + 1e-12);
  k_.H_m = options_.remainder_bound_m > 0.0 ? options_.remainder_bound_m
                                            : ur::FkSecondDerivativeBound(model);
  k_.c = options_.include_remainder
             ? 0.5 * sample_time_s * sample_time_s * k_.H_m * std::sqrt(k_.lambda_max_Q)
             : 0.0;
  k_.alpha = options_.alpha;
  k_.decrease_step = sample_time_s * std::sqrt(k_.lambda_min_Q) * options_.decrease_cap_m_s;
  k_.ball_radius_m = options_.ball_radius_m;
  k_.b_floor = std::sqrt(k_.lambda_min_Q) * options_.ball_radius_m * (1.0 - 1e-6);
  k_.margin_rel = options_.margin_rel;
  k_.margin_abs = options_.margin_abs;
  k_.qd_max_rad_s = model.qd_max_rad_s;
  SetActuatorConstants(model, options_, &k_);
  if (options_.barrier.enabled) {
    k_.barrier = true;
    k_.barrier_h_min = options_.barrier.h_min;
    k_.barrier_gamma = options_.barrier.gamma;
    k_.barrier_hessian_bound = options_.barrier.hessian_bound;
    k_.barrier_margin_abs = options_.barrier.margin_abs;
    k_.barrier_margin_rel = options_.barrier.margin_rel;
  }
  if (!k_.IsValid(&why)) throw std::invalid_argument(why);
}

namespace {

// The filter's problem at one state: g(u) = uᵀPu − 2pᵀu + dd − β², box [−hi, hi].
struct Problem {
  Matrix6d P;
  Vector6d p;
  double dd = 0.0, beta = 0.0;
  Vector6d lo, hi;
  double g(const Vector6d& u) const { return u.dot(P * u) - 2.0 * p.dot(u) + dd - beta * beta; }
};

// (4) The constraint binds: a safeguarded Newton search on μ for φ(μ) = g(u(μ)) = 0, φ
// non-increasing; ends with φ(μ_hi) ≤ 0 and returns u(μ_hi), feasible by construction.
void SolveBinding(const Problem& pr, const Matrix6d& R, const Vector6d& u_hat,
                  const Vector6d& u_phase1, double g_phase1, LyapunovFilterResult* out) {
  BoxQp qp;
  const Vector6d Ru = R * u_hat;
  double mu_lo = 0.0;
  double mu_hi = std::numeric_limits<double>::infinity();
  Vector6d u_hi = u_phase1;
  double g_hi = g_phase1;
  double mu = R.diagonal().maxCoeff() / std::max(pr.P.diagonal().maxCoeff(), 1e-300);
  const double tol = 1e-12 * pr.beta * pr.beta;
  for (int iter = 0; iter < 200; ++iter) {
    qp.Solve(R + mu * pr.P, Ru + mu * pr.p, pr.lo, pr.hi);
    ++out->qp_solves;
    const double phi = pr.g(qp.u);
    if (phi <= 0.0) {
      mu_hi = mu;
      u_hi = qp.u;
      g_hi = phi;
      if (phi >= -tol) break;
    } else {
      mu_lo = mu;
    }
    if (std::isfinite(mu_hi) && mu_hi - mu_lo <= 1e-13 * mu_hi) break;
    // Newton step φ + φ'·Δμ = 0, φ' = 2(Pu − p)ᵀ du/dμ, kept inside the bracket.
    const Vector6d grad_g = pr.P * qp.u - pr.p;
    const double dphi = 2.0 * grad_g.dot(qp.Derivative(grad_g));
    double next = dphi < 0.0 ? mu - phi / dphi : std::numeric_limits<double>::quiet_NaN();
    const bool bracketed = std::isfinite(mu_hi);
    const double high = bracketed ? mu_hi : 1e300;
    if (!(next > mu_lo && next < high)) {
      next = bracketed ? (mu_lo > 0.0 ? std::sqrt(mu_lo * mu_hi) : 0.5 * mu_hi) : 10.0 * mu;
    }
    mu = next;
  }
  out->u = u_hi;
  out->g = g_hi;
  out->mu = mu_hi;
}

// The problem at (e, G, J): g(u) = uᵀPu − 2pᵀu + dᵀd − β², P = AᵀA + 2cβI, p = Aᵀd; y and
// whether b is the floor b_f.
Problem MakeProblem(const LyapunovFilterConstants& k, const Vector3d& e, const Vector3d& G,
                    const Matrix36d& J, double* y, bool* in_ball) {
  Problem pr;
  *y = (k.L.transpose() * e).norm();
  const double b = RequiredBound(k, *y);
  *in_ball = b == k.b_floor;
  pr.beta = b * (1.0 - k.margin_rel) - k.margin_abs - k.margin_actuator;
  const Matrix36d A = k.sample_time_s * (k.L.transpose() * J);
  const Vector3d d = k.L.transpose() * (e + G);
  pr.P.noalias() = A.transpose() * A;
  pr.P.diagonal().array() += 2.0 * k.c * pr.beta;
  pr.p.noalias() = A.transpose() * d;
  pr.dd = d.squaredNorm();
  pr.hi = k.qd_max_rad_s;
  pr.lo = -pr.hi;
  return pr;
}

}  // namespace

double LyapunovFilter::Constraint(const Vector6d& u, const Vector3d& e, const Vector3d& G,
                                  const Matrix36d& J, double* beta_out) const {
  double y = 0.0;
  bool in_ball = false;
  const Problem pr = MakeProblem(k_, e, G, J, &y, &in_ball);
  if (beta_out) *beta_out = pr.beta;
  return pr.g(u);
}

void LyapunovFilter::CommandBox(const Vector6d* u_prev, Vector6d* lo, Vector6d* hi) const {
  *hi = k_.qd_max_rad_s;
  *lo = -*hi;
  // The rate box: the command (behind the ramp: its average) moves at most a_c T from the last
  // one sent (W rests on it); behind the ramp the speed box shrinks by s_m, so that the command
  // realising the average stays within the limits.
  const double step = options_.command_accel_rad_s2 * k_.sample_time_s;
  if (u_prev && step > 0.0) {
    if (RampAware()) {
      *hi = k_.qd_max_rad_s - Vector6d::Constant(k_.speed_margin_rad_s);
      *lo = -*hi;
    }
    *lo = lo->cwiseMax(*u_prev - Vector6d::Constant(step));
    *hi = hi->cwiseMin(*u_prev + Vector6d::Constant(step));
    if (!(lo->array() <= hi->array()).all()) {
      // The last command was outside the limits (cannot be sent): the limits alone.
      *hi = k_.qd_max_rad_s;
      *lo = -*hi;
    }
  }
}

void LyapunovFilter::Solve(const Matrix6d& R, const Vector6d& u_hat, const Vector3d& e,
                           const Vector3d& G, const Matrix36d& J, const Vector6d* u_prev,
                           LyapunovFilterResult* out) const {
  out->flags = 0;
  out->mu = 0.0;
  out->qp_solves = 0;
  bool in_ball = false;
  Problem pr = MakeProblem(k_, e, G, J, &out->y, &in_ball);
  if (in_ball) out->flags |= kFilterInBall;
  out->beta = pr.beta;
  CommandBox(u_prev, &pr.lo, &pr.hi);

  // (1) The actor's command when it is admissible.
  const bool in_box =
      (u_hat.array() >= pr.lo.array()).all() && (u_hat.array() <= pr.hi.array()).all();
  if (in_box && pr.g(u_hat) <= 0.0) {
    out->u = u_hat;
    out->g = pr.g(u_hat);
    return;
  }
  out->flags |= kFilterActive;
  // (2) The R-projection onto the box.
  BoxQp qp;
  qp.Solve(R, R * u_hat, pr.lo, pr.hi);
  ++out->qp_solves;
  if (qp.AnyBound()) out->flags |= kFilterBoxActive;
  if (pr.g(qp.u) <= 0.0) {
    out->u = qp.u;
    out->g = pr.g(qp.u);
    return;
  }
  // (3) Phase I: the least g over the box.
  qp.Solve(pr.P, pr.p, pr.lo, pr.hi);
  ++out->qp_solves;
  const double g_inf = pr.g(qp.u);
  if (g_inf > 0.0) {
    out->flags |= kFilterInfeasible;
    if (qp.AnyBound()) out->flags |= kFilterBoxActive;
    out->u = qp.u;
    out->g = g_inf;
    out->mu = std::numeric_limits<double>::infinity();
    return;
  }
  out->flags |= kFilterConstraint;
  SolveBinding(pr, R, u_hat, qp.u, g_inf, out);
  for (int i = 0; i < kNumJoints; ++i) {
    if (out->u[i] >= pr.hi[i] || out->u[i] <= pr.lo[i]) out->flags |= kFilterBoxActive;
  }
}

void LyapunovFilter::Filter(const Vector6d& u_hat, const Vector3d& e, const Vector3d& G,
                            const Matrix36d& J, LyapunovFilterResult* out, const Vector6d* u_prev,
                            const BarrierState* barrier) const {
  Solve(R_, u_hat, e, G, J, u_prev, out);
  out->lambda = 0.0;
  out->barrier = 0.0;
  Send(e, G, J, u_prev, out);
  if (!barrier || !options_.barrier.enabled) return;
  out->barrier = BarrierConstraint(out->u_plant, *barrier);
  if (out->barrier >= 0.0) return;  // the command without the barrier, bit for bit
  SolveWithBarrier(u_hat, e, G, J, u_prev, *barrier, out);
}

void LyapunovFilter::Send(const Vector3d& e, const Vector3d& G, const Matrix36d& J,
                          const Vector6d* u_prev, LyapunovFilterResult* out) const {
  out->u_plant = out->u;
  if (RampAware() && u_prev) {
    // The solution is the average speed v; the command is the one whose ramp from u_prev
    // averages v (‖v − u_prev‖∞ ≤ ρ ≤ aT/2: it exists), on the grid, and what it averages is
    // what the filter evaluates (g with β + m_q).
    const double a = k_.ramp_accel_rad_s2, T = k_.sample_time_s;
    Vector6d u;
    if (!ur::CommandForAverageSpeed(*u_prev, out->u, a, T, &u)) u = out->u;  // cannot happen
    for (int i = 0; i < kNumJoints; ++i)
      u[i] = ur::QuantizeSpeed(u[i], k_.quantum_rad_s, k_.qd_max_rad_s[i]);
    out->u = u;
    out->u_plant = ur::AverageSpeedOfRamp(*u_prev, u, a, T);
    out->g = SentConstraint(out->u_plant, e, G, J);
    return;
  }
  if (!(k_.quantum_rad_s > 0.0)) return;
  // The command as sent: on the grid, within the limits; g evaluated on it with β + m_q (what
  // the rounding may use of the actuator margin).
  for (int i = 0; i < kNumJoints; ++i)
    out->u[i] = ur::QuantizeSpeed(out->u[i], k_.quantum_rad_s, k_.qd_max_rad_s[i]);
  out->u_plant = out->u;
  out->g = SentConstraint(out->u, e, G, J);
}

namespace {

// The barrier at one state: b(v) = T∇hᵀv − ½KT²‖v‖² − r (BarrierOptions), r with the grid's
// m_q^h (what the solve must meet, so that the rounded command meets b₀) and r₀ without it (what
// the command as sent must meet).
struct Barrier {
  Vector6d g_T;           // T ∇h(q̂)
  double half_KT2 = 0.0;  // ½ K T²
  double r = 0.0, r0 = 0.0;
  double b(const Vector6d& v) const { return g_T.dot(v) - half_KT2 * v.squaredNorm() - r; }
  double b0(const Vector6d& v) const { return b(v) + (r - r0); }
};

Barrier MakeBarrier(const LyapunovFilterConstants& k, const BarrierOptions& o,
                    const BarrierState& s, bool ramp_aware) {
  const double T = k.sample_time_s, K = o.hessian_bound, w = k.residual_bound_rad;
  const double U = k.qd_max_rad_s.norm(), g1 = s.grad.lpNorm<1>();
  const double delta = k.quantum_rad_s * (ramp_aware ? 2.0 : 1.0);  // per joint, as m_q's
  const double r6 = std::sqrt(6.0);
  Barrier br;
  br.g_T = T * s.grad;
  br.half_KT2 = 0.5 * K * T * T;
  const double m_h = o.margin_abs + o.margin_rel * std::abs(s.h);
  br.r0 = -o.gamma * (s.h - o.h_min) + g1 * w + K * (r6 * T * U * w + 3.0 * w * w) + m_h;
  br.r = br.r0 + T * g1 * delta + K * T * T * (r6 * U * delta + 3.0 * delta * delta);
  return br;
}

}  // namespace

double LyapunovFilter::BarrierConstraint(const Vector6d& v, const BarrierState& state) const {
  if (!options_.barrier.enabled) return 0.0;
  return MakeBarrier(k_, options_.barrier, state, RampAware()).b0(v);
}

// The barrier binds at the command without it (b₀ < 0 there). Over the box B and S = B ∩ {g ≤ 0}:
// (B1) v_b = argmax_B b, separable (v_j = clip(∂_jh/(KT))): b(v_b) < 0 means no command keeps
// the barrier, kFilterBarrierInfeasible, v_b is sent. (B2) v_∞ = argmax_S b, Solve with R = I
// and û = ∇h/(KT) (½‖v − ∇h/(KT)‖² = −b(v)/(KT²) + const): S empty or b(v_∞) < 0 is the conflict,
// v_b is sent. (B3) v(λ) = argmin_S ½(v − û)ᵀR(v − û) − λ b(v), i.e. Solve with R_λ = R + λKT²I
// and û_λ = R_λ⁻¹(Rû + λT∇h); φ(λ) = b(v(λ)) does not decrease in λ (S fixed and convex), so a
// bracket around its root, searched below, ends at λ_hi with φ(λ_hi) ≥ 0: v(λ_hi) is sent (v_∞
// when no finite λ reaches φ ≥ 0).
void LyapunovFilter::SendBarrierMaximiser(const Vector6d& v_b, std::uint32_t flag,
                                          const Vector3d& e, const Vector3d& G, const Matrix36d& J,
                                          const Vector6d* u_prev, LyapunovFilterResult* out) const {
  const std::uint32_t keep = out->flags & kFilterInBall;
  out->u = v_b;
  out->g = Constraint(v_b, e, G, J);  // (Send re-evaluates it on the grid)
  out->flags = keep | kFilterActive | flag;
  out->lambda = std::numeric_limits<double>::infinity();
  Send(e, G, J, u_prev, out);
  if (out->g > 0.0) out->flags |= kFilterInfeasible;
}

void LyapunovFilter::SolveWithBarrier(const Vector6d& u_hat, const Vector3d& e, const Vector3d& G,
                                      const Matrix36d& J, const Vector6d* u_prev,
                                      const BarrierState& state, LyapunovFilterResult* out) const {
  const Barrier br = MakeBarrier(k_, options_.barrier, state, RampAware());
  const double KT2 = 2.0 * br.half_KT2;
  Vector6d lo, hi;
  CommandBox(u_prev, &lo, &hi);
  const Vector6d v_free = state.grad / (options_.barrier.hessian_bound * k_.sample_time_s);
  const Vector6d v_b = v_free.cwiseMax(lo).cwiseMin(hi);
  const auto send_barrier_maximiser = [&](std::uint32_t flag) {
    SendBarrierMaximiser(v_b, flag, e, G, J, u_prev, out);
    out->barrier = br.b0(out->u_plant);
  };
  if (br.b(v_b) < 0.0) return send_barrier_maximiser(kFilterBarrierInfeasible);
  LyapunovFilterResult top;
  if ((out->flags & kFilterInfeasible) == 0) {
    Solve(Matrix6d::Identity(), v_free, e, G, J, u_prev, &top);
  }
  if ((out->flags & kFilterInfeasible) != 0 || (top.flags & kFilterInfeasible) != 0 ||
      br.b(top.u) < 0.0) {
    return send_barrier_maximiser(kFilterBarrierConflict);
  }
  const Vector6d Ru = R_ * u_hat;
  LyapunovFilterResult trial, best = top;
  const auto solve_at = [&](double lambda) {
    Matrix6d R_l = R_;
    R_l.diagonal().array() += lambda * KT2;
    const Vector6d u_l = R_l.llt().solve(Ru + lambda * br.g_T);
    Solve(R_l, u_l, e, G, J, u_prev, &trial);
    return br.b(trial.u);
  };
  // The bracket [λ_lo, λ_hi], φ(λ_lo) < 0 ≤ φ(λ_hi), grown ×10 up or down from λ₀, then regula
  // falsi in ln λ with the Illinois rule, until 0 ≤ φ(λ_hi) ≤ tol (the barrier met with a slack
  // of 10⁻⁹ of its scale) or a relative width of 10⁻¹².
  const double tol = 1e-9 * (std::abs(br.r) + br.g_T.lpNorm<1>() * k_.qd_max_rad_s.maxCoeff());
  double lambda_lo = 0.0, lambda_hi = std::numeric_limits<double>::infinity();
  double phi_lo = 0.0, phi_hi = 0.0;  // (the Illinois rule halves these; φ(λ_hi) is phi_best)
  double phi_best = 0.0;
  double lambda = R_.diagonal().maxCoeff() / KT2;
  int qp_solves = top.qp_solves, kept = 0;  // kept: the end replaced last (+1 hi, −1 lo)
  for (int iter = 0; iter < 100; ++iter) {
    const double phi = solve_at(lambda);
    qp_solves += trial.qp_solves;
    if (phi >= 0.0) {
      lambda_hi = lambda;
      phi_hi = phi;
      phi_best = phi;
      best = trial;
      if (kept == 1) phi_lo *= 0.5;
      kept = 1;
    } else {
      lambda_lo = lambda;
      phi_lo = phi;
      if (kept == -1) phi_hi *= 0.5;
      kept = -1;
    }
    if (!std::isfinite(lambda_hi)) {
      if (lambda > 1e300) break;  // v_∞ (best = top) then
      lambda *= 10.0;
      continue;
    }
    if (phi_best <= tol || lambda_hi - lambda_lo <= 1e-12 * lambda_hi) break;
    if (lambda_lo == 0.0) {
      lambda = 0.1 * lambda_hi;  // φ(λ) → φ(0) < 0 as λ → 0: this ends
      continue;
    }
    const double t_lo = std::log(lambda_lo), t_hi = std::log(lambda_hi);
    double t = t_hi - phi_hi * (t_hi - t_lo) / (phi_hi - phi_lo);
    t = std::clamp(t, t_lo + 0.01 * (t_hi - t_lo), t_hi - 0.01 * (t_hi - t_lo));
    lambda = std::exp(t);
  }
  const std::uint32_t in_ball = out->flags & kFilterInBall;
  *out = best;
  out->flags |= in_ball | kFilterActive | kFilterBarrierActive;
  out->qp_solves = qp_solves;
  out->lambda = lambda_hi;
  Send(e, G, J, u_prev, out);
  out->barrier = br.b0(out->u_plant);
  if (out->barrier < 0.0) out->flags |= kFilterBarrierInfeasible;  // (the margin covers the grid)
}

double LyapunovFilter::SentConstraint(const Vector6d& u, const Vector3d& e, const Vector3d& G,
                                      const Matrix36d& J) const {
  double y = 0.0;
  bool in_ball = false;
  Problem pr = MakeProblem(k_, e, G, J, &y, &in_ball);
  const double U = k_.qd_max_rad_s.norm();
  const double delta = std::sqrt(6.0) * k_.quantum_rad_s * (RampAware() ? 2.0 : 1.0);
  const double m_q = std::sqrt(k_.lambda_max_Q) * k_.sample_time_s * k_.jacobian_bound * delta +
                     k_.c * (2.0 * U * delta + delta * delta);
  const double beta = pr.beta + m_q;
  pr.P.diagonal().array() += 2.0 * k_.c * (beta - pr.beta);
  pr.beta = beta;
  return pr.g(u);
}

}  // namespace lyapac::controller
