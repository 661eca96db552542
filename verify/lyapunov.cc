#include "verify/lyapunov.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "controller/registry.h"
#include "solvers/ground_truth.h"
#include "solvers/task_map.h"
#include "ur/kinematics.h"
#include "verify/constants.h"
#include "verify/multi_start.h"

namespace lyapac::verify {

std::string_view ToString(EvalFailure f) {
  switch (f) {
    case EvalFailure::kNone:
      return "none";
    case EvalFailure::kHiddenSize:
      return "hidden_size";
    case EvalFailure::kControllerStep:
      return "controller_step";
    case EvalFailure::kUnreachable:
      return "unreachable_ik";
    case EvalFailure::kSolverJk:
      return "solver_J_k";
    case EvalFailure::kSolverJk1:
      return "solver_J_k1";
    case EvalFailure::kInvalidProblem:
      return "invalid_problem";
    case EvalFailure::kNonFinite:
      return "non_finite";
  }
  return "unknown";
}

std::string_view Describe(EvalFailure f) {
  switch (f) {
    case EvalFailure::kNone:
      return "evaluated";
    case EvalFailure::kHiddenSize:
      return "the state's networks do not have the scenario's hidden size";
    case EvalFailure::kControllerStep:
      return "a controller step failed (non-finite state or command)";
    case EvalFailure::kUnreachable:
      return "x_d(k) or a later reference sample is not reachable by IK from q(k) (no "
             "feed-forward path for the ground truth)";
    case EvalFailure::kSolverJk:
      return "the ground-truth solver (Riccati) did not converge on J(k)";
    case EvalFailure::kSolverJk1:
      return "the ground-truth solver (Riccati) did not converge on J(k+1)";
    case EvalFailure::kInvalidProblem:
      return "the ground-truth tracking problem at the state was rejected";
    case EvalFailure::kNonFinite:
      return "Delta L_c or the bound is not finite";
  }
  return "unknown";
}

bool LyapunovOptions::IsValid(std::string* why) const {
  if ((cost_to_go == lyapunov::CostToGo::kRollout ||
       cost_to_go == lyapunov::CostToGo::kGroundTruth) &&
      horizon_steps < 1) {
    if (why) *why = "horizon_steps: expected >= 1, got " + std::to_string(horizon_steps);
    return false;
  }
  if (cost_to_go == lyapunov::CostToGo::kGroundTruth && !(ground_truth_tol > 0.0)) {
    if (why) *why = "ground_truth_tol: expected > 0, got " + std::to_string(ground_truth_tol);
    return false;
  }
  if (ground_truth_starts < 1 || ground_truth_starts > 3) {
    if (why) {
      *why = "ground_truth_starts: expected 1, 2 or 3, got " + std::to_string(ground_truth_starts);
    }
    return false;
  }
  if (!(ground_truth_spot_check_fraction >= 0.0 && ground_truth_spot_check_fraction <= 1.0)) {
    if (why) {
      *why = "ground_truth_spot_check_fraction: expected in [0, 1], got " +
             std::to_string(ground_truth_spot_check_fraction);
    }
    return false;
  }
  return true;
}

namespace {
nlohmann::json MatrixJson(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    std::vector<double> r(A.cols());
    for (Eigen::Index j = 0; j < A.cols(); ++j) r[j] = A(i, j);
    rows.push_back(r);
  }
  return rows;
}

Eigen::MatrixXd MatrixFromJson(const nlohmann::json& j, const std::string& field) {
  if (!j.is_array() || j.empty() || !j[0].is_array()) {
    throw std::invalid_argument(field + ": expected a non-empty list of rows");
  }
  Eigen::MatrixXd A(j.size(), j[0].size());
  for (size_t i = 0; i < j.size(); ++i) {
    if (j[i].size() != j[0].size()) throw std::invalid_argument(field + ": ragged rows");
    for (size_t k = 0; k < j[i].size(); ++k) A(i, k) = j[i][k].get<double>();
  }
  return A;
}

nlohmann::json NetworkJson(const controller::Network& n) {
  return {{"activation", std::string(controller::ToString(n.activation))},
          {"W_in", MatrixJson(n.W_in)},
          {"W_out", MatrixJson(n.W_out)}};
}

controller::Network NetworkFromJson(const nlohmann::json& j, const std::string& field) {
  if (!j.contains("W_in") || !j.contains("W_out")) {
    throw std::invalid_argument(field + ": expected W_in and W_out");
  }
  controller::Network n;
  n.activation = controller::ActivationFromString(j.value("activation", std::string("sigmoid")));
  const Eigen::MatrixXd Wi = MatrixFromJson(j["W_in"], field + ".W_in");
  const Eigen::MatrixXd Wo = MatrixFromJson(j["W_out"], field + ".W_out");
  if (Wi.rows() != kTaskDim || Wo.cols() != kNumJoints || Wi.cols() != Wo.rows() ||
      Wi.cols() > kMaxHidden) {
    throw std::invalid_argument(field + ": expected W_in 3×h and W_out h×6, got " +
                                std::to_string(Wi.rows()) + "×" + std::to_string(Wi.cols()) +
                                " and " + std::to_string(Wo.rows()) + "×" +
                                std::to_string(Wo.cols()));
  }
  n.W_in = Wi;
  n.W_out = Wo;
  return n;
}

/// x_d(t) = xd0 + x_ref(t0 + t) − x_ref(t0): the scenario's curve moved through the state's
/// x_d(k), time 0 at sample k (the x_d(k+i) of the exact step, sampled at t = iT).
class ShiftedReference final : public controller::Trajectory {
 public:
  ShiftedReference(const controller::Trajectory& reference, double t0, const Vector3d& xd0)
      : reference_(reference), t0_(t0), xd0_(xd0), ref0_(reference.Position(t0)) {}
  // Grouped so that rounding does not depend on t0's offset; the exact step and the ground truth
  // both use it, so G(i) and u_d = J⁺G/T (which divides G's rounding by T) agree bit for bit.
  Vector3d Position(double t) const override {
    return xd0_ + (reference_.Position(t0_ + t) - ref0_);
  }

