#include "verify/train.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>
#include <random>
#include <span>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "controller/certified.h"
#include "controller/linalg.h"
#include "controller/registry.h"
#include "solvers/ground_truth.h"
#include "solvers/riccati_solver.h"
#include "solvers/task_map.h"
#include "ur/kinematics.h"
#include "verify/optimality_gap.h"

namespace lyapac::verify {

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// One label: the state (step k, joints q) and the target u*(k) of the file comment.
struct Label {
  int k = 0;
  Vector6d q = Vector6d::Zero();
  Vector6d target = Vector6d::Zero();
};

// What the labels are computed against: the ground-truth problem over the optimum's horizon, the
// prior (ac-certified-prior's PriorCommand) and the feed-forward rule of the run.
struct LabelContext {
  controller::RunSpec run;
  std::unique_ptr<solvers::TrackingProblem> problem;
  std::unique_ptr<controller::KinematicController> prior_owner;
  const controller::CertifiedController* prior = nullptr;
};

// u*(k) = u_d,gap(k) − T R⁻¹ λ(k+1) (eq. 12 with the optimum's co-state), costate[i] = λ(i+1).
void AddLabels(const LabelContext& c, int k0, const solvers::Trajectory& x,
               const std::vector<Vector6d>& costate, int count, std::vector<Label>* out) {
  const int n = std::min<int>(count, static_cast<int>(costate.size()));
  for (int i = 0; i < n; ++i) {
    out->push_back({k0 + i, x.q[i], CostateTarget(c.problem->spec(), costate, k0, i)});
  }
}

bool InsideLimits(const ur::UrModel& m, const Vector6d& q) {
  return (q.array() > m.q_min_rad.array()).all() && (q.array() < m.q_max_rad.array()).all();
}

// The feed-forward the controller computes at (k, q): the run's rule on its own state.
Vector6d ControllerFeedForward(const LabelContext& c, int k, const ur::Ur10Data& kin,
                               const Vector3d& G) {
  switch (c.run.feedforward) {
    case controller::FeedForwardRule::kZero:
      return Vector6d::Zero();
    case controller::FeedForwardRule::kReferenceJoint:
      return c.problem->spec().u_d[k];  // (q_r(k+1) − q_r(k))/T: the same sequence
    case controller::FeedForwardRule::kJacobianPinv:
    case controller::FeedForwardRule::kPreviousJacobian:
      break;
  }
  Matrix63d J_pinv;
  controller::JacobianPseudoInverse(kin.J_position, c.run.common.pinv_rel_tol, &J_pinv);
  return J_pinv * G / c.run.common.sample_time_s;
}

// The perturbed states' re-solves (in draw order; parallel, each independent).
struct Perturbed {
  int k = 0;
  Vector6d q = Vector6d::Zero();
  bool converged = false;
  solvers::Summary summary;
};

// One perturbed state's re-solve over min(label_steps, N − k) steps from the optimum's controls.
void SolveOne(const LabelContext& c, const solvers::TrackingProblemSpec& full,
              const solvers::Trajectory& optimum, int label_steps, int N,
              const solvers::RiccatiSolver& solver, Perturbed* p) {
  const int n = std::min(label_steps, N - p->k);
  solvers::TrackingProblemSpec spec = full;
  spec.q0 = p->q;
  spec.x_d.assign(full.x_d.begin() + p->k, full.x_d.begin() + p->k + n + 1);
  spec.u_d.assign(full.u_d.begin() + p->k, full.u_d.begin() + p->k + n);
  const solvers::TrackingProblem problem(std::make_shared<solvers::Ur10TaskMap>(c.run.model),
                                         std::move(spec));
  const std::vector<Vector6d> u(optimum.u.begin() + p->k, optimum.u.begin() + p->k + n);
  const solvers::Trajectory guess = problem.Rollout(u);
  p->summary = solver.Solve(problem, &guess);
  p->converged = p->summary.converged();
}

void SolvePerturbed(const LabelContext& c, const solvers::Trajectory& optimum, int label_steps,
                    std::vector<Perturbed>* items, int threads) {
  const solvers::TrackingProblemSpec& full = c.problem->spec();
  const int N = c.problem->horizon();
  const solvers::RiccatiSolver solver{solvers::RiccatiSolver::Options{}};
  std::atomic<size_t> next{0};
  // An exception in a worker (a bad problem, bad_alloc) is kept, the first by index, and
  // rethrown after the join: a std::thread that throws would terminate the process.
  std::vector<std::exception_ptr> errors(items->size());
  auto worker = [&] {
    for (size_t i = next++; i < items->size(); i = next++) {
      try {
        SolveOne(c, full, optimum, label_steps, N, solver, &(*items)[i]);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

// The rows g φ and u* − prior of the labels with g > 0 into X, Y.
int BuildRows(const LabelContext& c, const controller::TrainedCorrection& gate,
              std::span<const Label> labels, std::vector<controller::CorrectionFeatureVector>* X,
              std::vector<Vector6d>* Y) {
  const controller::RunSpec& r = c.run;
  ur::Ur10Data kin(r.model);
  const std::vector<Vector3d>& x_d = c.problem->spec().x_d;
  int added = 0;
  for (const Label& l : labels) {
    ur::ComputeKinematics(r.model, l.q, &kin);
    const Vector3d e = x_d[l.k] - kin.p_BE;
    const double g = controller::CorrectionGate(gate, e.norm());
    if (g == 0.0) continue;
    const Vector3d G = x_d[l.k + 1] - x_d[l.k];
    const Vector6d u_d = ControllerFeedForward(c, l.k, kin, G);
    controller::CorrectionFeatureVector phi;
    controller::CorrectionFeatures(gate, e, l.q, l.k * r.common.sample_time_s, &phi);
    X->push_back(g * phi);
    Y->push_back(l.target - c.prior->PriorCommand(kin, e, u_d));
    ++added;
  }
  return added;
}

// Ridge least squares of the file comment; returns RMS target and residual.
std::pair<double, double> Fit(const std::vector<controller::CorrectionFeatureVector>& X,
                              const std::vector<Vector6d>& Y, double ridge,
                              controller::CorrectionWeights* A) {
  constexpr int F = controller::kCorrectionFeatures;
  const double n = static_cast<double>(X.size());
  controller::CorrectionFeatureVector scale = controller::CorrectionFeatureVector::Zero();
  for (const auto& x : X) scale = scale.cwiseMax(x.cwiseAbs());
  scale = scale.cwiseMax(1e-12);
  Eigen::Matrix<double, F, F> H = Eigen::Matrix<double, F, F>::Zero();
  Eigen::Matrix<double, F, 6> b = Eigen::Matrix<double, F, 6>::Zero();
  for (size_t i = 0; i < X.size(); ++i) {
    const controller::CorrectionFeatureVector xs = X[i].cwiseQuotient(scale);
    H.selfadjointView<Eigen::Lower>().rankUpdate(xs);
    b.noalias() += xs * Y[i].transpose();
  }
  H = H.selfadjointView<Eigen::Lower>();
  H.diagonal().array() += ridge * n;
  const Eigen::LDLT<Eigen::Matrix<double, F, F>> ldlt(H);
  if (ldlt.info() != Eigen::Success)
    throw std::runtime_error("train: the fit's normal equations failed");
  const Eigen::Matrix<double, F, 6> W = ldlt.solve(b);
  *A = (W.array().colwise() / scale.array()).matrix().transpose();
  double target = 0.0, residual = 0.0;
  for (size_t i = 0; i < X.size(); ++i) {
    target += Y[i].squaredNorm();
    residual += (Y[i] - *A * X[i]).squaredNorm();
  }
  return {std::sqrt(target / n), std::sqrt(residual / n)};
}

void Say(const TrainProgress& p, const std::string& s) {
  if (p) p(s);
}

}  // namespace

Vector6d CostateTarget(const solvers::TrackingProblemSpec& problem,
                       const std::vector<Vector6d>& costate, int k0, int i) {
  // R is SPD (TrackingProblem validated it): solve rather than invert.
  return problem.u_d[k0 + i] - problem.sample_time_s * problem.R.llt().solve(costate[i]);
}

bool TrainOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!positive(horizon_s)) return fail("horizon_s: expected a finite value > 0");
  if (!(positive(data_end_s) && data_end_s <= horizon_s)) {
    return fail("data_end_s: expected 0 < value <= horizon_s");
  }
  if (!positive(label_horizon_s)) return fail("label_horizon_s: expected a finite value > 0");
  if (!(std::isfinite(perturbation_rad) && perturbation_rad >= 0.0)) {
    return fail("perturbation_rad: expected a finite value >= 0");
  }
  if (perturbation_every_steps < 1) return fail("perturbation_every_steps: expected >= 1");
  if (perturbations_per_state < 0) return fail("perturbations_per_state: expected >= 0");
  if (label_steps < 1) return fail("label_steps: expected >= 1");
  // ridge > 0: with a line or csv reference the phase features are constant (duplicate columns),
  // and only the ridge keeps the normal equations regular.
  if (!(std::isfinite(ridge) && ridge > 0.0)) return fail("ridge: expected a finite value > 0");
  if (!(std::isfinite(gate_low_m) && std::isfinite(gate_high_m) && gate_low_m >= 0.0 &&
        gate_high_m > gate_low_m)) {
    return fail("gate_m: expected 0 <= low < high");
  }
  if (threads < 0) return fail("threads: expected >= 0");
  return multi_start.IsValid(why);
}

controller::RunSpec WithoutTrainedWeights(const controller::RunSpec& run) {
  controller::RunSpec out = run;
  auto& o = out.options.Mutable<controller::CertifiedOptions>();
  o.weights.clear();
  o.correction.reset();
  return out;
}

bool HasTrainedWeights(const controller::RunSpec& run) {
  return run.options.Get<controller::CertifiedOptions>().correction != nullptr;
}

namespace {

// 1. The best-known optimum of the run (no weights loaded: it cannot depend on them).
GapResult BestKnownOptimum(const controller::RunSpec& run, const TrainOptions& options, int threads,
                           const TrainProgress& progress, TrainResult* out) {
  const auto t0 = Clock::now();
  GapOptions gap;
  gap.horizon_s = options.horizon_s;
  gap.controllers = {"ac-certified-prior"};
  gap.cross_check_ipopt = false;
  gap.multi_start = options.multi_start;
  gap.multi_start.threads = threads;
  gap.seed = out->seed;
  Say(progress, "train: the best-known optimum over " + std::to_string(options.horizon_s) +
                    " s (multi-start, Riccati) ...");
  GapResult opt = ComputeOptimalityGap(run, gap);
  if (!opt.optimum_converged()) {
    throw std::runtime_error("train: the ground truth did not converge (" +
                             opt.optimum.BriefReport() + ")");
  }
  out->optimum_time_s = Since(t0);
  out->optimum_start = opt.initial_guess;
  out->optimum_local_optima =
      opt.multi_start ? static_cast<int>(opt.multi_start->optima.size()) : 1;
  std::ostringstream m;
  m.precision(10);
  m << "train: optimum " << opt.optimum.cost << " from " << opt.initial_guess << " ("
    << out->optimum_local_optima << " local optima, " << out->optimum_time_s << " s)";
  Say(progress, m.str());
  return opt;
}

// 2. The labels' context: the gap's problem rebuilt (checked against the optimum's cost) and the
// prior.
void BuildContext(const controller::RunSpec& run, const GapResult& opt, LabelContext* c) {
  c->run = run;
  const int N = opt.horizon_steps;
  const double T = run.common.sample_time_s;
  c->run.duration_s = N * T;
  const auto reference = controller::MakeTrajectory(c->run.reference);
  c->problem = std::make_unique<solvers::TrackingProblem>(
      std::make_shared<solvers::Ur10TaskMap>(c->run.model),
      solvers::MakeGroundTruthSpec(solvers::MakeGroundTruthSetup(c->run, N), *reference));
  const double recost = c->problem->Cost(opt.optimum.solution);
  if (!(std::abs(recost - opt.optimum.cost) <= 1e-9 * std::abs(opt.optimum.cost))) {
    throw std::runtime_error(
        "train: the rebuilt ground-truth problem does not reproduce the gap's");
  }
  c->prior_owner = controller::MakeController(c->run, "ac-certified-prior");
  c->prior = dynamic_cast<const controller::CertifiedController*>(c->prior_owner.get());
}

// The perturbed states in draw order (one draw per perturbed joint, whether or not the state is
// kept, so that the sequence depends only on the seed).
std::vector<Perturbed> DrawPerturbed(const TrainOptions& options, const ur::UrModel& model,
                                     const solvers::Trajectory& x_opt, int k_end,
                                     TrainResult* out) {
  std::mt19937_64 rng(out->seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Perturbed> items;
  for (int k = 0; k <= k_end; k += options.perturbation_every_steps) {
    for (int j = 0; j < options.perturbations_per_state; ++j) {
      Perturbed p;
      p.k = k;
      p.q = x_opt.q[k];
      for (int a = 0; a < 5; ++a) p.q[a] += options.perturbation_rad * normal(rng);
      if (!InsideLimits(model, p.q)) {
        ++out->starts_outside_limits;
        continue;
      }
      items.push_back(std::move(p));
    }
  }
  return items;
}

// 3. The fit of the labels (optimum's first, then the re-solves').
void FitCorrection(const LabelContext& c, const TrainOptions& options,
                   const std::vector<Label>& labels, size_t optimum_labels, TrainResult* out) {
  const auto t0 = Clock::now();
  controller::TrainedCorrection& corr = out->correction;
  const controller::TrajectoryOptions& ref = c.run.reference;
  corr.gate_low_m = options.gate_low_m;
  corr.gate_high_m = options.gate_high_m;
  const bool phased = ref.type == controller::TrajectoryType::kEllipse ||
                      ref.type == controller::TrajectoryType::kCircle;
  corr.phase_rate_rad_s = phased ? ref.angular_speed_rad_s : 0.0;
  corr.phase_offset_rad = phased ? ref.phase_rad : 0.0;
  std::vector<controller::CorrectionFeatureVector> X;
  std::vector<Vector6d> Y;
  const std::span<const Label> all(labels);
  out->samples_optimum = BuildRows(c, corr, all.first(optimum_labels), &X, &Y);
  out->samples_perturbed = BuildRows(c, corr, all.subspan(optimum_labels), &X, &Y);
  if (X.size() < static_cast<size_t>(controller::kCorrectionFeatures)) {
    throw std::runtime_error("train: " + std::to_string(X.size()) +
                             " labelled states with the gate open (need at least " +
                             std::to_string(controller::kCorrectionFeatures) +
                             "): the optimum stays within gate_m[0] of the reference");
  }
  std::tie(out->rms_target_rad_s, out->rms_residual_rad_s) = Fit(X, Y, options.ridge, &corr.A);
  out->fit_time_s = Since(t0);
}

}  // namespace

TrainResult TrainCorrection(const controller::RunSpec& given, const TrainOptions& options,
                            const TrainProgress& progress) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  if (given.feedforward == controller::FeedForwardRule::kPreviousJacobian) {
    throw std::invalid_argument(
        "feedforward: train supports jacobian_pinv, reference_joint and zero, got "
        "previous_jacobian (its u_d depends on the previous state)");
  }
  TrainResult out;
  out.seed = options.seed.value_or(given.seed);
  const controller::RunSpec run = WithoutTrainedWeights(given);
  const double T = run.common.sample_time_s;
  const int threads = options.threads > 0
                          ? options.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const GapResult opt = BestKnownOptimum(run, options, threads, progress, &out);
  LabelContext c;
  BuildContext(run, opt, &c);
  const solvers::Trajectory& x_opt = opt.optimum.solution;
  std::vector<Label> labels;
  const int N = opt.horizon_steps;
  const int k_end = std::min(N - 1, static_cast<int>(std::floor(options.data_end_s / T + 1e-9)));
  AddLabels(c, 0, x_opt, opt.optimum.costate, k_end + 1, &labels);
  const size_t optimum_labels = labels.size();

  const auto t0 = Clock::now();
  std::vector<Perturbed> items = DrawPerturbed(options, run.model, x_opt, k_end, &out);
  const int label_horizon = std::max(1, static_cast<int>(std::lround(options.label_horizon_s / T)));
  Say(progress, "train: re-solving " + std::to_string(items.size()) + " perturbed states over " +
                    std::to_string(label_horizon) + " steps on " + std::to_string(threads) +
                    " threads ...");
  SolvePerturbed(c, x_opt, label_horizon, &items, threads);
  for (const Perturbed& p : items) {
    ++out.solves;
    if (!p.converged) {
      ++out.solves_failed;
      continue;
    }
    AddLabels(c, p.k, p.summary.solution, p.summary.costate, options.label_steps, &labels);
  }
  out.labels_time_s = Since(t0);

  FitCorrection(c, options, labels, optimum_labels, &out);
  controller::CorrectionProvenance& pv = out.correction.provenance;
  pv.model = std::string(ur::ToString(run.model.type));
  pv.sample_time_s = T;
  pv.seed = out.seed;
  pv.optimum_cost = opt.optimum.cost;
  pv.optimum_horizon_s = opt.horizon_s;
  const auto& prior = run.options.Get<controller::CertifiedOptions>();
  pv.prior_feedback_gain_1_s = prior.feedback_gain_1_s;
  pv.prior_nullspace_sigma_gain = prior.nullspace_sigma_gain;
  pv.prior_speed_fraction = prior.prior_speed_fraction;
  pv.Q = run.common.Q;
  pv.R = run.common.R;
  pv.feedforward = std::string(controller::ToString(run.feedforward));
  pv.reference = controller::TrainingReference(run.reference);
  if (!out.correction.IsValid(&why))
    throw std::runtime_error("train: the fit is not finite: " + why);
  return out;
}

}  // namespace lyapac::verify
