#include "verify/constants.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <random>
#include <stdexcept>
#include <vector>

#include "controller/registry.h"
#include "controller/simulation.h"
#include "ur/kinematics.h"

namespace lyapac::verify {

std::string_view ToString(CriticBoundMethod v) {
  return common::NameOf<CriticBoundMethod>(kCriticBoundMethodNames, v);
}

CriticBoundMethod CriticBoundMethodFromString(std::string_view name) {
  return common::ValueOf<CriticBoundMethod>(kCriticBoundMethodNames, name, "critic_bound_method");
}

bool ConstantsOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (jacobian_samples < 1) {
    return fail("jacobian_samples: expected >= 1, got " + std::to_string(jacobian_samples));
  }
  if (refine_starts < 0)
    return fail("refine_starts: expected >= 0, got " + std::to_string(refine_starts));
  if (refine_max_evaluations < 1) return fail("refine_max_evaluations: expected >= 1");
  if (!std::isfinite(gamma) || gamma < 0.0) return fail("gamma: expected a finite value >= 0");
  if (gamma == 0.0 && !(gamma_factor > 1.0 && std::isfinite(gamma_factor))) {
    return fail("gamma_factor: expected a finite value > 1, got " + std::to_string(gamma_factor));
  }
  if (critic_bound_method == CriticBoundMethod::kGiven &&
      !(phi_cM >= 0.0 && eps_cM >= 0.0 && std::isfinite(phi_cM) && std::isfinite(eps_cM))) {
    return fail("phi_cM/eps_cM: expected finite values >= 0 with critic_bound_method 'given'");
  }
  return true;
}

