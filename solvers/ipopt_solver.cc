#include "solvers/ipopt_solver.h"

#include <IpIpoptApplication.hpp>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpJournalist.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <stdexcept>

namespace lyapac::solvers {

namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr int kBlock = 2 * kNumJoints;  // [u(k), q(k+1)]
constexpr double kInf = 1e19;           // Ipopt's default nlp_{lower,upper}_bound_inf

Index UIndex(int k) { return kBlock * k; }
Index QIndex(int k) { return kBlock * (k - 1) + kNumJoints; }  // q(k), k = 1..N

// Journal that appends everything it receives to a string.
class StringJournal : public Ipopt::Journal {
 public:
  StringJournal(std::string* out, Ipopt::EJournalLevel level)
      : Ipopt::Journal("lyapac_capture", level), out_(out) {}

 protected:
  void PrintImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* str) override {
    out_->append(str);
  }
  void PrintfImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* pformat,
                  va_list ap) override {
    char buf[4096];
    std::vsnprintf(buf, sizeof(buf), pformat, ap);
    out_->append(buf);
  }
  void FlushBufferImpl() override {}

 private:
  std::string* out_;
};

class TrackingTnlp : public Ipopt::TNLP {
 public:
  TrackingTnlp(const TrackingProblem& problem, const Trajectory& guess, const Summary* warm)
      : p_(problem),
        guess_(guess),
        warm_(warm),
        N_(problem.horizon()),
        k_dl_(problem.has_deadline() ? problem.spec().deadline_step : N_ + 1) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = kBlock * N_;
    m = kNumJoints * N_ + NumDeadlineRows();
    // Dynamics: q(k+1), u(k) and (k ≥ 1) q(k) per row; deadline: q(k) per row.
    nnz_jac_g = 3 * kNumJoints * N_ - kNumJoints + kNumJoints * NumDeadlineRows();
    nnz_h_lag = 2 * kHalf * N_;  // lower triangles of R and of each state block
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    const TrackingProblemSpec& s = p_.spec();
    for (int k = 0; k < N_; ++k) {
      for (int i = 0; i < kNumJoints; ++i) {
        const Index iu = UIndex(k) + i, iq = QIndex(k + 1) + i;
        x_l[iu] = s.enforce_speed_limits ? -s.qd_max_rad_s[i] : -kInf;
        x_u[iu] = s.enforce_speed_limits ? s.qd_max_rad_s[i] : kInf;
        x_l[iq] = s.enforce_position_limits ? s.q_min_rad[i] : -kInf;
        x_u[iq] = s.enforce_position_limits ? s.q_max_rad[i] : kInf;
        // Row block 0 reads q(1) − T u(0) = q0; the others q(k+1) − q(k) − T u(k) = 0.
        const double rhs = (k == 0) ? s.q0[i] : 0.0;
        g_l[kNumJoints * k + i] = rhs;
        g_u[kNumJoints * k + i] = rhs;
      }
    }
    for (int k = k_dl_; k <= N_; ++k) {  // ½‖e(k)‖² ≤ ½r_dl²
      g_l[DeadlineRow(k)] = -kInf;
      g_u[DeadlineRow(k)] = p_.DeadlineBound();
    }
    return true;
  }

  bool get_starting_point(Index, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index, bool init_lambda, Number* lambda) override {
    const Trajectory& start = (warm_ != nullptr) ? warm_->solution : guess_;
    if (init_x) {
      for (int k = 0; k < N_; ++k) {
        for (int i = 0; i < kNumJoints; ++i) {
          x[UIndex(k) + i] = start.u[k][i];
          x[QIndex(k + 1) + i] = start.q[k + 1][i];
        }
      }
    }
    if (init_z || init_lambda) {
      if (warm_ == nullptr) return false;
      const Multipliers& mu = warm_->multipliers;
      if (static_cast<int>(mu.dynamics.size()) != N_ ||
          static_cast<int>(mu.speed_lower.size()) != N_ ||
          (NumDeadlineRows() > 0 && static_cast<int>(mu.deadline.size()) != N_)) {
        return false;
      }
      if (init_lambda) {
        for (int k = k_dl_; k <= N_; ++k) lambda[DeadlineRow(k)] = mu.deadline[k - 1];
      }
      for (int k = 0; k < N_; ++k) {
        for (int i = 0; i < kNumJoints; ++i) {
          if (init_z) {
            z_L[UIndex(k) + i] = mu.speed_lower[k][i];
            z_U[UIndex(k) + i] = mu.speed_upper[k][i];
            z_L[QIndex(k + 1) + i] = mu.position_lower[k][i];
            z_U[QIndex(k + 1) + i] = mu.position_upper[k][i];
          }
          if (init_lambda) lambda[kNumJoints * k + i] = mu.dynamics[k][i];
        }
      }
    }
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& obj_value) override {
    double f = p_.InitialStateCost();
    for (int k = 0; k < N_; ++k) {
      f += p_.ControlCost(k, U(x, k), nullptr);
      f += p_.StateCost(k + 1, Q(x, k + 1), nullptr, nullptr);
    }
    obj_value = f;
    return std::isfinite(f);
  }

  bool eval_grad_f(Index, const Number* x, bool, Number* grad_f) override {
    Vector6d g;
    for (int k = 0; k < N_; ++k) {
      p_.ControlCost(k, U(x, k), &g);
      Eigen::Map<Vector6d>(grad_f + UIndex(k)) = g;
      p_.StateCost(k + 1, Q(x, k + 1), &g, nullptr);
      Eigen::Map<Vector6d>(grad_f + QIndex(k + 1)) = g;
    }
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    const double T = p_.sample_time_s();
    for (int k = 0; k < N_; ++k) {
      Vector6d r = Q(x, k + 1) - T * U(x, k);
      if (k >= 1) r -= Q(x, k);
      Eigen::Map<Vector6d>(g + kNumJoints * k) = r;
    }
    for (int k = k_dl_; k <= N_; ++k)
      g[DeadlineRow(k)] = p_.DeadlineConstraint(k, Q(x, k), nullptr, nullptr);
    return true;
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index nele_jac, Index* iRow, Index* jCol,
                  Number* values) override {
    const double T = p_.sample_time_s();
    Index n = 0;
    for (int k = 0; k < N_; ++k) {
      for (int i = 0; i < kNumJoints; ++i) {
        const Index row = kNumJoints * k + i;
        if (k >= 1) {
          if (values) {
            values[n] = -1.0;
          } else {
            iRow[n] = row;
            jCol[n] = QIndex(k) + i;
          }
          ++n;
        }
        if (values) {
          values[n] = -T;
          values[n + 1] = 1.0;
        } else {
          iRow[n] = row;
          jCol[n] = UIndex(k) + i;
          iRow[n + 1] = row;
          jCol[n + 1] = QIndex(k + 1) + i;
        }
        n += 2;
      }
    }
    Vector6d grad;
    for (int k = k_dl_; k <= N_; ++k) {
      if (values) p_.DeadlineConstraint(k, Q(x, k), &grad, nullptr);
      for (int i = 0; i < kNumJoints; ++i, ++n) {
        if (values) {
          values[n] = grad[i];
        } else {
          iRow[n] = DeadlineRow(k);
          jCol[n] = QIndex(k) + i;
        }
      }
    }
    return n == nele_jac;
  }

  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool,
              Index nele_hess, Index* iRow, Index* jCol, Number* values) override {
    // The dynamics are linear, so the Hessian of the Lagrangian is obj_factor times the cost
    // Hessian (R on each u(k) block, the exact state Hessian on each q(k) block) plus, on the
    // q(k) blocks from the deadline step on, ν(k) times the deadline constraint's Hessian.
    const Matrix6d R = obj_factor * p_.spec().R;
    Index n = 0;
    Matrix6d H, H_c;
    for (int k = 0; k < N_; ++k) {
      if (values) {
        p_.StateCost(k + 1, Q(x, k + 1), nullptr, &H);
        H *= obj_factor;
        if (k + 1 >= k_dl_) {
          p_.DeadlineConstraint(k + 1, Q(x, k + 1), nullptr, &H_c);
          H += lambda[DeadlineRow(k + 1)] * H_c;
        }
      }
      for (int blk = 0; blk < 2; ++blk) {
        const Index base = (blk == 0) ? UIndex(k) : QIndex(k + 1);
        const Matrix6d& M = (blk == 0) ? R : H;
        for (int i = 0; i < kNumJoints; ++i) {
          for (int j = 0; j <= i; ++j) {
            if (values) {
              values[n] = M(i, j);
            } else {
              iRow[n] = base + i;
              jCol[n] = base + j;
            }
            ++n;
          }
        }
      }
    }
    return n == nele_hess;
  }

  void finalize_solution(Ipopt::SolverReturn, Index, const Number* x, const Number* z_L,
                         const Number* z_U, Index, const Number*, const Number* lambda, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    finalized_ = true;
    solution_.q.assign(N_ + 1, Vector6d::Zero());
    solution_.u.assign(N_, Vector6d::Zero());
    solution_.q[0] = p_.spec().q0;
    Multipliers& mu = multipliers_;
    for (auto* v :
         {&mu.dynamics, &mu.position_lower, &mu.position_upper, &mu.speed_lower, &mu.speed_upper}) {
      v->assign(N_, Vector6d::Zero());
    }
    for (int k = 0; k < N_; ++k) {
      solution_.u[k] = U(x, k);
      solution_.q[k + 1] = Q(x, k + 1);
      mu.dynamics[k] = Eigen::Map<const Vector6d>(lambda + kNumJoints * k);
      mu.speed_lower[k] = Eigen::Map<const Vector6d>(z_L + UIndex(k));
      mu.speed_upper[k] = Eigen::Map<const Vector6d>(z_U + UIndex(k));
      mu.position_lower[k] = Eigen::Map<const Vector6d>(z_L + QIndex(k + 1));
      mu.position_upper[k] = Eigen::Map<const Vector6d>(z_U + QIndex(k + 1));
    }
    if (NumDeadlineRows() > 0) {
      mu.deadline.assign(N_, 0.0);
      for (int k = k_dl_; k <= N_; ++k) mu.deadline[k - 1] = lambda[DeadlineRow(k)];
    }
  }

  bool finalized() const { return finalized_; }
  const Trajectory& solution() const { return solution_; }
  const Multipliers& multipliers() const { return multipliers_; }

 private:
  static constexpr int kHalf = kNumJoints * (kNumJoints + 1) / 2;
  // The deadline's rows follow the dynamics' 6 N: one per step k = k_dl..N.
  int NumDeadlineRows() const { return N_ + 1 - k_dl_; }
  Index DeadlineRow(int k) const { return kNumJoints * N_ + (k - k_dl_); }
  static Vector6d U(const Number* x, int k) { return Eigen::Map<const Vector6d>(x + UIndex(k)); }
  static Vector6d Q(const Number* x, int k) { return Eigen::Map<const Vector6d>(x + QIndex(k)); }

  const TrackingProblem& p_;
  const Trajectory& guess_;
  const Summary* warm_;
  const int N_;
  const int k_dl_;  // the deadline's first step (N + 1: no deadline)
  bool finalized_ = false;
  Trajectory solution_;
  Multipliers multipliers_;
};