 private:
  const controller::Trajectory& reference_;
  double t0_;
  Vector3d xd0_, ref0_;
};

std::vector<double> Vec(const Eigen::Ref<const Eigen::VectorXd>& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}
}  // namespace

nlohmann::json ToJson(const VerifyState& s) {
  return {{"q_rad", Vec(s.q)},
          {"e_m", Vec(s.e)},
          {"t_ref_s", s.t_ref_s},
          {"actor", NetworkJson(s.actor)},
          {"critic", NetworkJson(s.critic)}};
}

VerifyState VerifyStateFromJson(const nlohmann::json& j) {
  for (const char* k : {"q_rad", "e_m", "t_ref_s", "actor", "critic"}) {
    if (!j.contains(k)) throw std::invalid_argument(std::string("state.") + k + ": missing");
  }
  VerifyState s;
  const auto q = j["q_rad"].get<std::vector<double>>();
  const auto e = j["e_m"].get<std::vector<double>>();
  if (q.size() != 6)
    throw std::invalid_argument("state.q_rad: expected 6 values, got " + std::to_string(q.size()));
  if (e.size() != 3)
    throw std::invalid_argument("state.e_m: expected 3 values, got " + std::to_string(e.size()));
  for (int i = 0; i < 6; ++i) s.q[i] = q[i];
  for (int i = 0; i < 3; ++i) s.e[i] = e[i];
  s.t_ref_s = j["t_ref_s"].get<double>();
  s.actor = NetworkFromJson(j["actor"], "state.actor");
  s.critic = NetworkFromJson(j["critic"], "state.critic");
  return s;
}