namespace {

template <typename M>
double SpectralNorm(const M& A) {
  const Eigen::MatrixXd dense = A;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(dense);
  return svd.singularValues().size() ? svd.singularValues()(0) : 0.0;
}

struct JacobianNormProblem {
  const ur::UrModel* model;
  ur::Ur10Data* data;
  int evaluations = 0;
};

double JacobianNorm(const ur::UrModel& model, const Vector6d& q, ur::Ur10Data* data) {
  ur::ComputeKinematics(model, q, data);
  return lyapunov::SpectralNorm36(data->J_position);
}

double NloptJacobianNorm(unsigned n, const double* x, double* /*grad*/, void* p) {
  auto* prob = static_cast<JacobianNormProblem*>(p);
  ++prob->evaluations;
  Vector6d q;
  for (unsigned i = 0; i < n; ++i) q[i] = x[i];
  return JacobianNorm(*prob->model, q, prob->data);
}

// Minimum-norm least-squares fit of an output layer to the targets at the run's errors;
// phi_cM = ||W_co||_2 of the fit, eps_cM = max_k of its residual norm.
void FitCriticLeastSquares(const controller::Network& critic, const std::vector<Vector3d>& es,
                           const std::vector<Vector6d>& targets, const std::string& controller,
                           lyapunov::DesignConstants* c) {
  const int h = critic.hidden();
  const int K = static_cast<int>(es.size());
  Eigen::MatrixXd S(K, h), L(K, kNumJoints);
  controller::NetworkEval ev;
  for (int k = 0; k < K; ++k) {
    controller::Evaluate(critic, es[k], &ev);
    S.row(k) = ev.s.transpose();
    L.row(k) = targets[k].transpose();
  }
  // Minimum-norm least squares on the numerically significant subspace: along a run σ(k) spans
  // few directions (the columns of S are nearly collinear), and without a rank threshold the
  // fit returns weights of norm ~1e7 that only cancel each other. Pivots below 1e-6 of the
  // largest are treated as zero.
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
  cod.setThreshold(1e-6);
  cod.compute(S);
  const Eigen::MatrixXd W = cod.solve(L);  // h × m
  double eps = 0.0;
  for (int k = 0; k < K; ++k) eps = std::max(eps, (S.row(k) * W - L.row(k)).norm());
  c->phi_cM = SpectralNorm(W);
  c->eps_cM = eps;
  c->critic_bound_note =
      "W_co fitted by least squares to the co-state targets lambda(k) = -J^T Q e(k) + "
      "lambda_hat(k+1) (eq. 13) along a " +
      std::to_string(K) + "-step closed-loop run (rank " + std::to_string(cod.rank()) + " of " +
      std::to_string(h) + " kept at relative threshold 1e-6) of the scenario's '" + controller +
      "' controller, with the run's final "
      "critic input "
      "layer; phi_cM = ||W_co||_2 of the fit, eps_cM = max_k of the fit residual norm. The "
      "targets are those of the critic being trained, not the optimal co-state (no ground-truth "
      "solver on this branch).";
}

// Least-squares fit of the critic output layer to the co-state targets along a closed-loop run.
void FitCriticBounds(const controller::RunSpec& s, const ConstantsOptions& o,
                     lyapunov::DesignConstants* c) {
  controller::RunSpec run = s;
  if (o.fit_duration_s > 0.0) run.duration_s = o.fit_duration_s;
  auto base = MakeLearningController(run, o.controller, "controller");
  controller::KinematicController* ac = base.get();
  const auto ref = controller::MakeTrajectory(run.reference);
  const int steps = controller::NumSteps(run.duration_s, run.common.sample_time_s);
  const double T = run.common.sample_time_s;
  std::vector<Vector3d> es;
  std::vector<Vector6d> targets;
  es.reserve(steps);
  targets.reserve(steps);
  Vector6d q = run.q0;
  controller::StepOutput out;
  double max_ec = 0.0, max_Wo = SpectralNorm(ac->critic_network()->W_out);
  for (int k = 0; k < steps; ++k) {
    const Vector3d xd = ref->Position(k * T), xd1 = ref->Position((k + 1) * T);
    if (ac->Step(k, q, xd, xd1, &out) != controller::StepStatus::kOk) break;
    es.push_back(out.e);
    max_ec = std::max(max_ec, out.e_c.norm());
    max_Wo = std::max(max_Wo, SpectralNorm(ac->critic_network()->W_out));
    // λ(k) = λ̂(k) − e_c(k) (eq. 15) = −JᵀQe(k) + λ̂(k+1) (eq. 13).
    targets.push_back(out.lambda_hat - out.e_c);
    q += T * out.u;
  }
  if (o.critic_bound_method == CriticBoundMethod::kTrainedWeights) {
    c->phi_cM = max_Wo;
    c->eps_cM = max_ec;
    c->critic_bound_note =
        "trained critic taken as the ideal one along a " + std::to_string(es.size()) +
        "-step closed-loop run of the scenario's '" + o.controller +
        "' controller: phi_cM = max_k ||W_co(k)||_2, "
        "eps_cM = max_k ||e_c(k)|| (eps_c = -e_c for these weights, eq. 13 and 15)";
    return;
  }
  FitCriticLeastSquares(*ac->critic_network(), es, targets, o.controller, c);
}

// ‖J(q)‖₂ at uniform draws of the joint box, largest first.
std::vector<std::pair<double, Vector6d>> SampleJacobianNorms(const ur::UrModel& model,
                                                             const ConstantsOptions& o,
                                                             ur::Ur10Data* data) {
  std::mt19937_64 rng(o.seed);
  std::vector<std::pair<double, Vector6d>> draws;
  draws.reserve(o.jacobian_samples);
  for (int i = 0; i < o.jacobian_samples; ++i) {
    Vector6d q;
    for (int j = 0; j < kNumJoints; ++j) {
      q[j] = std::uniform_real_distribution<double>(model.q_min_rad[j], model.q_max_rad[j])(rng);
    }
    draws.emplace_back(JacobianNorm(model, q, data), q);
  }
  std::sort(draws.begin(), draws.end(),
            [](const auto& a, const auto& b) { return a.first > b.first; });
  return draws;
}

// Local NLopt refinement from the best draws; λ_J re-evaluated at the reported maximiser.
void RefineLambdaJ(const ur::UrModel& model, const ConstantsOptions& o,
                   const std::vector<std::pair<double, Vector6d>>& draws, ur::Ur10Data* data,
                   lyapunov::DesignConstants* c) {
  JacobianNormProblem prob{&model, data};
  const int starts = std::min<int>(o.refine_starts, static_cast<int>(draws.size()));
  for (int i = 0; i < starts; ++i) {
    nlopt::opt opt(nlopt::LN_BOBYQA, kNumJoints);
    std::vector<double> lb(model.q_min_rad.data(), model.q_min_rad.data() + kNumJoints);
    std::vector<double> ub(model.q_max_rad.data(), model.q_max_rad.data() + kNumJoints);
    opt.set_lower_bounds(lb);
    opt.set_upper_bounds(ub);
    opt.set_max_objective(NloptJacobianNorm, &prob);
    opt.set_maxeval(o.refine_max_evaluations);
    opt.set_xtol_rel(1e-10);
    std::vector<double> x(draws[i].second.data(), draws[i].second.data() + kNumJoints);
    double f = 0.0;
    try {
      opt.optimize(x, f);
    } catch (const std::exception&) {
      // NLopt throws on roundoff-limited termination; x, f hold the best point found.
    }
    if (f > c->lambda_J) {
      c->lambda_J = f;
      for (int j = 0; j < kNumJoints; ++j) c->lambda_J_argmax[j] = x[j];
    }
  }
  c->lambda_J_evaluations = o.jacobian_samples + prob.evaluations;
  // Re-evaluate at the reported maximiser so the number and the point agree exactly.
  c->lambda_J = JacobianNorm(model, c->lambda_J_argmax, data);
}

}  // namespace