SolverStatus MapStatus(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return SolverStatus::kOptimal;
    case Ipopt::Solved_To_Acceptable_Level:
      return SolverStatus::kAcceptable;
    case Ipopt::Infeasible_Problem_Detected:
      return SolverStatus::kInfeasible;
    case Ipopt::Maximum_Iterations_Exceeded:
      return SolverStatus::kMaxIterations;
    case Ipopt::Maximum_CpuTime_Exceeded:
      return SolverStatus::kMaxTime;
    case Ipopt::Search_Direction_Becomes_Too_Small:
    case Ipopt::Diverging_Iterates:
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Invalid_Number_Detected:
      return SolverStatus::kNumericalFailure;
    default:
      return SolverStatus::kFailed;
  }
}

const char* StatusName(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates:
      return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop:
      return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option:
      return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory:
      return "Insufficient_Memory";
    case Ipopt::Internal_Error:
      return "Internal_Error";
  }
  return "unknown Ipopt status";
}

}  // namespace

bool IpoptSolver::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = "IpoptSolver::Options." + m;
    return false;
  };
  if (!(tol > 0.0)) return fail("tol: expected > 0, got " + std::to_string(tol));
  if (!(acceptable_tol > 0.0)) {
    return fail("acceptable_tol: expected > 0, got " + std::to_string(acceptable_tol));
  }
  if (!(constr_viol_tol > 0.0)) {
    return fail("constr_viol_tol: expected > 0, got " + std::to_string(constr_viol_tol));
  }
  if (max_iter < 0) return fail("max_iter: expected >= 0, got " + std::to_string(max_iter));
  if (!(max_cpu_time_s > 0.0)) {
    return fail("max_cpu_time_s: expected > 0, got " + std::to_string(max_cpu_time_s));
  }
  if (mumps_pivot_order < 0 || mumps_pivot_order > 7) {
    return fail("mumps_pivot_order: expected 0..7, got " + std::to_string(mumps_pivot_order));
  }
  if (hessian_approximation != "exact" && hessian_approximation != "limited-memory") {
    return fail("hessian_approximation: expected 'exact' or 'limited-memory', got '" +
                hessian_approximation + "'");
  }
  if (mu_strategy != "monotone" && mu_strategy != "adaptive") {
    return fail("mu_strategy: expected 'monotone' or 'adaptive', got '" + mu_strategy + "'");
  }
  if (derivative_test != "none" && derivative_test != "first-order" &&
      derivative_test != "second-order" && derivative_test != "only-second-order") {
    return fail(
        "derivative_test: expected none, first-order, second-order or only-second-order, got '" +
        derivative_test + "'");
  }
  if (linear_solver.empty()) return fail("linear_solver: expected a name, got ''");
  return true;
}