namespace {
solvers::RiccatiSolver::Options GroundTruthSolverOptions(double tol) {
  if (!(tol > 0.0)) {
    throw std::invalid_argument("ground_truth_tol: expected > 0, got " + std::to_string(tol));
  }
  solvers::RiccatiSolver::Options o;
  o.tol = tol;
  o.complementarity_tol = std::min(o.complementarity_tol, tol);
  // No unconstrained fast path (RiccatiSolver::Options::unconstrained_first): on sampled states
  // the speed limits bind often enough that its failed attempts cost more than its successes
  // save (verify_benchmark BM_GroundTruthSweep, 77 solved states: 228 ms of CPU with it, 195 ms
  // without).
  o.unconstrained_first = false;
  return o;
}

// J(k)'s solution and bound multipliers shifted by one step for J(k+1) (the last ones repeated;
// the solver rolls the controls out from J(k+1)'s own q(0)).
// The Bellman start of J(k): the applied command u(k) from q(k), then J(k+1)'s solution; its
// multipliers are J(k+1)'s shifted one step later, the first repeated.
void BellmanWarmStart(const Vector6d& q, const Vector6d& u, const solvers::Summary& sk1,
                      solvers::Summary* w) {
  auto prepend = [](const Vector6d& first, const std::vector<Vector6d>& v,
                    std::vector<Vector6d>* out) {
    out->clear();
    if (v.empty()) return;
    out->push_back(first);
    out->insert(out->end(), v.begin(), v.end() - 1);
  };
  prepend(u, sk1.solution.u, &w->solution.u);
  prepend(q, sk1.solution.q, &w->solution.q);
  // solution.q: q(k), then J(k+1)'s q(0..N−1) (its q(0) is q(k+1)).
  const solvers::Multipliers& m = sk1.multipliers;
  auto repeat_first = [&](const std::vector<Vector6d>& v, std::vector<Vector6d>* out) {
    prepend(v.empty() ? Vector6d::Zero() : v.front(), v, out);
  };
  repeat_first(m.speed_lower, &w->multipliers.speed_lower);
  repeat_first(m.speed_upper, &w->multipliers.speed_upper);
  repeat_first(m.position_lower, &w->multipliers.position_lower);
  repeat_first(m.position_upper, &w->multipliers.position_upper);
}

void ShiftedWarmStart(const solvers::Summary& sk, solvers::Summary* w) {
  auto shift = [](const std::vector<Vector6d>& v, std::vector<Vector6d>* out) {
    out->assign(v.begin() + 1, v.end());
    out->push_back(v.back());
  };
  shift(sk.solution.u, &w->solution.u);
  shift(sk.solution.q, &w->solution.q);
  const solvers::Multipliers& m = sk.multipliers;
  shift(m.speed_lower, &w->multipliers.speed_lower);
  shift(m.speed_upper, &w->multipliers.speed_upper);
  shift(m.position_lower, &w->multipliers.position_lower);
  shift(m.position_upper, &w->multipliers.position_upper);
}

// The Ipopt spot check: both problems by Ipopt (tol as the Riccati solves); the larger relative
// cost difference, NaN when an Ipopt solve did not converge.
double IpoptRelativeDifference(const solvers::TrackingProblem& pk,
                               const solvers::TrackingProblem& pk1, const solvers::Summary& sk,
                               const solvers::Summary& sk1, double tol) {
  solvers::IpoptSolver::Options o;
  o.tol = tol;
  const solvers::IpoptSolver ipopt(o);
  const solvers::Summary ik = ipopt.Solve(pk);
  const solvers::Summary ik1 = ipopt.Solve(pk1);
  if (!ik.converged() || !ik1.converged()) return std::numeric_limits<double>::quiet_NaN();
  return std::max(std::abs(ik.cost - sk.cost) / std::abs(ik.cost),
                  std::abs(ik1.cost - sk1.cost) / std::abs(ik1.cost));
}

std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}
}  // namespace

namespace {
// The starts beyond the first (LyapunovOptions::ground_truth_starts): a further start's
// converged cost replaces the kept J(k) or J(k+1) when lower by more than the solver's
// tolerance (so that the same optimum reached twice counts once). Returns how many of the two
// were lowered; iterations are added to r.
int MoreStarts(const solvers::RiccatiSolver& solver, int starts, const solvers::TrackingProblem& pk,
               const solvers::TrackingProblem& pk1, const Vector6d& q, const Vector6d& u,
               const std::vector<Vector6d>& path, const solvers::Summary& sk1,
               solvers::RiccatiSolver::Workspace* workspace, GroundTruthCostToGo::Result* r) {
  thread_local solvers::Summary warm, other;
  bool lowered_k = false, lowered_k1 = false;
  auto keep = [&](double* J, bool* lowered) {
    r->iterations += other.iterations;
    if (other.converged() && other.cost < *J - solver.options().tol * std::max(1.0, std::abs(*J))) {
      *J = other.cost;
      *lowered = true;
      return true;
    }
    return false;
  };
  if (starts >= 2) {
    BellmanWarmStart(q, u, sk1, &warm);
    solver.Solve(pk, nullptr, &warm, workspace, &other);
    if (keep(&r->J_k, &lowered_k)) {
      ShiftedWarmStart(other, &warm);
      solver.Solve(pk1, nullptr, &warm, workspace, &other);
      keep(&r->J_k1, &lowered_k1);
    }
  }
  if (starts >= 3) {
    const std::vector<Vector6d> path_k(path.begin(), path.end() - 1);
    const std::vector<Vector6d> path_k1(path.begin() + 1, path.end());
    const solvers::Trajectory gk = ChasePath(pk, path_k), gk1 = ChasePath(pk1, path_k1);
    solver.Solve(pk, &gk, nullptr, workspace, &other);
    keep(&r->J_k, &lowered_k);
    solver.Solve(pk1, &gk1, nullptr, workspace, &other);
    keep(&r->J_k1, &lowered_k1);
  }
  return (lowered_k ? 1 : 0) + (lowered_k1 ? 1 : 0);
}

}  // namespace