std::unique_ptr<controller::KinematicController> MakeLearningController(
    const controller::RunSpec& run, const std::string& name, const std::string& field) {
  auto ctl = controller::MakeController(run, name);
  if (!ctl->learns()) {
    throw std::invalid_argument(field +
                                ": expected a controller that learns (actor and critic "
                                "networks), got '" +
                                name + "'");
  }
  return ctl;
}

lyapunov::DesignConstants ComputeDesignConstants(const controller::RunSpec& s,
                                                 const ConstantsOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  // The critic's Ξ and h, from the controller itself (built for one step: no feed-forward
  // precomputation).
  controller::RunSpec one_step = s;
  one_step.duration_s = s.common.sample_time_s;
  const auto ctl = MakeLearningController(one_step, o.controller, "controller");
  lyapunov::DesignConstants c;
  c.sample_time_s = s.common.sample_time_s;
  c.xi = ctl->critic_law()->xi;
  c.hidden_units = ctl->critic_network()->hidden();

  // λ_J: uniform sampling of the joint box, then local refinement of the best draws.
  ur::Ur10Data data(s.model);
  const std::vector<std::pair<double, Vector6d>> draws = SampleJacobianNorms(s.model, o, &data);
  c.lambda_J_sampled = draws.front().first;
  c.lambda_J = draws.front().first;
  c.lambda_J_argmax = draws.front().second;
  RefineLambdaJ(s.model, o, draws, &data, &c);

  c.norm_Q = SpectralNorm(s.common.Q);
  c.norm_R = SpectralNorm(s.common.R);
  const Matrix6d R_inv = s.common.R.inverse();
  c.norm_R_inv = SpectralNorm(R_inv);
  c.K_J = c.sample_time_s * c.sample_time_s * c.lambda_J * c.norm_R_inv;
  // Sigmoid ∈ (0, 1) and tanh ∈ (−1, 1) per unit: sup ‖σ‖ = √h (approached, not attained).
  c.sigma_M = std::sqrt(static_cast<double>(c.hidden_units));
  c.rho_M = c.sigma_M;

  c.critic_bound_method = std::string(ToString(o.critic_bound_method));
  if (o.critic_bound_method == CriticBoundMethod::kGiven) {
    c.phi_cM = o.phi_cM;
    c.eps_cM = o.eps_cM;
    c.critic_bound_note = "phi_cM and eps_cM given on the command line";
  } else {
    FitCriticBounds(s, o, &c);  // kFitAlongRun and kTrainedWeights
  }
  c.gamma_min = lyapunov::GammaMin(c.norm_Q, c.K_J, c.lambda_J);
  c.gamma = o.gamma > 0.0 ? o.gamma : o.gamma_factor * c.gamma_min;
  lyapunov::ComputeUubRadii(&c);
  return c;
}

}  // namespace lyapac::verify