IpoptSolver::IpoptSolver(Options options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

namespace {

// The warm start if it fits this problem and the options ask for one, else nullptr.
const Summary* UsableWarmStart(const IpoptSolver::Options& options, const TrackingProblem& problem,
                               const Summary* warm_start) {
  // A problem with a deadline needs its multipliers too (a warm start from a solve without it
  // would be refused by get_starting_point, and Ipopt would fail): a cold start then.
  if (options.warm_start && warm_start != nullptr &&
      warm_start->solution.horizon() == problem.horizon() &&
      warm_start->multipliers.dynamics.size() == warm_start->solution.u.size() &&
      (!problem.has_deadline() ||
       static_cast<int>(warm_start->multipliers.deadline.size()) == problem.horizon())) {
    return warm_start;
  }
  return nullptr;
}

// Sets lyapac's Ipopt options, then the caller's own; returns " name=value" for each one Ipopt
// rejected (its Set*Value return false for an unknown option or a bad value; Ipopt prints why).
std::string SetIpoptOptions(const IpoptSolver::Options& options, bool warm, Ipopt::OptionsList* o) {
  std::string rejected;
  auto set_s = [&](const std::string& k, const std::string& v) {
    if (!o->SetStringValue(k, v)) rejected += " " + k + "=" + v;
  };
  auto set_n = [&](const std::string& k, double v) {
    if (!o->SetNumericValue(k, v)) rejected += " " + k + "=" + std::to_string(v);
  };
  auto set_i = [&](const std::string& k, int v) {
    if (!o->SetIntegerValue(k, v)) rejected += " " + k + "=" + std::to_string(v);
  };
  set_i("print_level", options.print_level);
  set_s("sb", "yes");  // no banner
  set_n("tol", options.tol);
  set_n("acceptable_tol", options.acceptable_tol);
  set_n("constr_viol_tol", options.constr_viol_tol);
  set_i("max_iter", options.max_iter);
  set_n("max_cpu_time", options.max_cpu_time_s);
  set_s("hessian_approximation", options.hessian_approximation);
  set_s("linear_solver", options.linear_solver);
  set_s("mu_strategy", options.mu_strategy);
  set_i("mumps_pivot_order", options.mumps_pivot_order);
  // The dynamics are linear: Ipopt evaluates their Jacobian once.
  set_s("jac_c_constant", "yes");
  // No bound relaxation: with Ipopt's default (1e-8) the final projection onto the original
  // bounds moves active variables by up to 1e-8·|bound| and breaks the dynamics equalities by
  // as much; simple bounds do not need the relaxation.
  set_n("bound_relax_factor", 0.0);
  if (options.derivative_test != "none") {
    set_s("derivative_test", options.derivative_test);
    set_n("derivative_test_tol", options.derivative_test_tol);
  }
  if (warm) set_s("warm_start_init_point", "yes");
  for (const auto& [k, v] : options.string_options) set_s(k, v);
  for (const auto& [k, v] : options.numeric_options) set_n(k, v);
  for (const auto& [k, v] : options.integer_options) set_i(k, v);
  return rejected;
}

// Status, iterations, KKT residual, solution and multipliers of a finished OptimizeTNLP.
void ReadResult(Ipopt::ApplicationReturnStatus status, Ipopt::IpoptApplication& app,
                const TrackingTnlp& nlp, Summary* summary) {
  summary->status = MapStatus(status);
  summary->message = StatusName(status);
  if (Ipopt::IsValid(app.Statistics())) {
    summary->iterations = app.Statistics()->IterationCount();
    Number dual_inf, constr_viol, compl_, kkt;
    app.Statistics()->Infeasibilities(dual_inf, constr_viol, compl_, kkt);
    summary->kkt_residual = kkt;
  }
  if (nlp.finalized()) {
    summary->solution = nlp.solution();
    summary->multipliers = nlp.multipliers();
  }
}

}  // namespace

Summary IpoptSolver::Solve(const TrackingProblem& problem, const Trajectory* initial_guess,
                           const Summary* warm_start) const {
  // Debian 12's Ipopt 3.11 drives MUMPS through process-wide state (its MPI stand-in and
  // instance counter): two solves at once in one process abort or corrupt memory (coin-or/Ipopt
  // #733; 3.14 added its own guard). One solve at a time, for the whole life of the
  // IpoptApplication (it owns the MUMPS instance): the lock is taken before and released after.
  static std::mutex solve_mutex;
  const std::lock_guard<std::mutex> lock(solve_mutex);
  const auto t0 = std::chrono::steady_clock::now();
  Summary summary;
  summary.backend = Backend::kIpopt;
  const Trajectory guess =
      initial_guess ? problem.Rollout(initial_guess->u) : problem.ZeroControlGuess();
  const Summary* warm = UsableWarmStart(options_, problem, warm_start);

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->RethrowNonIpoptException(false);
  const std::string rejected =
      SetIpoptOptions(options_, warm != nullptr, GetRawPtr(app->Options()));
  if (!rejected.empty()) {
    summary.status = SolverStatus::kFailed;
    summary.message = "Ipopt rejected the options:" + rejected;
    return summary;
  }
  if (options_.capture_log || options_.derivative_test != "none") {
    Ipopt::SmartPtr<Ipopt::Journal> j = new StringJournal(&summary.log, Ipopt::J_ITERSUMMARY);
    app->Jnlst()->AddJournal(j);
  }

  // "": no options file. Initialize() would read ./ipopt.opt, so a stray file in the working
  // directory would silently change every solve, test and benchmark; lyapac's options are
  // all set above and recorded.
  Ipopt::ApplicationReturnStatus status = app->Initialize("");
  if (status != Ipopt::Solve_Succeeded) {
    summary.status = SolverStatus::kFailed;
    summary.message = std::string("Ipopt Initialize: ") + StatusName(status);
    return summary;
  }
  Ipopt::SmartPtr<TrackingTnlp> nlp = new TrackingTnlp(problem, guess, warm);
  status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  ReadResult(status, *app, *nlp, &summary);
  summary.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  FillCommonFields(problem, &summary);
  return summary;
}

}  // namespace lyapac::solvers