GroundTruthCostToGo::GroundTruthCostToGo(const controller::RunSpec& run, int horizon_steps,
                                         double tol, double spot_check_fraction, int starts)
    : run_(run),
      horizon_steps_(horizon_steps),
      reference_(controller::MakeTrajectory(run.reference)),
      task_map_(std::make_shared<const solvers::Ur10TaskMap>(run.model)),
      solver_(GroundTruthSolverOptions(tol)),
      spot_check_fraction_(spot_check_fraction),
      starts_(starts) {
  if (starts < 1 || starts > 3) {
    throw std::invalid_argument("ground_truth_starts: expected 1, 2 or 3, got " +
                                std::to_string(starts));
  }
  if (horizon_steps < 1) {
    throw std::invalid_argument("horizon_steps: expected >= 1, got " +
                                std::to_string(horizon_steps));
  }
  if (!(spot_check_fraction >= 0.0 && spot_check_fraction <= 1.0)) {
    throw std::invalid_argument("ground_truth_spot_check_fraction: expected in [0, 1], got " +
                                std::to_string(spot_check_fraction));
  }
}

bool GroundTruthCostToGo::SpotChecked(const Vector6d& q, const Vector3d& x_d,
                                      double t_ref_s) const {
  if (spot_check_fraction_ <= 0.0) return false;
  std::uint64_t h = 0;
  auto mix = [&h](double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    h = SplitMix64(h ^ bits);
  };
  for (int j = 0; j < 6; ++j) mix(q[j]);
  for (int j = 0; j < 3; ++j) mix(x_d[j]);
  mix(t_ref_s);
  return static_cast<double>(h >> 11) * 0x1.0p-53 < spot_check_fraction_;
}

bool GroundTruthCostToGo::Compute(const Vector6d& q, const Vector3d& x_d, double t_ref_s,
                                  const Vector6d& q_next, const Vector6d& u, Result* r) const {
  *r = Result();
  const int N = horizon_steps_;
  // u_d(0..N): J(k) uses 0..N−1, J(k+1) uses 1..N.
  solvers::GroundTruthSetup setup = solvers::MakeGroundTruthSetup(run_, N + 1);
  setup.q0 = q;
  setup.enforce_position_limits = false;  // the closed loop under test has none
  const ShiftedReference reference(*reference_, t_ref_s, x_d);
  solvers::TrackingProblemSpec full;
  std::vector<Vector6d> path;  // q_r(0..N+1) from q(k) (starts 3)
  try {
    full = solvers::MakeGroundTruthSpec(setup, reference, starts_ >= 3 ? &path : nullptr);
  } catch (const std::invalid_argument&) {
    r->failure = EvalFailure::kUnreachable;
    return false;
  }
  solvers::TrackingProblemSpec at_k = full, at_k1 = std::move(full);
  at_k.x_d.pop_back();
  at_k.u_d.pop_back();
  at_k1.q0 = q_next;
  at_k1.x_d.erase(at_k1.x_d.begin());
  at_k1.u_d.erase(at_k1.u_d.begin());
  try {
    const solvers::TrackingProblem pk(task_map_, std::move(at_k));
    const solvers::TrackingProblem pk1(task_map_, std::move(at_k1));
    // Per-thread storage: a Solve that sizes its own workspace spent a fifth of its time in
    // allocating and clearing it (perf, verify_benchmark). Every Solve initialises what it reads.
    thread_local solvers::RiccatiSolver::Workspace workspace;
    thread_local solvers::Summary sk, warm, sk1;
    solver_.Solve(pk, nullptr, nullptr, &workspace, &sk);
    if (!sk.converged()) {
      r->failure = EvalFailure::kSolverJk;
      return false;
    }
    ShiftedWarmStart(sk, &warm);
    solver_.Solve(pk1, nullptr, &warm, &workspace, &sk1);
    if (!sk1.converged()) {
      r->failure = EvalFailure::kSolverJk1;
      return false;
    }
    r->J_k = sk.cost;
    r->J_k1 = sk1.cost;
    r->iterations = sk.iterations + sk1.iterations;
    r->lowered_by_starts = MoreStarts(solver_, starts_, pk, pk1, q, u, path, sk1, &workspace, r);
    r->psi = pk.InitialStateCost() + pk.ControlCost(0, u, nullptr);
    if (SpotChecked(q, x_d, t_ref_s)) {
      r->spot_checked = true;
      r->spot_check_rel_diff = IpoptRelativeDifference(pk, pk1, sk, sk1, solver_.options().tol);
    }
  } catch (const std::invalid_argument&) {
    // Not expected: the state passed the controller's finiteness checks and the command its
    // speed limiting; kept so that no exception escapes a sweep thread.
    r->failure = EvalFailure::kInvalidProblem;
    return false;
  }
  return true;
}

