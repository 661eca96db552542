#include "lyapunov/online_lyapunov.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

#include "controller/critic_law.h"
#include "controller/network.h"

namespace lyapac::lyapunov {

namespace {

bool Fail(std::string* why, std::string message) {
  if (why) *why = std::move(message);
  return false;
}

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

template <int N>
double SpectralNormOf(const Eigen::Matrix<double, N, N>& A) {
  Eigen::JacobiSVD<Eigen::Matrix<double, N, N>> svd(A);
  return svd.singularValues()(0);
}

bool NormMatches(double expected, double got, const char* field, std::string* why) {
  if (!(std::abs(expected - got) <= 1e-9 * std::max(std::abs(expected), 1e-300))) {
    return Fail(why, std::string("constants.") + field + ": expected " + Num(expected) +
                         " (of the controller's weights), got " + Num(got));
  }
  return true;
}

}  // namespace

bool OnlineLyapunovOptions::IsValid(std::string* why) const {
  if (cost_to_go == CostToGo::kRollout) {
    return Fail(why,
                "cost_to_go: expected 'critic' or 'bellman' online, got 'rollout' (it needs the "
                "run's future)");
  }
  return true;
}

bool OnlineLyapunov::Check(const DesignConstants& c, const Matrix3d& Q, const Matrix6d& R,
                           const OnlineLyapunovOptions& o, std::string* why) {
  if (!o.IsValid(why)) return false;
  auto positive = [why](double v, const char* field) {
    if (std::isfinite(v) && v > 0.0) return true;
    return Fail(why,
                std::string("constants.") + field + ": expected a finite value > 0, got " + Num(v));
  };
  if (!positive(c.sample_time_s, "sample_time_s") || !positive(c.xi, "xi") ||
      !positive(c.gamma, "gamma") || !positive(c.norm_Q, "norm_Q") ||
      !positive(c.norm_R, "norm_R") || !positive(c.norm_R_inv, "norm_R_inv")) {
    return false;
  }
  for (auto [v, field] : {std::pair{c.phi_cM, "phi_cM"}, std::pair{c.eps_cM, "eps_cM"},
                          std::pair{c.sigma_M, "sigma_M"}}) {
    if (!(std::isfinite(v) && v >= 0.0)) {
      return Fail(
          why, std::string("constants.") + field + ": expected a finite value >= 0, got " + Num(v));
    }
  }
  if (std::isnan(c.r_e) || std::isnan(c.r_ue) || c.r_e < 0.0 || c.r_ue < 0.0) {
    return Fail(why, "constants.r_e_m/r_ue_rad_s: expected radii >= 0 (eq. 22), got " + Num(c.r_e) +
                         " and " + Num(c.r_ue));
  }
  if (!Q.allFinite() || !R.allFinite()) return Fail(why, "cost.Q/cost.R: expected finite entries");
  Eigen::FullPivLU<Matrix6d> lu(R);
  if (!lu.isInvertible()) return Fail(why, "cost.R: expected an invertible matrix");
  const Matrix6d R_inv = lu.inverse();
  return NormMatches(SpectralNormOf<3>(Q), c.norm_Q, "norm_Q", why) &&
         NormMatches(SpectralNormOf<6>(R), c.norm_R, "norm_R", why) &&
         NormMatches(SpectralNormOf<6>(R_inv), c.norm_R_inv, "norm_R_inv", why);
}

OnlineLyapunov::OnlineLyapunov(const DesignConstants& constants, const Matrix3d& Q,
                               const Matrix6d& R, const OnlineLyapunovOptions& options)
    : constants_(constants), options_(options) {
  std::string why;
  if (!Check(constants_, Q, R, options_, &why)) throw std::invalid_argument(why);
  // The same inverse as LyapunovEvaluator's R_inv_ (R.inverse()), so D(k) agrees bit for bit.
  R_inv_ = R.inverse();
}

const OnlineLyapunovSample& OnlineLyapunov::Update(int step, const Eigen::Ref<const Vector6d>& q,
                                                   const controller::StepOutput& out) {
  ++counts_.cycles;
  sample_ = OnlineLyapunovSample();
  if (out.status != controller::StepStatus::kOk || !q.allFinite()) {
    has_previous_ = false;
    return sample_;
  }
  Cycle& b = cycles_[current_];
  RecordCycle(step, q, out, &b);
  const Cycle& a = cycles_[1 - current_];
  if (has_previous_ && step == a.step + 1) {
    CompleteDifference(a, b, &sample_);
    Count(sample_);
  } else if (has_previous_) {
    sample_.flags = kLcGap;
    ++counts_.gaps;
  }
  has_previous_ = true;
  current_ = 1 - current_;
  return sample_;
}

void OnlineLyapunov::RecordCycle(int step, const Eigen::Ref<const Vector6d>& q,
                                 const controller::StepOutput& out, Cycle* b) const {
  const DesignConstants& c = constants_;
  const double T = c.sample_time_s;
  // State k: what (eq. 21) and (eq. 22) need, as LyapunovEvaluator::Evaluate computes it.
  b->step = step;
  b->e = out.e;
  b->e_c = out.e_c;
  b->lambda_hat = out.lambda_hat;
  b->q = q;
  b->psi = out.psi;
  b->e_sq = out.e.squaredNorm();
  b->ec_sq = out.e_c.squaredNorm();
  b->e_norm = std::sqrt(b->e_sq);
  b->ue_norm = (out.u_d - out.u).norm();
  b->J_norm = SpectralNorm36(out.J);
  b->D_norm = SpectralNorm36(T * T * out.J * R_inv_);  // D(k) = T² J(k) R⁻¹ (eq. 14)
  b->bound21 = Bound21(c, b->e_norm, b->ue_norm, b->J_norm, b->D_norm);
}

void OnlineLyapunov::CompleteDifference(const Cycle& a, const Cycle& b,
                                        OnlineLyapunovSample* s) const {
  const DesignConstants& c = constants_;
  s->step = a.step;
  double dJ = 0.0;
  if (options_.cost_to_go == CostToGo::kBellman) {
    // J(k) = ψ(k) + J(k+1) (eq. 6); J(k+1) := 0, as in Evaluate.
    dJ = -a.psi;
    s->L_k = LyapunovValue(a.e_sq, a.ec_sq, a.psi, c.gamma, c.xi);
    s->L_k1 = LyapunovValue(b.e_sq, b.ec_sq, 0.0, c.gamma, c.xi);
  } else {
    // λ̂ ≈ ∂J/∂q (eq. 7), trapezoid along the step. Evaluate's model plant has
    // q(k+1) − q(k) = T u(k) (eq. 1); online the measured increment is used (speedj ramps,
    // coalesced packages and the arm's own lag make them differ). J(k) := 0, as in Evaluate.
    dJ = 0.5 * (a.lambda_hat + b.lambda_hat).dot(b.q - a.q);
    s->L_k = LyapunovValue(a.e_sq, a.ec_sq, 0.0, c.gamma, c.xi);
    s->L_k1 = LyapunovValue(b.e_sq, b.ec_sq, dJ, c.gamma, c.xi);
  }
  // (eq. 18) as differences of like terms; tr(e_c Ξ e_cᵀ) = Ξ‖e_c‖² for e_c ∈ R^m. e(k+1) is
  // the measured error at q(k+1), not the prediction of (eq. 14).
  s->dL_error = (b.e - a.e).dot(b.e + a.e);
  s->dL_critic = 0.5 * c.xi * (b.e_c - a.e_c).dot(b.e_c + a.e_c);
  s->dL_cost = 2.0 * c.gamma * dJ;
  s->dL = s->dL_error + s->dL_critic + s->dL_cost;
  s->bound21 = a.bound21;
  s->margin = s->dL - s->bound21;
  s->tolerance = ComparisonTolerance(std::abs(s->L_k) + std::abs(s->L_k1) + std::abs(s->bound21));
  s->e_norm = a.e_norm;
  s->ue_norm = a.ue_norm;
  s->J_norm = a.J_norm;
  s->D_norm = a.D_norm;
  s->flags = kLcEvaluated;
  if (!(s->dL < -s->tolerance)) s->flags |= kLcNotDecreasing;
  if (!(s->margin <= s->tolerance)) s->flags |= kLcBound21Violated;
  if (a.e_norm > c.r_e || a.ue_norm > c.r_ue) s->flags |= kLcOutsideUub;  // (eq. 22)
}

void OnlineLyapunov::Count(const OnlineLyapunovSample& s) {
  const bool not_decreasing = (s.flags & kLcNotDecreasing) != 0;
  const bool violated = (s.flags & kLcBound21Violated) != 0;
  const bool outside = (s.flags & kLcOutsideUub) != 0;
  ++counts_.evaluated;
  counts_.not_decreasing += not_decreasing;
  counts_.bound21_violated += violated;
  counts_.outside_uub += outside;
  counts_.not_decreasing_outside_uub += not_decreasing && outside;
  if (s.margin > counts_.worst_margin) {
    counts_.worst_margin = s.margin;
    counts_.worst_margin_step = s.step;
  }
  counts_.max_dL = std::max(counts_.max_dL, s.dL);
}

bool ConstantsMatchController(const DesignConstants& c, const controller::KinematicController& ctl,
                              std::string* why) {
  if (!ctl.learns()) {
    return Fail(why, "constants: expected a controller with a critic, got '" +
                         std::string(ctl.name()) + "'");
  }
  const double xi = ctl.critic_law()->xi;
  const int h = ctl.critic_network()->hidden();
  const double T = ctl.common().sample_time_s;
  if (!(std::abs(c.sample_time_s - T) <= 1e-12)) {
    return Fail(why, "constants.sample_time_s: expected " + Num(T) +
                         " s (the controller's T), got " + Num(c.sample_time_s));
  }
  if (c.xi != xi) {
    return Fail(why, "constants.xi: expected " + Num(xi) + " (the controller's), got " + Num(c.xi));
  }
  if (c.hidden_units != h) {
    return Fail(why, "constants.hidden_units: expected " + std::to_string(h) +
                         " (the controller's), got " + std::to_string(c.hidden_units));
  }
  return OnlineLyapunov::Check(c, ctl.common().Q, ctl.common().R, OnlineLyapunovOptions(), why);
}

}  // namespace lyapac::lyapunov
