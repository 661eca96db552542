// Certify and MergeCertificates: (P0) constants, the two searches, the conclusion.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "certify/certify.h"
#include "controller/trajectory.h"

namespace lyapac::certify {

using lyapunov::Certificate;
using lyapunov::CertificateFailure;
using lyapunov::LeafStatus;
using nlohmann::json;

namespace {

struct ReferenceBounds {
  double G_max = 0.0, speed = 0.0, accel = 0.0;
  std::string how;
};

// Ellipse: ‖ẋ_d‖ = ω‖a_sin cos − a_cos sin‖ ≤ ω √(‖a_sin‖² + ‖a_cos‖²) (Cauchy–Schwarz), so
// ‖G‖ ≤ T ω √(…) for every t; ‖ẍ_d‖ ≤ ω² √(…). Other types: the maximum over the scenario's steps.
ReferenceBounds BoundReference(const controller::TrajectoryOptions& ref, double T,
                               double duration_s) {
  ReferenceBounds b;
  if (ref.type == controller::TrajectoryType::kEllipse) {
    Interval n2(0.0);
    for (int i = 0; i < 3; ++i)
      n2 += Sqr(Interval(ref.axis_sin_m[i])) + Sqr(Interval(ref.axis_cos_m[i]));
    const Interval w = Abs(Interval(ref.angular_speed_rad_s));
    const Interval speed = w * Sqrt(n2);
    b.speed = speed.hi;
    b.G_max = (Interval(T) * speed).hi;
    b.accel = (Sqr(w) * Sqrt(n2)).hi;
    b.how = "ellipse: T·|ω|·√(‖a_sin‖² + ‖a_cos‖²), rounded up; valid for all t";
    return b;
  }
  const auto traj = controller::MakeTrajectory(ref);
  const long long steps = static_cast<long long>(std::ceil(duration_s / T)) + 1;
  Vector3d G_prev = Vector3d::Zero();
  for (long long k = 0; k <= steps; ++k) {
    const Vector3d G = traj->Position((k + 1) * T) - traj->Position(k * T);
    b.G_max = std::max(b.G_max, G.norm());
    if (k > 0) b.accel = std::max(b.accel, (G - G_prev).norm() / (T * T));
    G_prev = G;
  }
  b.G_max = NextUp(NextUp(b.G_max * (1.0 + 1e-12)));
  b.speed = NextUp(b.G_max / T);
  b.accel = NextUp(b.accel * (1.0 + 1e-12));
  b.how = "sampled: the maximum of ‖G(k)‖ over the scenario's " + std::to_string(steps + 1) +
          " steps, times (1 + 1e-12); valid on that time grid only, not for all t";
  return b;
}

void AddConstant(Certificate* c, std::string name, double v, std::string bound, std::string how) {
  c->constants.push_back({std::move(name), v, std::move(bound), std::move(how)});
}

CertificateFailure P0Failure(const std::string& message, json numbers) {
  CertificateFailure f;
  f.present = true;
  f.obligation = "P0";
  f.message = message;
  f.numbers = std::move(numbers);
  return f;
}

// The eigenvalue and remainder constants; false (with *failure) when Cholesky cannot confirm.
bool QuadraticFormConstants(const CertifyProblem& p, Certificate* c, ErrorObligationData* d,
                            double* lmax, CertificateFailure* failure) {
  double lmin = 0.0;
  if (!EigenBoundsOfLLt(p.filter.L, &lmin, lmax)) {
    *failure = P0Failure("interval Cholesky cannot bound the eigenvalues of L Lᵀ", json::object());
    return false;
  }
  AddConstant(c, "lambda_min_LLt", lmin, "lower",
              "interval Cholesky of L Lᵀ − t I succeeds, t = float λ_min (1 − δ), δ the first of "
              "1e-14, 1e-12, 1e-9, 1e-6 that works");
  AddConstant(c, "lambda_max_LLt", *lmax, "upper",
              "interval Cholesky of t I − L Lᵀ succeeds, t = float λ_max (1 + δ), δ as for λ_min");
  const double H = RemainderBoundUpper(p.model);
  AddConstant(c, "H_rig_m", H, "upper",
              "‖∂²p/∂q_i∂q_j‖ ≤ Σ_{k ≥ max(i,j)} √(a_k² + d_k²) + ‖tool translation‖, Gershgorin "
              "row sums, interval arithmetic rounded up; valid for all q");
  const Interval T(p.filter.sample_time_s);
  const Interval c_rig = Interval(0.5) * Sqr(T) * Interval(H) * Sqrt(Interval(*lmax));
  AddConstant(c, "c_rig", c_rig.hi, "upper", "½ T² H_rig √λ_max(L Lᵀ), rounded up");
  AddConstant(c, "c_filter", p.filter.c, "exact",
              "the filter's c (its constraint's remainder term)");
  AddConstant(c, "H_filter_m", p.filter.H_m, "exact", "the filter's H");
  d->sqrt_lambda_min_lower = Sqrt(Interval(lmin)).lo;
  d->c_excess_upper = std::max(0.0, (c_rig - Interval(p.filter.c)).hi);
  AddConstant(c, "c_excess", d->c_excess_upper, "upper", "(c_rig − c_filter)⁺");
  c->filter_covers_remainder = c_rig.hi <= p.filter.c;
  return true;
}

// The actuator: the filter's margin must cover m_w + m_q computed with rigorous constants
// (H_rig, c_rig, J̄_rig, √λ_max; lyapunov_filter.h "The actuator"), for its W and its grid.
bool ActuatorMarginCovered(const CertifyProblem& p, double lmax, Certificate* c,
                           CertificateFailure* failure) {
  const controller::LyapunovFilterConstants& f = p.filter;
  const Interval root_lmax = Sqrt(Interval(lmax)), T(f.sample_time_s);
  const Interval H(RemainderBoundUpper(p.model)), J(JacobianBoundUpper(p.model));
  Interval U2(0.0);
  for (int j = 0; j < kNumJoints; ++j) U2 += Sqr(Interval(f.qd_max_rad_s[j]));
  const Interval U = Sqrt(U2), six = Sqrt(Interval(6.0));
  // Behind the modelled ramp, rounding the command by ≤ q moves its average by ≤ 2q.
  // Behind a latency of d periods the prediction's error (≤ d w̄ per joint) and the period's
  // own residual (≤ w̄) add up in the step's Taylor bound, and y(k+d) ≥ ŷ − √λ_max J̄ √6 d w̄.
  const Interval d(static_cast<double>(f.latency_periods));
  const Interval w = six * (d + Interval(1.0)) * Interval(f.residual_bound_rad),
                 w_pred = six * d * Interval(f.residual_bound_rad),
                 delta = six * Interval(f.quantum_rad_s) *
                         Interval(f.ramp_accel_rad_s2 > 0.0 ? 2.0 : 1.0);
  const Interval c_rig = Interval(0.5) * Sqr(T) * H * root_lmax;
  const Interval c_max(0.0, std::max(c_rig.hi, f.c));
  const Interval m_w = root_lmax * (J * w + H * T * U * w + Interval(0.5) * H * Sqr(w));
  const Interval m_q = root_lmax * T * J * delta + c_max * (Interval(2.0) * U * delta + Sqr(delta));
  const Interval m_p = root_lmax * J * w_pred;
  // No residual and no grid: nothing to cover (outward rounding would make 0 a subnormal).
  const bool none = f.residual_bound_rad == 0.0 && f.quantum_rad_s == 0.0;
  if (f.latency_periods < 0 || f.latency_periods >= 16) {
    *failure = P0Failure("the filter's latency is not 0..15 periods",
                         {{"latency_periods", static_cast<double>(f.latency_periods)}});
    return false;
  }
  const double required = none ? 0.0 : (m_w + m_q + m_p).hi;
  AddConstant(c, "jacobian_bound_rig", J.hi, "upper",
              "√(Σ_j L_j²) ≥ ‖J_pos‖_F for all q, the reach bounds of H_rig");
  AddConstant(c, "margin_actuator_required", required, "upper",
              "m_w + m_q + m_p with H_rig, c_rig, J̄_rig for the residual bound " +
                  std::to_string(f.residual_bound_rad) + " rad and the quantum " +
                  std::to_string(f.quantum_rad_s) + " rad/s of the actuator '" + f.actuator +
                  "', predicted across " + std::to_string(f.latency_periods) + " periods");
  AddConstant(c, "margin_actuator", f.margin_actuator, "exact", "the filter's actuator margin");
  if (!(f.margin_actuator >= required)) {
    *failure = P0Failure("the filter's actuator margin does not cover its residual bound and grid",
                         {{"margin_actuator", f.margin_actuator}, {"required_upper", required}});
    return false;
  }
  return true;
}

// The modelled ramp (lyapunov_filter.h "The actuator"): the filter solves for the average speed
// v in the box |v_j| ≤ q̇_max,j − s_m and sends the command u whose ramp from the last one
// averages v. Proved here: the ramp from u_prev to u finishes within the period (ρ ≤ aT/2 and
// m(ρ) + q ≤ aT, m = 2ρ/(1 + √(1 − 2ρ/(aT)))), and s_m ≥ ρ x/(1 − x), x = m/(2aT), the most
// |u_j − v_j| can be, so that u stays within the limits. False (with *failure) otherwise.
bool RampConstantsHold(const CertifyProblem& p, Certificate* c, CertificateFailure* failure) {
  const controller::LyapunovFilterConstants& f = p.filter;
  if (!(f.ramp_accel_rad_s2 > 0.0)) return true;
  const Interval aT = Interval(f.ramp_accel_rad_s2) * Interval(f.sample_time_s);
  const Interval rho(f.rate_step_rad_s);
  const Interval r = Interval(2.0) * rho / aT;
  bool ok = f.rate_step_rad_s > 0.0 && r.hi <= 1.0;
  double needed = std::numeric_limits<double>::infinity();
  if (ok) {
    const Interval m = Interval(2.0) * rho / (Interval(1.0) + Sqrt(Interval(1.0) - r));
    const Interval x = m / (Interval(2.0) * aT);
    needed = (rho * x / (Interval(1.0) - x)).hi;
    ok = (m + Interval(f.quantum_rad_s)).hi <= aT.lo && f.speed_margin_rad_s >= needed;
  }
  AddConstant(c, "speed_margin_required", needed, "upper",
              "ρ x/(1 − x) of speedj's ramp at a = " + std::to_string(f.ramp_accel_rad_s2) +
                  " rad/s² and ρ = a_c T = " + std::to_string(f.rate_step_rad_s) + " rad/s");
  if (!ok) {
    *failure = P0Failure(
        "the modelled ramp: rho > aT/2, the rounded command's ramp does not finish within the "
        "period, or the filter's speed margin does not cover the command's excess",
        {{"rate_step_rad_s", f.rate_step_rad_s},
         {"ramp_accel_rad_s2", f.ramp_accel_rad_s2},
         {"speed_margin_rad_s", f.speed_margin_rad_s},
         {"required_upper", needed}});
  }
  return ok;
}

// The singularity barrier (controller/lyapunov_filter.h BarrierOptions): (P1) proves every leaf
// proved or below h_min, which puts {h ≥ h_min} ∩ box inside the region; with h ≤ σ_min² that
// needs h_min > s² (the points with σ_min ≤ s then have h < h_min, so the search can end).
bool BarrierConstantsHold(const CertifyProblem& p, Certificate* c, CertificateFailure* failure) {
  const controller::LyapunovFilterConstants& f = p.filter;
  if (!f.barrier) return true;
  const double s2 = Sqr(Interval(p.sigma_min_m)).hi;
  AddConstant(c, "barrier_h_min", f.barrier_h_min, "exact", "the filter's barrier threshold");
  AddConstant(c, "sigma_min_sq", s2, "upper", "s², rounded up");
  if (f.barrier_h_min > s2) return true;
  *failure = P0Failure(
      "the barrier's h_min is not above s²: {h ≥ h_min} is not inside {σ_min ≥ s} (h ≤ σ_min²), "
      "so no region of proved leaves can contain it; raise ac_certified.barrier_h_min or lower "
      "certificate.sigma_min_m",
      {{"barrier_h_min", f.barrier_h_min}, {"sigma_min_sq_upper", s2}});
  return false;
}

// (P0): every constant with how it was bounded; fills d. False (with *failure) on a violation.
bool ComputeConstants(const CertifyProblem& p, Certificate* c, ErrorObligationData* d,
                      CertificateFailure* failure) {
  const controller::LyapunovFilterConstants& f = p.filter;
  double lmax = 0.0;
  if (!QuadraticFormConstants(p, c, d, &lmax, failure)) return false;
  const ReferenceBounds rb = BoundReference(p.reference, f.sample_time_s, p.duration_s);
  c->region.G_max_m = rb.G_max;
  c->region.G_max_how = rb.how;
  c->region.reference_speed_bound_m_s = rb.speed;
  c->region.reference_accel_bound_m_s2 = rb.accel;
  AddConstant(c, "G_max_m", rb.G_max, "upper", rb.how);
  AddConstant(c, "reference_speed_bound_m_s", rb.speed, "upper", "G_max / T (ellipse: |ω|√(…))");
  AddConstant(c, "reference_accel_bound_m_s2", rb.accel, "upper", "ellipse: ω²√(…); informative");
  // Behind the modelled ramp the filter's box for the average speed is the limits less s_m.
  d->qd_min = f.qd_max_rad_s.minCoeff() - f.speed_margin_rad_s;
  if (f.speed_margin_rad_s > 0.0) d->qd_min = std::nextafter(d->qd_min, 0.0);
  AddConstant(c, "qd_min_rad_s", d->qd_min, f.speed_margin_rad_s > 0.0 ? "lower" : "exact",
              "min_j q̇_max,j of the filter, less its speed margin s_m");
  if (!RampConstantsHold(p, c, failure)) return false;
  Interval ub(0.0);
  for (int j = 0; j < kNumJoints; ++j) ub += Sqr(Interval(f.qd_max_rad_s[j]));
  d->U_box_sq_upper = ub.hi;
  AddConstant(c, "U_box_sq", ub.hi, "upper", "Σ_j q̇_max,j², rounded up: ‖u‖² within the box");
  const Interval y_rho = Interval(d->sqrt_lambda_min_lower) * Interval(f.ball_radius_m);
  d->y_rho = y_rho.lo;
  c->y_rho = y_rho.lo;
  c->y_max = (Sqrt(Interval(lmax)) * Interval(p.error_max_m)).hi;
  d->localize_width = c->y_max / 1024.0;
  AddConstant(c, "y_rho", c->y_rho, "lower", "√λ_min ρ_b: ‖e‖ ≥ ρ_b implies y ≥ y_rho");
  AddConstant(c, "y_max", c->y_max, "upper", "√λ_max E: ‖e‖ ≤ E implies y ≤ y_max");
  AddConstant(c, "b_floor", f.b_floor, "exact", "the filter's b_f");
  d->T = f.sample_time_s;
  d->s = p.sigma_min_m;
  d->G_max = rb.G_max;
  d->c_f = f.c;
  d->alpha = f.alpha;
  d->decrease_step = f.decrease_step;
  d->b_floor = f.b_floor;
  d->margin_rel = f.margin_rel;
  d->margin_abs = f.margin_abs;
  d->margin_actuator = f.margin_actuator;
  if (!ActuatorMarginCovered(p, lmax, c, failure)) return false;
  // β at the floor, the smallest β of the filter: the lemma of (P3) needs it positive.
  const Interval beta_min = Interval(f.b_floor) * (Interval(1.0) - Interval(f.margin_rel)) -
                            Interval(f.margin_abs) - Interval(f.margin_actuator);
  AddConstant(c, "beta_min", beta_min.lo, "lower",
              "b_f (1 − margin_rel) − margin_abs − margin_actuator, rounded down");
  if (!(beta_min.lo > 0.0)) {
    *failure = P0Failure("β ≤ 0 at the ball's floor: the filter's lemma is void",
                         {{"b_floor", f.b_floor}, {"beta_min_lower", beta_min.lo}});
    return false;
  }
  if (!(f.b_floor < c->y_rho)) {
    *failure = P0Failure("b_f ≥ √λ_min ρ_b: the ball {V ≤ ½ b_f²} is not inside ‖e‖ < ρ_b",
                         {{"b_floor", f.b_floor}, {"y_rho", c->y_rho}});
    return false;
  }
  if (!BarrierConstantsHold(p, c, failure)) return false;
  if (!(f.qd_max_rad_s == p.model.qd_max_rad_s)) {
    *failure = P0Failure("the filter's speed limits differ from the model's", json::object());
    return false;
  }
  return true;
}

void ValidateProblem(const CertifyProblem& p) {
  std::string why;
  if (!p.model.IsValid(&why)) throw std::invalid_argument(why);
  // The interval kinematics (and the MPFI re-check) enclose the DH chain; a calibrated arm's
  // chain (ur/calibration.h) is another function, which they do not enclose yet.
  if (p.model.is_calibrated()) {
    throw std::invalid_argument(
        "robot.calibration: the certificate's interval kinematics enclose the nominal DH chain "
        "only; certify the uncalibrated model (a calibrated arm is not covered by it)");
  }
  const auto& f = p.filter;
  auto bad = [](const std::string& field, const std::string& expected, double got) {
    throw std::invalid_argument(field + ": expected " + expected + ", got " + std::to_string(got));
  };
  if (!f.IsValid(&why)) throw std::invalid_argument(why);
  if (!(p.sigma_min_m > 0.0)) bad("certificate.sigma_min_m", "> 0", p.sigma_min_m);
  if (!(p.error_max_m > f.ball_radius_m)) {
    bad("certificate.error_max_m", "> ball_radius_m", p.error_max_m);
  }
  for (int i = 0; i < kNumJoints; ++i) {
    if (!(std::isfinite(p.q_min_rad[i]) && std::isfinite(p.q_max_rad[i]) &&
          p.q_min_rad[i] <= p.q_max_rad[i])) {
      bad("certificate.q_min_rad/q_max_rad[" + std::to_string(i) + "]", "finite q_min ≤ q_max",
          p.q_min_rad[i]);
    }
  }
  if (!p.reference.IsValid(&why)) throw std::invalid_argument(why);
}

lyapunov::JointLeaves JointLeavesOf(const BranchAndBoundResult& r) {
  lyapunov::JointLeaves l;
  for (const BoxLeaf& b : r.leaves) {
    l.path.push_back(b.path);
    l.status.push_back(lyapunov::ToChar(b.status));
    l.sigma_lower_m.push_back(b.status == LeafStatus::kExcluded ? b.data[1] : b.data[0]);
  }
  return l;
}

lyapunov::ErrorLeaves ErrorLeavesOf(const BranchAndBoundResult& r) {
  lyapunov::ErrorLeaves l;
  for (const BoxLeaf& b : r.leaves) {
    l.path.push_back(b.path);
    l.status.push_back(lyapunov::ToChar(b.status));
    l.kappa.push_back(b.data[0]);
    l.U_upper.push_back(b.data[1]);
    l.feasibility_upper.push_back(b.data[2]);
    l.decrease_upper.push_back(b.data[3]);
  }
  return l;
}

// The (P2), (P3) search over y ∈ [0, y_max] (single subtree, single thread, deterministic).
void RunErrorSearch(const ErrorObligationData& d, const CertifyOptions& o, Certificate* c) {
  BranchAndBoundOptions bo;
  bo.max_depth = o.y_max_depth;
  bo.max_boxes = o.y_max_leaves;
  bo.split_depth = 0;
  const Box root{Interval(0.0, c->y_max)};
  const BranchAndBoundResult r = BranchAndBound(
      root, {0}, [&d](const Box& b) { return EvaluateErrorLeaf(d, b[0]); }, bo);
  c->y_max_depth = o.y_max_depth;
  c->error_counts = r.counts;
  c->error_leaves = ErrorLeavesOf(r);
}

// The seeds of (P1): every state of the run, and with a margin m the points q ± m e_j around
// it. Outside the ball ‖e‖ < ρ_b the decrease needs the region; inside it, the ball's
// invariance does too (the filter is proved feasible there only).
std::vector<std::vector<double>> SeedsOf(const CertifyProblem& p, double margin) {
  std::vector<std::vector<double>> seeds;
  seeds.reserve(p.run.size() * (margin > 0.0 ? 1 + 2 * kNumJoints : 1));
  for (const RunState& x : p.run) {
    seeds.emplace_back(x.q.data(), x.q.data() + kNumJoints);
    if (!(margin > 0.0)) continue;
    for (int j = 0; j < kNumJoints; ++j) {
      for (const double side : {-1.0, 1.0}) {
        std::vector<double> q(x.q.data(), x.q.data() + kNumJoints);
        q[j] += side * margin;
        seeds.push_back(std::move(q));
      }
    }
  }
  return seeds;
}

// The (P1) search over the joint box.
void RunJointSearch(const CertifyProblem& p, const CertifyOptions& o, Certificate* c) {
  JointSplitPlan(p.model, &c->branched_joints, &c->fixed_joints);
  c->fixed_values_rad.assign(c->fixed_joints.size(), 0.0);
  const Box root = JointRootBox(p.q_min_rad, p.q_max_rad, c->fixed_joints);
  const double s = p.sigma_min_m;
  const ur::UrModel& model = p.model;
  BranchAndBoundOptions bo = o.joints;
  const bool barrier = p.filter.barrier;
  const double h_min = p.filter.barrier_h_min;
  // With the barrier the tree resolves the whole box (no seeds, no base depth): the region must
  // hold every q with h ≥ h_min, wherever the run goes.
  if (barrier) bo.base_depth = -1;
  if (!barrier) bo.seeds = SeedsOf(p, o.seed_margin_rad);
  const BranchAndBoundResult r = BranchAndBound(
      root, c->branched_joints,
      [&model, s, barrier, h_min](const Box& b) {
        return barrier ? EvaluateJointBoxBarrier(model, b, s, h_min)
                       : EvaluateJointBox(model, b, s);
      },
      bo);
  c->split_depth = std::min(o.joints.split_depth, o.joints.max_depth);
  c->max_depth = o.joints.max_depth;
  c->max_boxes = o.joints.max_boxes;
  c->base_depth = bo.base_depth;
  c->seed_margin_rad = barrier ? 0.0 : o.seed_margin_rad;
  c->seeds = r.seeds_in_root;
  c->joint_counts = r.counts;
  c->joint_leaves = JointLeavesOf(r);
  c->subtrees = r.subtrees;
  c->shard_index = o.joints.shard_index;
  c->shard_count = o.joints.shard_count;
}

}  // namespace

Certificate Certify(const CertifyProblem& p, const CertifyOptions& o) {
  std::string why;
  // Threads inherit the floating-point environment of this one (POSIX).
  if (!FloatingPointEnvironmentIsSound(&why)) throw std::runtime_error("certify: " + why);
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  ValidateProblem(p);
  const auto t0 = std::chrono::steady_clock::now();
  Certificate c;
  c.model = p.model;
  c.filter = p.filter;
  c.radius_m = p.filter.ball_radius_m;
  c.region.q_min_rad = p.q_min_rad;
  c.region.q_max_rad = p.q_max_rad;
  c.region.sigma_min_m = p.sigma_min_m;
  c.region.error_max_m = p.error_max_m;
  c.region.reference_type = std::string(controller::ToString(p.reference.type));
  c.region.reference = p.reference;
  c.git_revision = o.git_revision;
  ErrorObligationData d;
  CertificateFailure p0;
  const bool p0_ok = ComputeConstants(p, &c, &d, &p0);
  // A barrier at or below s² cannot be resolved (points with σ_min = s and h = h_min): no search.
  const bool barrier_void =
      p.filter.barrier && !(p.filter.barrier_h_min > Sqr(Interval(p.sigma_min_m)).hi);
  if (barrier_void) {
    JointSplitPlan(p.model, &c.branched_joints, &c.fixed_joints);
    c.fixed_values_rad.assign(c.fixed_joints.size(), 0.0);
  } else {
    RunJointSearch(p, o, &c);
  }
  if (p0_ok) RunErrorSearch(d, o, &c);
  c.first_failure = p0;
  BuildRegionIndex(&c);
  if (!p.run.empty()) {
    c.runs.push_back(RunCoverageOf(c, p.run_controller, p.run));
    c.rate = CertifiedRateOf(c, c.runs.front(), p.run);
  }
  c.assumptions = lyapunov::AssumptionsOf(p.model, p.filter,
                                          p.reference.type != controller::TrajectoryType::kEllipse);
  c.volume.samples = o.volume_samples;
  c.volume.seed = o.volume_seed;
  ConcludeCertificate(&c);
  c.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace lyapac::certify