LyapunovEvaluator::LyapunovEvaluator(const controller::RunSpec& run,
                                     const lyapunov::DesignConstants& constants,
                                     const LyapunovOptions& options)
    : run_(run), constants_(constants), options_(options), data_(run.model) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  if (run_.feedforward == controller::FeedForwardRule::kReferenceJoint) {
    throw std::invalid_argument(
        "feedforward: expected zero, jacobian_pinv or previous_jacobian for sampled states, got "
        "'reference_joint' (its IK joint path belongs to the run's start, not to a sampled state)");
  }
  // The feed-forward needs no precomputation for these rules: a short duration keeps it cheap.
  base_ = MakeLearningController(run_, options_.controller, "controller");
  ac_ = base_.get();
  reference_ = controller::MakeTrajectory(run_.reference);
  R_inv_ = run_.common.R.inverse();
  lambda_min_Q_ = Eigen::SelfAdjointEigenSolver<Matrix3d>(run_.common.Q).eigenvalues().minCoeff();
  lambda_min_R_ = Eigen::SelfAdjointEigenSolver<Matrix6d>(run_.common.R).eigenvalues().minCoeff();
  if (options_.cost_to_go == lyapunov::CostToGo::kGroundTruth) {
    ground_truth_ = std::make_unique<GroundTruthCostToGo>(
        run_, options_.horizon_steps, options_.ground_truth_tol,
        options_.ground_truth_spot_check_fraction, options_.ground_truth_starts);
  }
}

Vector3d LyapunovEvaluator::Position(const Vector6d& q) {
  ur::ComputeForwardKinematics(run_.model, q, &data_);
  return data_.p_BE;
}

namespace {

// The first two steps of the actor-critic from the state (ac holds its weights): o0 at k,
// o1 at k + 1 from q(k+1) = q + T u(k), which *q receives. False on a failed step.
bool StepTwice(controller::KinematicController* ac, const VerifyState& st,
               const ShiftedReference& shifted, double T, controller::StepOutput* o0,
               controller::StepOutput* o1, Vector6d* q, LyapunovResult* r) {
  auto xd = [&](int i) -> Vector3d { return shifted.Position(i * T); };
  *q = st.q;
  if (ac->Step(0, *q, xd(0), xd(1), o0) != controller::StepStatus::kOk) {
    r->failure = EvalFailure::kControllerStep;
    return false;
  }
  // The change of λ̂(e(k)) that the critic update realised (the Δe_c of eq. 29).
  controller::NetworkEval ev;
  controller::Evaluate(*ac->critic_network(), o0->e, &ev);
  r->delta_ec_realized = ev.out - o0->lambda_hat;
  *q += T * o0->u;
  if (ac->Step(1, *q, xd(1), xd(2), o1) != controller::StepStatus::kOk) {
    r->failure = EvalFailure::kControllerStep;
    return false;
  }
  return true;
}

// The rollout estimate: J_N(k) and J_N(k+1) from the controller's own next N steps after the
// two of StepTwice (q = q(k+1)). False on a failed step.
bool RolloutDeltaJ(controller::KinematicController* ac, const ShiftedReference& shifted, double T,
                   int N, const Vector6d& q, const controller::StepOutput& o0,
                   const controller::StepOutput& o1, LyapunovResult* r, double* dJ) {
  auto xd = [&](int i) -> Vector3d { return shifted.Position(i * T); };
  controller::StepOutput oi;
  double middle = 0.0;   // Σ_{i=1}^{N−1} ψ(i), shared by J_N(k) and J_N(k+1)
  double last = o1.psi;  // ψ(N)
  if (N >= 2) {
    middle = o1.psi;
    Vector6d qi = q + T * o1.u;
    for (int i = 2; i <= N; ++i) {
      if (ac->Step(i, qi, xd(i), xd(i + 1), &oi) != controller::StepStatus::kOk) {
        r->failure = EvalFailure::kControllerStep;
        return false;
      }
      if (i < N) middle += oi.psi;
      last = oi.psi;
      qi += T * oi.u;
    }
  }
  r->J_k = o0.psi + middle;
  r->J_k1 = middle + last;
  *dJ = last - o0.psi;
  return true;
}

// The ground-truth estimate: J(k), J(k+1) by two Riccati solves. False when they fail.
bool GroundTruthDeltaJ(const GroundTruthCostToGo& ground_truth, const VerifyState& st,
                       const Vector3d& xd0, const Vector6d& q, const controller::StepOutput& o0,
                       LyapunovResult* r, double* dJ) {
  GroundTruthCostToGo::Result g;
  if (!ground_truth.Compute(st.q, xd0, st.t_ref_s, q, o0.u, &g)) {
    r->failure = g.failure;
    return false;
  }
  r->J_k = g.J_k;
  r->J_k1 = g.J_k1;
  r->psi_ground_truth = g.psi;
  r->bellman_slack = (g.J_k1 - g.J_k) + g.psi;
  r->solver_iterations = g.iterations;
  r->ground_truth_spot_checked = g.spot_checked;
  r->ground_truth_spot_rel_diff = g.spot_check_rel_diff;
  *dJ = g.J_k1 - g.J_k;
  return true;
}

// What the two steps computed, copied into the result.
void CopySteps(const controller::StepOutput& o0, const controller::StepOutput& o1, double T,
               LyapunovResult* r) {
  r->e = o0.e;
  r->e_next = o1.e;
  r->e_next_predicted = o0.e_next;
  r->G = o0.G;
  r->u = o0.u;
  r->u_d = o0.u_d;
  r->J = o0.J;
  r->e_c = o0.e_c;
  r->e_c_next = o1.e_c;
  r->delta_ec = o0.delta_ec;
  r->costate_target = o0.lambda_hat - o0.e_c;
  r->critic_flags = o0.critic_flags;
  r->clamped = o0.clamped;
  r->psi = o0.psi;
  r->G_minus_Gd = o0.G - T * (o0.J * o0.u_d);
}

// The quantities the bound compares: minimum eigenvalues of Q and R, R⁻¹.
struct BoundInputs {
  const lyapunov::DesignConstants& constants;
  double lambda_min_Q, lambda_min_R;
  const Matrix6d& R_inv;
};

// L_c(k), L_c(k+1) (eq. 16), ΔL_c and its parts (eq. 18), the bound (eq. 21) and its
// corrected form, the comparisons, and the trace residual (eq. 27).
void CompareWithBound(const BoundInputs& in, const controller::StepOutput& o0,
                      const controller::StepOutput& o1, double T, double dJ, LyapunovResult* r) {
  const lyapunov::DesignConstants& constants = in.constants;
  const double xi = constants.xi;
  const double gamma = constants.gamma;
  const double e_sq = o0.e.squaredNorm(), e1_sq = o1.e.squaredNorm();
  const double ec_sq = o0.e_c.squaredNorm(), ec1_sq = o1.e_c.squaredNorm();
  r->L_k = lyapunov::LyapunovValue(e_sq, ec_sq, r->J_k, gamma, xi);
  r->L_k1 = lyapunov::LyapunovValue(e1_sq, ec1_sq, r->J_k1, gamma, xi);
  r->dL_error = (o1.e - o0.e).dot(o1.e + o0.e);
  r->dL_critic = 0.5 * xi * (o1.e_c - o0.e_c).dot(o1.e_c + o0.e_c);
  r->dL_cost = 2.0 * gamma * dJ;
  r->dL = r->dL_error + r->dL_critic + r->dL_cost;

  r->e_norm = std::sqrt(e_sq);
  r->ue_norm = (o0.u_d - o0.u).norm();
  r->J_norm = lyapunov::SpectralNorm36(o0.J);
  r->D_norm = lyapunov::SpectralNorm36(T * T * o0.J * in.R_inv);
  r->G_minus_Gd_norm = r->G_minus_Gd.norm();
  r->ec_norm = std::sqrt(ec_sq);
  r->ec_next_norm = std::sqrt(ec1_sq);
  r->delta_ec_norm = o0.delta_ec.norm();
  r->bound21 = lyapunov::Bound21(constants, r->e_norm, r->ue_norm, r->J_norm, r->D_norm);
  r->bound21_corrected = lyapunov::Bound21Corrected(constants, in.lambda_min_Q, in.lambda_min_R,
                                                    r->e_norm, r->ue_norm, r->J_norm, r->D_norm);
  r->margin = r->dL - r->bound21;
  r->tolerance =
      lyapunov::ComparisonTolerance(std::abs(r->L_k) + std::abs(r->L_k1) + std::abs(r->bound21));
  r->bound_holds = r->margin <= r->tolerance;
  r->decreasing = r->dL < -r->tolerance;
  r->corrected_bound_holds = r->dL - r->bound21_corrected <=
                             lyapunov::ComparisonTolerance(std::abs(r->L_k) + std::abs(r->L_k1) +
                                                           std::abs(r->bound21_corrected));
  r->outside_uub = r->e_norm > constants.r_e || r->ue_norm > constants.r_ue;
  r->trace_residual = xi * o0.e_c.dot(r->delta_ec_realized) + 2.0 * r->G_minus_Gd.dot(o0.e_next);
  r->trace_scale = std::abs(2.0 * r->G_minus_Gd.dot(o0.e_next));
  r->ok = std::isfinite(r->dL) && std::isfinite(r->bound21);
  if (!r->ok) r->failure = EvalFailure::kNonFinite;
}

}  // namespace

void LyapunovEvaluator::Evaluate(const VerifyState& st, LyapunovResult* r) {
  *r = LyapunovResult();
  const int h = ac_->critic_network()->hidden();
  if (st.actor.hidden() != h || st.critic.hidden() != h) {
    r->failure = EvalFailure::kHiddenSize;
    return;
  }
  const double T = run_.common.sample_time_s;
  ac_->Reset();
  ac_->SetWeights(st.actor, st.critic);
  const Vector3d xd0 = Position(st.q) + st.e;
  const ShiftedReference shifted(*reference_, st.t_ref_s, xd0);

  controller::StepOutput o0, o1;
  Vector6d q;
  if (!StepTwice(ac_, st, shifted, T, &o0, &o1, &q, r)) return;

  double dJ = 0.0;
  switch (options_.cost_to_go) {
    case lyapunov::CostToGo::kBellman:
      r->J_k = o0.psi;
      r->J_k1 = 0.0;
      dJ = -o0.psi;
      break;
    case lyapunov::CostToGo::kCritic: {
      const Vector6d dq = T * o0.u;
      r->J_k = 0.0;
      dJ = 0.5 * (o0.lambda_hat + o1.lambda_hat).dot(dq);
      r->J_k1 = dJ;
      break;
    }
    case lyapunov::CostToGo::kRollout:
      if (!RolloutDeltaJ(ac_, shifted, T, options_.horizon_steps, q, o0, o1, r, &dJ)) return;
      break;
    case lyapunov::CostToGo::kGroundTruth:
      if (!GroundTruthDeltaJ(*ground_truth_, st, xd0, q, o0, r, &dJ)) return;
      break;
  }
  CopySteps(o0, o1, T, r);
  CompareWithBound({constants_, lambda_min_Q_, lambda_min_R_, R_inv_}, o0, o1, T, dJ, r);
}

}  // namespace lyapac::verify
